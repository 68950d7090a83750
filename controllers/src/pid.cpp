#include <pamctl/controllers/pid.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <pamctl/error.hpp>

namespace pamctl {
void PidGains::validate() const { validate_fields(*this); }

PidGains PidGains::simulated_rig() {
  // Grid search on the current simulator with PlantModel::simulated_rig() (truth estimator,
  // triangle / smooth-random / step references at 1.2, 1.7 and 2.6 N, 10 Hz): see
  // docs/controllers.md. Two-degree-of-freedom: the feedforward (0.35 s ahead: the model's
  // 0.08 s dead time plus its 0.2-0.3 s regulator lags) does the steps, the feedback the model
  // error. (A first-order hold in the reference model's length states, as in the MPC, gave
  // 0.58-0.61 instead of 0.60-0.66 mm step overshoot but 5-15 % more RMSE at every lead.)
  // The feedforward inverts 75 % of the model's creep: in full, steps overshot by 0.55-0.58 mm
  // (truth in the loop, 10 mm/s ramps) and settled within 3 s in 1 of 9; at 0.75, 0.07-0.14 mm
  // and 6-7 of 9, for about 50 % more triangle RMSE (0.18-0.20 -> 0.28 mm). 0.85 (0.25-0.31 mm
  // with the truth) left 0.49-0.58 mm with the demo's LSTM estimate in the loop; 0.75 leaves
  // 0.28-0.38 mm (docs/controllers.md).
  PidGains g;
  g.kp_kpa_per_mm = 16.0;
  g.ki_kpa_per_mm_s = 50.0;
  g.kd_kpa_s_per_mm = 1.5;
  g.derivative_filter_s = 0.1;
  g.setpoint_weight_p = 1.0;
  g.tracking_time_s = 0.3;
  g.feedforward = true;
  g.gain_schedule = true;
  g.reference_model = true;
  g.feedforward_lead_s = 0.35;
  g.creep_compensation = 0.75;
  return g;
}

PidGains PidGains::for_plant(const PlantModel& model, PidGains g) {
  if (!std::isfinite(model.pid_kp_kpa_per_mm)) return g;
  g.kp_kpa_per_mm = model.pid_kp_kpa_per_mm;
  g.ki_kpa_per_mm_s = model.pid_ki_kpa_per_mm_s;
  g.kd_kpa_s_per_mm = model.pid_kd_kpa_s_per_mm;
  g.feedforward_lead_s = model.pid_feedforward_lead_s;
  return g;
}

PidController::PidController(const PidGains& gains, std::optional<PlantModel> model)
    : gains_(gains), model_(std::move(model)) {
  gains_.validate();
  if (gains_.feedforward && !model_)
    throw ConfigError("PidGains.feedforward", "feedforward needs a plant model (PlantModel)");
  if (gains_.gain_schedule && !model_)
    throw ConfigError("PidGains.gain_schedule", "gain scheduling needs a plant model");
  if (model_) {
    model_->validate();
    reference_state_ = model_->make_state(LengthHold::kZeroOrder);  // sized here, once
  }
}

void PidController::set_gains(const PidGains& gains) {
  gains.validate();
  if (gains.feedforward && !model_)
    throw ConfigError("PidGains.feedforward", "feedforward needs a plant model (PlantModel)");
  if (gains.gain_schedule && !model_)
    throw ConfigError("PidGains.gain_schedule", "gain scheduling needs a plant model");
  gains_ = gains;
}

void PidController::reset(double initial_command_kpa) noexcept {
  initialised_ = false;
  bumpless_ = std::isfinite(initial_command_kpa);
  initial_command_kpa_ = bumpless_ ? initial_command_kpa : 0.0;
  prev_command_kpa_ = initial_command_kpa;  // NaN: no slew limit on the first tick
  integral_kpa_ = 0.0;
  derivative_ = 0.0;
  ff_kpa_ = 0.0;
  r_model_mm_ = 0.0;
}

namespace {

// The reference at time_s + lead_s, slope-limited like the current one: interpolated in the
// preview (preview[k] is at time_s + (k + 1) dt) after each entry is clamped to within
// max_step_mm of the one before, starting from the limited current reference r_now_mm; held
// at its last entry; r_now_mm without a preview. Allocation-free: O(lead_s / dt).
double reference_ahead(const ControlInput& in, double lead_s, double r_now_mm,
                       double max_step_mm) noexcept {
  if (lead_s <= 0.0 || in.preview_mm == nullptr || in.preview_size == 0) return r_now_mm;
  const double pos = lead_s / in.dt_s;  // 0: now, 1: preview[0], ...
  const auto i = std::min(static_cast<std::size_t>(std::floor(pos)), in.preview_size);
  double before = r_now_mm;  // the limited entry at index i
  double x = r_now_mm;
  for (std::size_t k = 1; k <= std::min(i + 1, in.preview_size); ++k) {
    const double v = in.preview_mm[k - 1];
    x = std::clamp(std::isfinite(v) ? v : x, x - max_step_mm, x + max_step_mm);
    if (k == i) before = x;
  }
  if (i >= in.preview_size) return before;
  const double w = pos - static_cast<double>(i);
  return (1.0 - w) * before + w * x;
}

}  // namespace

std::size_t PidController::preview_ticks(double loop_dt_s) const noexcept {
  if (!(gains_.feedforward_lead_s > 0.0) || !(loop_dt_s > 0.0)) return 0;
  return static_cast<std::size_t>(
             std::floor(std::min(gains_.feedforward_lead_s / loop_dt_s, 1e6))) +
         2;
}

double PidController::feedforward(const ControlInput& in, double r, double max_dr, double y,
                                  double dt) noexcept {
  const PidGains& g = gains_;
  ff_kpa_ = 0.0;
  schedule_ = 1.0;
  if (!model_ || !(g.feedforward || g.gain_schedule)) return r;
  double r_fb = r;  // what the feedback compares the estimate with
  const double load = std::isfinite(in.load_n) ? in.load_n : g.nominal_load_n;
  const PlantModel& pm = *model_;
  double p_ss;
  if (g.reference_model && g.feedforward) {  // the reference model follows the feedforward
    const double c = pm.creep_fraction;
    PlantState& rm = reference_state_;
    if (!initialised_) {  // at the measured pressure, its commands too, and length
      const double p0 = std::isfinite(in.pressure_kpa) ? in.pressure_kpa : 0.0;
      pm.reset(rm, p0, load, p0);
      rm.fast_mm = y;
      rm.creep_mm = y;
    }
    r_fb = pm.dynamic_length_mm(rm);
    // Static length that brings the length to the reference despite (a share of) the creep
    // still to come.
    const double r_ahead = reference_ahead(in, g.feedforward_lead_s, r, max_dr);
    const double target = r_ahead + g.creep_compensation * c * (r_ahead - rm.creep_mm) / (1.0 - c);
    p_ss = pm.inverse_static_kpa(target, load, g.min_kpa, g.max_kpa);
    // Advance the reference model over this tick under u_ff (dt and p_ss are finite: the
    // step cannot refuse them).
    (void)pm.step(rm, p_ss, load, dt);
  } else {
    p_ss = pm.inverse_static_kpa(reference_ahead(in, g.feedforward_lead_s, r, max_dr), load,
                                 g.min_kpa, g.max_kpa);
  }
  if (g.feedforward) ff_kpa_ = p_ss;
  if (g.gain_schedule) {
    const double slope = std::abs(pm.static_slope_mm_per_kpa(p_ss, load));
    const double lo = g.schedule_slope_mm_per_kpa / g.schedule_max_scale;
    schedule_ = std::clamp(g.schedule_slope_mm_per_kpa / std::max(slope, lo),
                           1.0 / g.schedule_max_scale, g.schedule_max_scale);
  }
  return r_fb;
}

void PidController::integrate(double error, double u, double unlimited, double dt) noexcept {
  const PidGains& g = gains_;
  if (g.anti_windup == AntiWindup::kBackCalculation) {
    integral_kpa_ +=
        schedule_ * g.ki_kpa_per_mm_s * error * dt + (u - unlimited) * dt / g.tracking_time_s;
  } else {
    const bool limited = u != unlimited;
    const bool pushing_further = (unlimited > u && error > 0.0) || (unlimited < u && error < 0.0);
    if (!(limited && pushing_further)) integral_kpa_ += schedule_ * g.ki_kpa_per_mm_s * error * dt;
  }
  integral_kpa_ = std::clamp(integral_kpa_, g.integral_min_kpa, g.integral_max_kpa);
}

void PidController::update_derivative(double d_signal, double dt) noexcept {
  if (!initialised_) {
    prev_d_signal_mm_ = d_signal;  // no derivative kick on the first tick
    derivative_ = 0.0;
  }
  // First-order filtered backward difference (Tustin would ring at the Nyquist rate).
  const double tf = gains_.derivative_filter_s;
  derivative_ = (tf * derivative_ + (d_signal - prev_d_signal_mm_)) / (tf + dt);
  prev_d_signal_mm_ = d_signal;
}

ControlOutput PidController::update(const ControlInput& in) noexcept {
  ControlOutput out;
  const double y = in.length_est_mm;
  const double dt = in.dt_s;
  if (!std::isfinite(y) || !std::isfinite(in.reference_mm) || !std::isfinite(dt) || dt <= 0.0) {
    out.command_kpa = std::isfinite(prev_command_kpa_) ? prev_command_kpa_ : kNotMeasured;
    out.status = Status::kInvalidInput;
    return out;
  }
  const PidGains& g = gains_;
  if (!initialised_) r_limited_mm_ = in.reference_mm;
  const double max_dr = g.reference_rate_mm_per_s * dt;
  r_limited_mm_ = std::clamp(in.reference_mm, r_limited_mm_ - max_dr, r_limited_mm_ + max_dr);
  const double r = r_limited_mm_;
  const double r_fb = feedforward(in, r, max_dr, y, dt);
  r_model_mm_ = r_fb;
  if (!initialised_) r0_mm_ = r;
  const bool two_dof = g.reference_model && g.feedforward && model_.has_value();
  const double d_signal = two_dof ? y - r_fb : y - g.setpoint_weight_d * r;
  update_derivative(d_signal, dt);

  const double p_term =
      two_dof ? schedule_ * g.kp_kpa_per_mm * (y - r_fb)
              : schedule_ * g.kp_kpa_per_mm * (y - r0_mm_ - g.setpoint_weight_p * (r - r0_mm_));
  const double d_term = schedule_ * g.kd_kpa_s_per_mm * derivative_;
  if (!initialised_ && bumpless_) {
    // Bumpless: choose the integral so that this tick commands what was applied before.
    integral_kpa_ = std::clamp(initial_command_kpa_ - ff_kpa_ - p_term - d_term, g.integral_min_kpa,
                               g.integral_max_kpa);
  }
  initialised_ = true;
  const double error = y - r_fb;  // > 0: too long, needs more pressure
  const double unlimited = ff_kpa_ + p_term + integral_kpa_ + d_term;
  double u = std::clamp(unlimited, g.min_kpa, g.max_kpa);
  if (std::isfinite(prev_command_kpa_)) {
    const double max_step = g.slew_kpa_per_s * dt;
    u = std::clamp(u, prev_command_kpa_ - max_step, prev_command_kpa_ + max_step);
  }
  integrate(error, u, unlimited, dt);  // for the next tick
  prev_command_kpa_ = u;
  out.command_kpa = u;
  out.status = u != unlimited ? Status::kSaturated : Status::kOk;
  return out;
}

}  // namespace pamctl
