#include <pamctl/sim/joint.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <pamctl/error.hpp>

#include "sim_checks.hpp"

namespace pamctl {

using sim_detail::kPi;
using sim_detail::num;
using sim_detail::play;
using sim_detail::quantize;

namespace {

constexpr double kStandardGravity = 9.80665;  // a payload's mass from its weight [m/s^2]
constexpr double kDegPerRad = 180.0 / kPi;

/// Runs `check` (a muscle's validate_fields()) and rethrows its ConfigError with the lists' own
/// prefixes ("SimulatorParams." for the rig's parts, "JointSimulatorParams.muscle." for the
/// muscle's own fields) replaced by the muscle's path ("JointSimulatorParams.flexor."), so the
/// message names the field as the user wrote it.
template <class F>
void with_prefix(const std::string& path, F&& check) {
  try {
    check();
  } catch (const ConfigError& e) {
    const std::string field = e.field();
    const std::string what = e.what();
    const std::string head = "setting '" + field + "': ";
    const std::string detail = what.rfind(head, 0) == 0 ? what.substr(head.size()) : what;
    std::string renamed = path + field;
    for (const std::string old_prefix : {"JointSimulatorParams.muscle.", "SimulatorParams."})
      if (field.rfind(old_prefix, 0) == 0) {
        renamed = path + field.substr(old_prefix.size());
        break;
      }
    throw ConfigError(renamed, detail);
  }
}

}  // namespace

double JointMuscleParams::unloaded_length_mm(double p_kpa) const noexcept {
  const MuscleParams& m = muscle;
  const double active = std::max(p_kpa - m.threshold_kpa, 0.0);
  return m.rest_length_mm - m.max_contraction_mm * (1.0 - std::exp(-active / m.saturation_kpa));
}

void JointMuscleParams::validate() const {
  validate_fields(*this);  // the parts, then its own fields
  if (!(muscle.creep_fraction < 1.0))
    throw ConfigError("SimulatorParams.muscle.creep_fraction",
                      "expected [0, 1) on a joint (the joint inverts the creep), found " +
                          num(muscle.creep_fraction));
}

JointSimulatorParams JointSimulatorParams::paper() { return JointSimulatorParams{}; }

void JointSimulatorParams::validate() const {
  for (std::size_t i = 0; i < kJointMuscles; ++i) {
    const JointMuscleParams& m = i == 0 ? flexor : extensor;
    const std::string path =
        std::string("JointSimulatorParams.") + (i == 0 ? "flexor." : "extensor.");
    with_prefix(path, [&] { m.validate(); });
  }
  joint.validate();
  if (!(internal_rate_hz >= 100.0 && internal_rate_hz <= 100000.0))
    throw ConfigError("JointSimulatorParams.internal_rate_hz",
                      "expected [100, 100000] Hz, found " + num(internal_rate_hz));
  const double travel_rad =
      std::max(std::abs(joint.min_angle_deg), std::abs(joint.max_angle_deg)) / kDegPerRad;
  const double travel_mm = joint.pulley_radius_mm * travel_rad;
  double stiffness_n_per_m = 0.0;  // the stiffest the two muscles can be, in series with play
  for (const JointMuscleParams* m : {&flexor, &extensor}) {
    if (!(travel_mm <= 0.5 * m->muscle.rest_length_mm))
      throw ConfigError("JointSimulatorParams.joint.pulley_radius_mm",
                        "expected a cable travel (radius x largest stop angle, " + num(travel_mm) +
                            " mm) of at most half a muscle's rest length (" +
                            num(0.5 * m->muscle.rest_length_mm) + " mm)");
    double weights = 0.0;
    for (double w : m->muscle.friction_weights) weights += w;
    stiffness_n_per_m += 1000.0 * m->stiffness_n_per_mm(m->regulator.max_pressure_kpa) *
                         (1.0 + weights) / (1.0 - m->muscle.creep_fraction);
  }
  const double r_m = joint.pulley_radius_mm / 1000.0;
  const double omega =
      std::sqrt((r_m * r_m * stiffness_n_per_m + joint.spring_n_m_per_rad) / joint.inertia_kg_m2);
  const double hz = omega / (2.0 * kPi);
  if (!(hz <= internal_rate_hz / 20.0))
    throw ConfigError("JointSimulatorParams.internal_rate_hz",
                      "expected at least 20 x the stiffest joint's natural frequency (" + num(hz) +
                          " Hz, with the payload off and both muscles at full pressure): >= " +
                          num(20.0 * hz) + " Hz, found " + num(internal_rate_hz));
}

JointSimulator::JointSimulator(const JointSimulatorParams& params, std::uint64_t seed)
    : params_((params.validate(), params)),
      muscles_{MuscleState(params_.flexor, params_.internal_rate_hz),
               MuscleState(params_.extensor, params_.internal_rate_hz)} {
  for (std::size_t i = 0; i < kJointMuscles; ++i)
    anchor_mm_[i] =
        mp(i).muscle.rest_length_mm + params_.joint.pretension_n / mp(i).stiffness_vented_n_per_mm;
  reset(seed);
}

double JointSimulator::cable_length_mm(std::size_t i, double angle_rad) const noexcept {
  const double travel = params_.joint.pulley_radius_mm * angle_rad;
  return i == 0 ? anchor_mm_[0] - travel : anchor_mm_[1] + travel;
}

double JointSimulator::inertia_kg_m2() const noexcept {
  const double arm = params_.joint.payload_arm_m;
  return params_.joint.inertia_kg_m2 + load_.at(time_s_) / kStandardGravity * arm * arm;
}

double JointSimulator::gravity_torque_n_m(double angle_rad) const noexcept {
  const JointParams& j = params_.joint;
  const double moment = j.gravity_m_s2 * (j.link_mass_kg * j.link_com_m +
                                          load_.at(time_s_) / kStandardGravity * j.payload_arm_m);
  return -moment * std::cos(angle_rad - j.horizontal_deg / kDegPerRad);
}

void JointSimulator::reset(std::uint64_t seed) {
  time_s_ = 0.0;
  velocity_rad_s_ = 0.0;
  for (std::size_t i = 0; i < kJointMuscles; ++i) {
    MuscleState& m = muscles_[i];
    m.normal.seed(seed * 0x9E3779B97F4A7C15ull + 0xBF58476D1CE4E5B9ull * (i + 1));
    m.regulator.reset();
    m.last_command_kpa = 0.0;
  }
  // The link at rest, both muscles vented and settled (no friction offset, creep done): the
  // angle where the cables' torque, the spring and gravity balance, or the stop it rests on.
  const JointParams& j = params_.joint;
  const double r_m = j.pulley_radius_mm / 1000.0;
  auto vented_tension = [&](std::size_t i, double angle) {
    const JointMuscleParams& p = mp(i);
    return std::max(
        0.0, p.stiffness_vented_n_per_mm * (cable_length_mm(i, angle) - p.unloaded_length_mm(0.0)));
  };
  auto torque = [&](double angle) {
    return r_m * (vented_tension(0, angle) - vented_tension(1, angle)) -
           j.spring_n_m_per_rad * angle + gravity_torque_n_m(angle);
  };
  double lo = j.min_angle_deg / kDegPerRad;
  double hi = j.max_angle_deg / kDegPerRad;
  if (torque(lo) <= 0.0) {
    angle_rad_ = lo;
  } else if (torque(hi) >= 0.0) {
    angle_rad_ = hi;
  } else {
    for (int k = 0; k < 200 && hi - lo > 1e-15; ++k) {
      const double mid = 0.5 * (lo + hi);
      (torque(mid) > 0.0 ? lo : hi) = mid;
    }
    angle_rad_ = 0.5 * (lo + hi);
  }
  for (std::size_t i = 0; i < kJointMuscles; ++i) {
    MuscleState& m = muscles_[i];
    const double cable = cable_length_mm(i, angle_rad_);
    m.static_mm = cable;
    m.creep_mm = cable;
    m.friction_y.fill(cable);
    m.length_mm = std::max(cable, mp(i).unloaded_length_mm(0.0));
    m.tension_n = vented_tension(i, angle_rad_);
    m.fiber.reset(m.tension_n, mp(i).fiber.led_drift_fraction * m.normal());
  }
}

void JointSimulator::set_load(double payload_n) {
  if (!std::isfinite(payload_n) || payload_n < 0.0)
    throw ConfigError("load_n", "expected a finite payload weight >= 0 N, got " + num(payload_n));
  load_ = LoadProfile(payload_n);
}

void JointSimulator::set_load_profile(const LoadProfile& profile) { load_ = profile; }

void JointSimulator::update_muscle(std::size_t i, double cable_mm, double h_s) noexcept {
  // The cable sets the length; the braid's friction and the rubber's creep stand between that
  // length and the elastic backbone whose stretch gives the tension (JointMuscleParams).
  const JointMuscleParams& p = mp(i);
  const MuscleParams& mu = p.muscle;
  MuscleState& m = muscles_[i];
  const double pressure = m.regulator.pressure_kpa();
  const double cf = mu.creep_fraction;
  m.static_mm = (cable_mm - cf * m.creep_mm) / (1.0 - cf);
  double friction = 0.0;
  for (std::size_t k = 0; k < kHysteresisElements; ++k) {
    m.friction_y[k] = play(m.friction_y[k], m.static_mm, mu.friction_play_mm[k]);
    friction += mu.friction_weights[k] * (m.friction_y[k] - m.static_mm);
  }
  const double phi = pressure / (pressure + mu.friction_pressure_kpa);
  const double backbone_mm = m.static_mm - phi * friction;
  const double stretch_mm = backbone_mm - p.unloaded_length_mm(pressure);
  m.tension_n = std::max(0.0, p.stiffness_n_per_mm(pressure) * stretch_mm);
  // A slack cable: the muscle sits at its own free length, longer than the cable's path.
  m.length_mm = stretch_mm >= 0.0 ? cable_mm : cable_mm - stretch_mm * (1.0 - cf);
  m.creep_mm += (m.static_mm - m.creep_mm) * (1.0 - std::exp(-h_s / mu.creep_time_constant_s));
}

void JointSimulator::substep(const JointCommand& command_kpa, double h_s) noexcept {
  for (std::size_t i = 0; i < kJointMuscles; ++i) muscles_[i].regulator.step(command_kpa[i], h_s);
  time_s_ += h_s;
  for (std::size_t i = 0; i < kJointMuscles; ++i)
    update_muscle(i, cable_length_mm(i, angle_rad_), h_s);

  // The link: semi-implicit Euler (velocity first), stable for omega * h << 1
  // (JointSimulatorParams::validate() keeps it below 2 pi / 20).
  const JointParams& j = params_.joint;
  const double r_m = j.pulley_radius_mm / 1000.0;
  const double torque = r_m * (muscles_[0].tension_n - muscles_[1].tension_n) -
                        j.viscous_n_m_s_per_rad * velocity_rad_s_ -
                        j.spring_n_m_per_rad * angle_rad_ + gravity_torque_n_m(angle_rad_);
  velocity_rad_s_ += torque / inertia_kg_m2() * h_s;
  angle_rad_ += velocity_rad_s_ * h_s;
  const double lo = j.min_angle_deg / kDegPerRad;
  const double hi = j.max_angle_deg / kDegPerRad;
  if (angle_rad_ < lo) {  // the stop takes the link's momentum (an inelastic stop)
    angle_rad_ = lo;
    velocity_rad_s_ = std::max(velocity_rad_s_, 0.0);
  } else if (angle_rad_ > hi) {
    angle_rad_ = hi;
    velocity_rad_s_ = std::min(velocity_rad_s_, 0.0);
  }

  for (MuscleState& m : muscles_)
    m.fiber.step(m.regulator.pressure_kpa(), m.tension_n, h_s, m.normal());
}

JointSample JointSimulator::step(const JointCommand& command_kpa, double dt_s) noexcept {
  JointCommand cmd = command_kpa;
  for (std::size_t i = 0; i < kJointMuscles; ++i) {
    if (!std::isfinite(cmd[i])) cmd[i] = 0.0;
    cmd[i] = std::clamp(cmd[i], 0.0, mp(i).regulator.max_pressure_kpa);
    muscles_[i].last_command_kpa = cmd[i];
  }
  sim_detail::for_each_substep(dt_s, params_.internal_rate_hz, [&](double h) { substep(cmd, h); });

  JointSample s;
  s.time_s = time_s_;
  s.angle_deg = quantize(angle_rad_ * kDegPerRad, params_.joint.encoder_resolution_deg);
  for (std::size_t i = 0; i < kJointMuscles; ++i) {
    MuscleState& m = muscles_[i];
    const SensorParams& sp = mp(i).sensors;
    Sample& o = s.muscle[i];
    o.time_s = time_s_;
    o.command_kpa = m.last_command_kpa;
    o.pressure_kpa = quantize(m.regulator.pressure_kpa() + sp.pressure_noise_kpa * m.normal(),
                              sp.pressure_resolution_kpa);
    o.length_mm = quantize(m.length_mm + sp.laser_noise_mm * m.normal(), sp.laser_resolution_mm);
    o.load_n = m.tension_n + sp.force_noise_n * m.normal();
    o.fiber = m.fiber.read(m.fiber.true_v(m.length_mm, m.tension_n), m.normal());
  }
  return s;
}

double JointSimulator::true_angle_deg() const noexcept { return angle_rad_ * kDegPerRad; }
double JointSimulator::true_velocity_deg_s() const noexcept { return velocity_rad_s_ * kDegPerRad; }
double JointSimulator::true_pressure_kpa(JointMuscle m) const noexcept {
  return muscles_[static_cast<std::size_t>(m)].regulator.pressure_kpa();
}
double JointSimulator::true_length_mm(JointMuscle m) const noexcept {
  return muscles_[static_cast<std::size_t>(m)].length_mm;
}
double JointSimulator::true_tension_n(JointMuscle m) const noexcept {
  return muscles_[static_cast<std::size_t>(m)].tension_n;
}
double JointSimulator::true_fiber_v(JointMuscle m) const noexcept {
  const MuscleState& s = muscles_[static_cast<std::size_t>(m)];
  return s.fiber.true_v(s.length_mm, s.tension_n);
}

}  // namespace pamctl
