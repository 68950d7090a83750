#include <pamctl/sim/simulator.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <pamctl/error.hpp>

#include "sim_checks.hpp"

namespace pamctl {

using sim_detail::check_elements;
using sim_detail::kPi;
using sim_detail::num;
using sim_detail::play;
using sim_detail::quantize;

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

RigSimulator::RigSimulator(const SimulatorParams& params, std::uint64_t seed)
    : params_((params.validate(), params)),
      regulator_(params_.regulator, params_.internal_rate_hz),
      fiber_(params_.fiber) {
  reset(seed);
}

void RigSimulator::reset(std::uint64_t seed) {
  normal_.seed(seed);
  regulator_.reset();
  last_command_kpa_ = 0.0;
  time_s_ = 0.0;
  held_mm_.reset();
  backbone_mm_ = free_length_mm(load_.at(time_s_));  // uses pressure 0 and no friction state
  friction_y_.fill(backbone_mm_);
  static_length_mm_ = backbone_mm_;
  creep_length_mm_ = backbone_mm_;
  length_mm_ = backbone_mm_;
  velocity_mm_s_ = 0.0;
  // A virgin fiber, settled under the load; the LED somewhere in its stationary drift.
  const double tension = tension_n();
  fiber_.reset(tension, params_.fiber.led_drift_fraction * normal_());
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
  return fiber_.bend_radius_mm(length_mm);
}

double RigSimulator::free_length_mm(double load) const noexcept {
  // The backbone (frictionless quasi-static) length under the current pressure and `load`.
  const MuscleParams& m = params_.muscle;
  const double p = std::max(regulator_.pressure_kpa(), 0.0);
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

double RigSimulator::true_fiber_v() const noexcept {
  return fiber_.true_v(length_mm_, tension_n());
}

void RigSimulator::substep(double command_kpa, double h_s) noexcept {
  const MuscleParams& m = params_.muscle;
  const double pressure = regulator_.step(command_kpa, h_s);
  time_s_ += h_s;

  // Muscle: backbone, braid friction (play operators on the backbone, scaled by the contact
  // pressure), then second-order mechanics towards that quasi-static length.
  backbone_mm_ = free_length_mm(load_.at(time_s_));
  double friction = 0.0;
  for (std::size_t i = 0; i < kHysteresisElements; ++i) {
    friction_y_[i] = play(friction_y_[i], backbone_mm_, m.friction_play_mm[i]);
    friction += m.friction_weights[i] * (friction_y_[i] - backbone_mm_);
  }
  const double phi = pressure / (pressure + m.friction_pressure_kpa);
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

  const double tension = tension_n();
  fiber_.step(pressure, tension, h_s, normal_());
}

Sample RigSimulator::step(double command_kpa, double dt_s) noexcept {
  if (!std::isfinite(command_kpa)) command_kpa = 0.0;
  command_kpa = std::clamp(command_kpa, 0.0, params_.regulator.max_pressure_kpa);
  last_command_kpa_ = command_kpa;
  sim_detail::for_each_substep(dt_s, params_.internal_rate_hz,
                               [&](double h) { substep(command_kpa, h); });

  const SensorParams& sp = params_.sensors;
  Sample s;
  s.time_s = time_s_;
  s.command_kpa = last_command_kpa_;
  s.pressure_kpa = quantize(regulator_.pressure_kpa() + sp.pressure_noise_kpa * normal_(),
                            sp.pressure_resolution_kpa);
  s.length_mm = quantize(length_mm_ + sp.laser_noise_mm * normal_(), sp.laser_resolution_mm);
  double load = load_.at(time_s_);
  if (held_mm_) load = tension_n();
  s.load_n = load + sp.force_noise_n * normal_();
  const double v = true_fiber_v();
  s.fiber = fiber_.read(v, normal_());
  return s;
}

}  // namespace pamctl
