#include <pamctl/sim/simulator.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <pamctl/error.hpp>

namespace pamctl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxStepS = 3600.0;

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// The elements of a play operator array (not in a field list's ranges): finite and >= 0.
/// `field` is the array's full name ("SimulatorParams.muscle.friction_play_mm").
void check_elements(const std::array<double, kHysteresisElements>& values,
                    const std::string& field) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]) || values[i] < 0.0)
      throw ConfigError(field + "[" + std::to_string(i) + "]",
                        "expected a finite value >= 0, found " + num(values[i]));
}

/// A play (backlash) operator of half-width r: the output follows the input only once the
/// input has moved more than r away from it. The elementary operator of Prandtl-Ishlinskii.
inline double play(double y, double x, double r) noexcept { return std::clamp(y, x - r, x + r); }

inline double quantize(double v, double quantum) noexcept {
  return quantum > 0.0 ? std::round(v / quantum) * quantum : v;
}

}  // namespace

SimulatorParams SimulatorParams::paper() { return SimulatorParams{}; }

void MuscleParams::validate() const {
  validate_fields(*this);
  check_elements(friction_play_mm, "SimulatorParams.muscle.friction_play_mm");
  check_elements(friction_weights, "SimulatorParams.muscle.friction_weights");
}

void FiberParams::validate() const {
  validate_fields(*this);
  check_elements(micro_play_kpa, "SimulatorParams.fiber.micro_play_kpa");
  check_elements(micro_weights, "SimulatorParams.fiber.micro_weights");
  double weight_sum = 0.0;
  for (double w : micro_weights) weight_sum += w;
  if (weight_sum > 1.0)
    throw ConfigError("SimulatorParams.fiber.micro_weights",
                      "expected a sum in [0, 1], found " + num(weight_sum));
}

void SimulatorParams::validate() const {
  validate_fields(*this);  // the four parts, then internal_rate_hz
  // The one range that spans two parts: the mechanics must be slow against the integration.
  const double max_hz = internal_rate_hz / 20.0;
  if (!(muscle.natural_frequency_hz <= max_hz))
    throw ConfigError("SimulatorParams.muscle.natural_frequency_hz",
                      "expected (0, " + num(max_hz) + "] Hz (internal_rate_hz / 20), found " +
                          num(muscle.natural_frequency_hz));
}

RigSimulator::RigSimulator(const SimulatorParams& params, std::uint64_t seed) : params_(params) {
  params_.validate();
  const auto delay = static_cast<std::size_t>(
      std::lround(params_.regulator.dead_time_s * params_.internal_rate_hz));
  delay_line_.assign(delay + 1, 0.0);
  reset(seed);
}

void RigSimulator::reset(std::uint64_t seed) {
  rng_.seed(seed);
  std::fill(delay_line_.begin(), delay_line_.end(), 0.0);
  delay_pos_ = 0;
  pressure_kpa_ = 0.0;
  last_command_kpa_ = 0.0;
  micro_y_.fill(0.0);
  micro_pressure_kpa_ = 0.0;
  peak_kpa_ = 0.0;
  time_s_ = 0.0;
  held_mm_.reset();
  backbone_mm_ = free_length_mm(load_.at(time_s_));  // uses pressure 0 and no friction state
  friction_y_.fill(backbone_mm_);
  static_length_mm_ = backbone_mm_;
  creep_length_mm_ = backbone_mm_;
  length_mm_ = backbone_mm_;
  velocity_mm_s_ = 0.0;
  micro_slow_db_ = micro_equilibrium_db();
  // The LED starts somewhere in its stationary drift distribution.
  drift_ = params_.fiber.led_drift_fraction * normal();
}

void RigSimulator::set_load(double load_n) {
  if (!std::isfinite(load_n) || load_n < 0.0)
    throw ConfigError("load_n", "expected a finite load >= 0 N, got " + num(load_n));
  load_ = LoadProfile(load_n);
}

void RigSimulator::set_load_profile(const LoadProfile& profile) { load_ = profile; }

void RigSimulator::hold_length(std::optional<double> length_mm) {
  if (length_mm && (!std::isfinite(*length_mm) || *length_mm <= 0.0))
    throw ConfigError("hold_length.length_mm",
                      "expected a finite length > 0 mm, got " + num(*length_mm));
  held_mm_ = length_mm;
  if (held_mm_) {
    length_mm_ = *held_mm_;
    velocity_mm_s_ = 0.0;
  }
}

double RigSimulator::bend_radius_mm(double length_mm) const noexcept {
  // Eq. 1: radius of curvature of the helical fiber of a braid of constant fiber length.
  const FiberParams& f = params_.fiber;
  const double th = f.theta0_deg * kPi / 180.0;
  const double c = (length_mm / f.l0_mm) * std::cos(th);
  const double s2 = std::max(1.0 - c * c, 1e-6);
  return f.r0_mm / (std::sin(th) * std::sqrt(s2));
}

double RigSimulator::free_length_mm(double load) const noexcept {
  // The backbone (frictionless quasi-static) length under the current pressure and `load`.
  const MuscleParams& m = params_.muscle;
  const double p = std::max(pressure_kpa_, 0.0);
  const double active = std::max(p - m.threshold_kpa, 0.0);
  const double contraction = m.max_contraction_mm * (1.0 - std::exp(-active / m.saturation_kpa)) *
                             std::max(1.0 - m.load_contraction_loss_per_n * load, 0.0);
  const double stretch = load * m.rest_compliance_mm_per_n / (1.0 + p / m.stiffening_kpa);
  return m.rest_length_mm + stretch - contraction;
}

double RigSimulator::tension_n() const noexcept {
  // Sleeve tension: the external load; when clamped, plus the force the muscle exerts trying
  // to reach its own (unloaded) length.
  double t = load_.at(time_s_);
  if (held_mm_) t += params_.muscle.held_stiffness_n_per_mm * (*held_mm_ - free_length_mm(0.0));
  return std::max(t, 0.0);
}

double RigSimulator::micro_equilibrium_db() const noexcept {
  const FiberParams& f = params_.fiber;
  const double t = tension_n();
  const double ph = std::max(micro_pressure_kpa_, 0.0);
  const double rel = ph / f.reference_pressure_kpa;
  const double load_db = f.load_gain_db_per_n * t / (1.0 + t / f.load_saturation_n) *
                         (1.0 + f.load_pressure_coupling * rel);
  const double pressure_db = f.pressure_gain_db * std::pow(rel, f.pressure_exponent);
  // Mullins-like memory: below the largest pressure seen, the fiber sits less tightly in the
  // braid crossings than on the virgin (first) loading.
  const double below = peak_kpa_ > 1e-9 ? 1.0 - std::min(ph / peak_kpa_, 1.0) : 0.0;
  return (load_db + pressure_db) * (1.0 - f.memory_softening * below);
}

double RigSimulator::true_fiber_v() const noexcept {
  const FiberParams& f = params_.fiber;
  const double macro_db =
      f.macro_gain_db * std::exp(-bend_radius_mm(length_mm_) / f.macro_radius_mm);
  const double micro_eq = micro_equilibrium_db();
  const double micro_db = (1.0 - f.creep_fraction) * micro_eq + f.creep_fraction * micro_slow_db_;
  return f.led_volts * (1.0 + drift_) * std::pow(10.0, -(macro_db + micro_db) / 10.0);
}

double RigSimulator::normal() noexcept {
  // Box-Muller on 53-bit uniforms: unlike std::normal_distribution, the same on every
  // standard library.
  constexpr double kScale = 1.0 / 9007199254740992.0;                    // 2^-53
  const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * kScale;  // (0, 1]
  const double u2 = static_cast<double>(rng_() >> 11) * kScale;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

void RigSimulator::substep(double command_kpa, double h_s) noexcept {
  const RegulatorParams& r = params_.regulator;
  const MuscleParams& m = params_.muscle;
  const FiberParams& f = params_.fiber;

  // E/P regulator: dead time (delay line at the internal rate), then a first-order lag
  // (filling slower than exhausting) and a slew-rate limit.
  delay_line_[delay_pos_] = command_kpa;
  delay_pos_ = (delay_pos_ + 1) % delay_line_.size();
  const double delayed = delay_line_[delay_pos_];
  const double tau = delayed > pressure_kpa_ ? r.fill_time_constant_s : r.exhaust_time_constant_s;
  double dp = (delayed - pressure_kpa_) * (1.0 - std::exp(-h_s / tau));
  const double max_dp = r.rate_limit_kpa_per_s * h_s;
  dp = std::clamp(dp, -max_dp, max_dp);
  pressure_kpa_ = std::clamp(pressure_kpa_ + dp, 0.0, r.max_pressure_kpa);
  time_s_ += h_s;

  // Muscle: backbone, braid friction (play operators on the backbone, scaled by the contact
  // pressure), then second-order mechanics towards that quasi-static length.
  backbone_mm_ = free_length_mm(load_.at(time_s_));
  double friction = 0.0;
  for (std::size_t i = 0; i < kHysteresisElements; ++i) {
    friction_y_[i] = play(friction_y_[i], backbone_mm_, m.friction_play_mm[i]);
    friction += m.friction_weights[i] * (friction_y_[i] - backbone_mm_);
  }
  const double phi = pressure_kpa_ / (pressure_kpa_ + m.friction_pressure_kpa);
  static_length_mm_ = backbone_mm_ + phi * friction;
  creep_length_mm_ +=
      (static_length_mm_ - creep_length_mm_) * (1.0 - std::exp(-h_s / m.creep_time_constant_s));
  const double target_mm =
      (1.0 - m.creep_fraction) * static_length_mm_ + m.creep_fraction * creep_length_mm_;
  if (held_mm_) {
    length_mm_ = *held_mm_;
    velocity_mm_s_ = 0.0;
  } else {
    const double w = 2.0 * kPi * m.natural_frequency_hz;
    const double acc =
        w * w * (target_mm - length_mm_) - 2.0 * m.damping_ratio * w * velocity_mm_s_;
    velocity_mm_s_ += acc * h_s;  // semi-implicit Euler: stable for w * h << 1
    length_mm_ += velocity_mm_s_ * h_s;
  }

  // Fiber: its own hysteresis on pressure, the Mullins-like peak memory, creep.
  double ph = (1.0 - f.micro_weights[0] - f.micro_weights[1] - f.micro_weights[2]) * pressure_kpa_;
  for (std::size_t i = 0; i < kHysteresisElements; ++i) {
    micro_y_[i] = play(micro_y_[i], pressure_kpa_, f.micro_play_kpa[i]);
    ph += f.micro_weights[i] * micro_y_[i];
  }
  micro_pressure_kpa_ = std::max(ph, 0.0);
  if (micro_pressure_kpa_ > peak_kpa_)
    peak_kpa_ = micro_pressure_kpa_;
  else
    peak_kpa_ += (micro_pressure_kpa_ - peak_kpa_) * (h_s / f.memory_recovery_s);
  micro_slow_db_ +=
      (micro_equilibrium_db() - micro_slow_db_) * (1.0 - std::exp(-h_s / f.creep_time_constant_s));

  // LED drift: Ornstein-Uhlenbeck process with the given stationary std and correlation time.
  const double a = h_s / f.led_drift_time_s;
  drift_ += -a * drift_ + f.led_drift_fraction * std::sqrt(2.0 * a) * normal();
}

Sample RigSimulator::step(double command_kpa, double dt_s) noexcept {
  if (!std::isfinite(command_kpa)) command_kpa = 0.0;
  command_kpa = std::clamp(command_kpa, 0.0, params_.regulator.max_pressure_kpa);
  last_command_kpa_ = command_kpa;
  if (std::isfinite(dt_s) && dt_s > 0.0) {
    dt_s = std::min(dt_s, kMaxStepS);  // bounds the work of one call
    const double n_real = std::ceil(dt_s * params_.internal_rate_hz - 1e-9);
    const long n = std::max(1L, static_cast<long>(n_real));
    const double h = dt_s / static_cast<double>(n);
    for (long k = 0; k < n; ++k) substep(command_kpa, h);
  }

  const SensorParams& sp = params_.sensors;
  const FiberParams& f = params_.fiber;
  Sample s;
  s.time_s = time_s_;
  s.command_kpa = last_command_kpa_;
  s.pressure_kpa =
      quantize(pressure_kpa_ + sp.pressure_noise_kpa * normal(), sp.pressure_resolution_kpa);
  s.length_mm = quantize(length_mm_ + sp.laser_noise_mm * normal(), sp.laser_resolution_mm);
  double load = load_.at(time_s_);
  if (held_mm_) load = tension_n();
  s.load_n = load + sp.force_noise_n * normal();
  double v = true_fiber_v() + f.detector_noise_v * normal();
  if (f.adc_bits > 0) {
    const double levels = std::ldexp(1.0, f.adc_bits) - 1.0;
    const double code = std::clamp(std::round(v / f.adc_full_scale_v * levels), 0.0, levels);
    v = code * f.adc_full_scale_v / levels;
  }
  s.fiber = v;
  return s;
}

}  // namespace pamctl
