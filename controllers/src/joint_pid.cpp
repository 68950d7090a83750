#include <pamctl/controllers/joint_controller.hpp>

#include <algorithm>
#include <cmath>

namespace pamctl {

JointPidController::JointPidController(const JointPidGains& gains) : g_(gains) { g_.validate(); }

void JointPidController::reset(const JointPressures& initial_kpa) noexcept {
  have_last_ = false;
  derivative_deg_s_ = 0.0;
  const bool warm = std::isfinite(initial_kpa[0]) && std::isfinite(initial_kpa[1]);
  last_kpa_ = warm ? initial_kpa : JointPressures{g_.min_kpa, g_.min_kpa};
  // Bumpless: the integral carries the difference already commanded.
  integral_kpa_ = warm ? initial_kpa[0] - initial_kpa[1] : 0.0;
}

JointControlOutput JointPidController::update(const JointControlInput& in) noexcept {
  JointControlOutput out;
  const bool usable = is_usable(in.estimate_status) && std::isfinite(in.angle_est_deg) &&
                      std::isfinite(in.reference_deg) && std::isfinite(in.mean_pressure_kpa) &&
                      std::isfinite(in.dt_s) && in.dt_s > 0.0;
  if (!usable) {
    out.command_kpa = last_kpa_;
    out.status = Status::kHolding;
    return out;
  }
  // Derivative of the measured angle, first-order filtered (no kick on reference steps).
  if (have_last_) {
    const double raw = (in.angle_est_deg - last_angle_deg_) / in.dt_s;
    const double a =
        g_.derivative_filter_s > 0.0 ? in.dt_s / (g_.derivative_filter_s + in.dt_s) : 1.0;
    derivative_deg_s_ += a * (raw - derivative_deg_s_);
  }
  last_angle_deg_ = in.angle_est_deg;
  have_last_ = true;

  const double error = in.reference_deg - in.angle_est_deg;
  const double span = g_.max_kpa - g_.min_kpa;
  const double step = g_.ki_kpa_per_deg_s * error * in.dt_s;
  auto difference = [&](double integral) {
    return g_.kp_kpa_per_deg * error + integral - g_.kd_kpa_s_per_deg * derivative_deg_s_;
  };
  double candidate = integral_kpa_ + step;
  const double d_try = difference(candidate);
  // Conditional integration: no growth that pushes a saturated difference further out.
  if ((d_try > span && step > 0.0) || (d_try < -span && step < 0.0)) candidate = integral_kpa_;
  integral_kpa_ = std::clamp(candidate, -span, span);
  double d = difference(integral_kpa_);
  if (std::abs(d) > span) {
    d = std::copysign(span, d);
    out.status = Status::kSaturated;
  }
  // The pair around the wanted mean, shifted together into the range.
  const double mean = std::clamp(in.mean_pressure_kpa, g_.min_kpa, g_.max_kpa);
  double flexor = mean + 0.5 * d, extensor = mean - 0.5 * d;
  const double high = std::max(flexor, extensor), low = std::min(flexor, extensor);
  double shift = 0.0;
  if (high > g_.max_kpa) shift = g_.max_kpa - high;
  if (low + shift < g_.min_kpa) shift = g_.min_kpa - low;
  flexor = std::clamp(flexor + shift, g_.min_kpa, g_.max_kpa);
  extensor = std::clamp(extensor + shift, g_.min_kpa, g_.max_kpa);
  out.command_kpa = {flexor, extensor};
  last_kpa_ = out.command_kpa;
  return out;
}

}  // namespace pamctl
