#pragma once
/// @file
/// An antagonistic joint: two smart McKibben muscles, a flexor and an extensor, pulling a
/// pulley by cables, each with its own E/P regulator, braided fiber, detector and sensors (the
/// parts of the paper's rig, pamctl/sim/params.hpp), a link with inertia, viscous friction,
/// gravity (its own weight and a payload) and an optional torsion spring, and a joint encoder
/// as the ground truth. Each muscle's load is its cable tension, so the fiber's microbending
/// varies with the motion and with the co-contraction. The equations and the reasons for each
/// value are in docs/simulator.md, "The antagonistic joint".
///
/// Usage:
/// @code
///   pamctl::JointSimulator joint(pamctl::JointSimulatorParams::paper(), /*seed=*/7);
///   joint.set_load(1.0);  // payload weight [N]
///   for (int k = 0; k < 600; ++k) {
///     const pamctl::JointSample s = joint.step({200.0, 100.0}, /*dt_s=*/0.01);
///     // s.muscle[0] (flexor) and s.muscle[1] (extensor): what each muscle's sensors read;
///     // s.angle_deg: the encoder
///   }
/// @endcode

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include <pamctl/fields.hpp>
#include <pamctl/joint_plant.hpp>
#include <pamctl/plant.hpp>
#include <pamctl/sample.hpp>
#include <pamctl/sim/detail/rig_parts.hpp>
#include <pamctl/sim/params.hpp>

namespace pamctl {

/// One muscle of the joint: the parts of the paper's rig, and the force law that a muscle on a
/// joint needs and a muscle under a hanging weight does not.
///
/// Tension at cable length l (the muscle's length when the cable is taut):
///   F = max(0, k(p) * (b - l_z(p))),  k(p) = stiffness_vented_n_per_mm + stiffness_per_kpa * p,
///   l_z(p) = rest_length_mm - max_contraction_mm * (1 - exp(-max(p - threshold_kpa, 0) /
///            saturation_kpa))   (the single muscle's unloaded length, same parameters),
/// where b is l through the braid's friction and the rubber's creep, as in the single muscle:
///   s = (l - creep_fraction * c) / (1 - creep_fraction), c relaxing towards s with
///   creep_time_constant_s; b = s - phi(p) * sum_i w_i (y_i - s), y_i play operators on s of
///   half-widths friction_play_mm, phi(p) = p / (p + friction_pressure_kpa).
/// Used from `muscle`: rest_length_mm, max_contraction_mm, threshold_kpa, saturation_kpa,
/// friction_play_mm, friction_weights, friction_pressure_kpa, creep_fraction (< 1 here),
/// creep_time_constant_s. The single muscle's load terms (load_contraction_loss_per_n,
/// rest_compliance_mm_per_n, stiffening_kpa), its mechanics and held stiffness are not used:
/// the joint's mechanics are the link's.
struct JointMuscleParams {
  RegulatorParams regulator;
  MuscleParams muscle;
  FiberParams fiber;
  SensorParams sensors;
  double stiffness_vented_n_per_mm = 0.8;  ///< k(0): the rubber alone [N/mm], > 0
  double stiffness_per_kpa = 0.006;        ///< dk/dp: the braid's pressure stiffening [N/mm/kPa]

  [[nodiscard]] static auto fields() {
    using S = JointMuscleParams;
    return field_list<S>(
        "JointSimulatorParams.muscle", RangeNotation::kInterval,
        field("regulator", &S::regulator, "", "E/P regulator and line"),
        field("muscle", &S::muscle, "", "the McKibben muscle (contraction, friction, creep)"),
        field("fiber", &S::fiber, "", "the optical fiber and its detector"),
        field("sensors", &S::sensors, "", "the other sensors"),
        field("stiffness_vented_n_per_mm", &S::stiffness_vented_n_per_mm, "N/mm",
              "stiffness of the vented muscle")
            .above(0)
            .max(100),
        field("stiffness_per_kpa", &S::stiffness_per_kpa, "N/mm/kPa", "stiffening with pressure")
            .min(0)
            .max(1));
  }
  /// Throws ConfigError naming the field and its range: the parts' lists
  /// ("SimulatorParams.muscle.creep_fraction"), its own ("JointSimulatorParams.muscle.
  /// stiffness_per_kpa"), and creep_fraction < 1 (the joint inverts the creep).
  /// JointSimulatorParams::validate() names them by the muscle ("JointSimulatorParams.flexor.").
  void validate() const;
  /// Stiffness at pressure `p_kpa` [N/mm].
  double stiffness_n_per_mm(double p_kpa) const noexcept {
    return stiffness_vented_n_per_mm + stiffness_per_kpa * p_kpa;
  }
  /// Length at zero tension and pressure `p_kpa`, without friction or creep [mm].
  double unloaded_length_mm(double p_kpa) const noexcept;
};

/// The link, the pulley and the encoder.
///
/// Kinematics: flexor length L_f - r * theta, extensor length L_e + r * theta (theta in rad,
/// r = pulley_radius_mm), with L the vented muscle's length under pretension_n.
/// Dynamics: I(payload) theta'' = r (F_f - F_e) - viscous * theta' - spring * theta
///   - g (link_mass_kg * link_com_m + m_p * payload_arm_m) * cos(theta - horizontal_deg),
/// I(payload) = inertia_kg_m2 + m_p * payload_arm_m^2, with the payload's mass m_p =
/// payload_n / 9.80665 (set_load() gives its weight, as a load on the paper's rig) and g =
/// gravity_m_s2; hard stops at the angle limits take the link's momentum.
struct JointParams {
  double pulley_radius_mm = 10.0;       ///< cable radius on the pulley [mm], (0, 100]
  double pretension_n = 1.0;            ///< cable tension of each vented muscle at 0 deg [N]
  double inertia_kg_m2 = 4.0e-4;        ///< link and pulley about the axis [kg m^2], > 0
  double link_mass_kg = 0.05;           ///< link mass [kg], >= 0
  double link_com_m = 0.075;            ///< axis to the link's centre of mass [m], >= 0
  double payload_arm_m = 0.05;          ///< axis to where the payload hangs [m], >= 0
  double viscous_n_m_s_per_rad = 0.03;  ///< joint viscous friction [N m s/rad], >= 0
  double spring_n_m_per_rad = 0.0;      ///< torsion spring towards 0 deg [N m/rad], >= 0
  double gravity_m_s2 = 9.81;           ///< [m/s^2], >= 0 (0: a horizontal joint)
  double horizontal_deg = 0.0;          ///< angle at which the link is horizontal [deg]
  double min_angle_deg = -60.0;         ///< hard stop [deg]
  double max_angle_deg = 60.0;          ///< hard stop [deg]
  double encoder_resolution_deg = 360.0 / 4096.0;  ///< encoder quantum [deg], >= 0 (0: none)

  [[nodiscard]] static auto fields() {
    using S = JointParams;
    return field_list<S>(
        "JointSimulatorParams.joint", RangeNotation::kInterval,
        field("pulley_radius_mm", &S::pulley_radius_mm, "mm", "cable radius").above(0).max(100),
        field("pretension_n", &S::pretension_n, "N", "vented cable tension at 0 deg")
            .min(0)
            .max(100),
        field("inertia_kg_m2", &S::inertia_kg_m2, "kg m^2", "link inertia").above(0).max(100),
        field("link_mass_kg", &S::link_mass_kg, "kg", "link mass").min(0).max(100),
        field("link_com_m", &S::link_com_m, "m", "axis to centre of mass").min(0).max(10),
        field("payload_arm_m", &S::payload_arm_m, "m", "axis to payload").min(0).max(10),
        field("viscous_n_m_s_per_rad", &S::viscous_n_m_s_per_rad, "N m s/rad", "viscous friction")
            .min(0)
            .max(100),
        field("spring_n_m_per_rad", &S::spring_n_m_per_rad, "N m/rad", "torsion spring")
            .min(0)
            .max(1000),
        field("gravity_m_s2", &S::gravity_m_s2, "m/s^2", "gravity").min(0).max(100),
        field("horizontal_deg", &S::horizontal_deg, "deg", "angle of the horizontal link")
            .min(-180)
            .max(180),
        field("min_angle_deg", &S::min_angle_deg, "deg", "lower hard stop").min(-170).max(170),
        field("max_angle_deg", &S::max_angle_deg, "deg", "upper hard stop")
            .above([](const S& s) { return s.min_angle_deg; }, "min_angle_deg")
            .max(170),
        field("encoder_resolution_deg", &S::encoder_resolution_deg, "deg", "encoder quantum")
            .min(0)
            .max(10));
  }
  /// Throws ConfigError("JointSimulatorParams.joint.<field>", the range).
  void validate() const { validate_fields(*this); }
};

/// Every parameter of the joint simulator; the defaults are the paper() preset.
struct JointSimulatorParams {
  JointMuscleParams flexor;
  JointMuscleParams extensor;
  JointParams joint;
  double internal_rate_hz = 1000.0;  ///< integration rate [Hz], [100, 100000]

  [[nodiscard]] static auto fields() {
    using S = JointSimulatorParams;
    return field_list<S>("JointSimulatorParams", RangeNotation::kInterval,
                         field("flexor", &S::flexor, "", "the flexor muscle"),
                         field("extensor", &S::extensor, "", "the extensor muscle"),
                         field("joint", &S::joint, "", "link, pulley and encoder"),
                         field("internal_rate_hz", &S::internal_rate_hz, "Hz", "integration rate")
                             .min(100)
                             .max(100000));
  }

  /// Two muscles of the paper's rig (SimulatorParams::paper()'s parts) on a small elbow-like
  /// link; docs/simulator.md gives the reason for each value.
  static JointSimulatorParams paper();
  /// Throws ConfigError naming the field and the allowed range: each part's list, the play
  /// elements, creep_fraction < 1 (the joint inverts the creep), the cable travel within each
  /// muscle's length between the stops, and the stiffest mechanics slow against the
  /// integration (natural frequency <= internal_rate_hz / 20).
  void validate() const;
  /// The muscle `m`'s parameters.
  const JointMuscleParams& muscle(JointMuscle m) const noexcept {
    return m == JointMuscle::kFlexor ? flexor : extensor;
  }
};

/// The digital twin of an antagonistic joint. All memory is allocated in the constructor;
/// step() is real-time safe. Deterministic: the same params, seed and calls give bit-identical
/// samples (each muscle and the encoder have their own noise stream derived from the seed).
class JointSimulator final : public JointPlant {
 public:
  /// Validates `params` (ConfigError) and resets with `seed`.
  explicit JointSimulator(const JointSimulatorParams& params = JointSimulatorParams::paper(),
                          std::uint64_t seed = 1);

  /// Both muscles vented, the link at rest where the pretension and the load balance it,
  /// virgin fibers, time 0; `seed` fixes the noise.
  void reset(std::uint64_t seed) override;
  /// Integrates `dt_s` at the internal rate with `command` at the regulators' inputs and
  /// returns the sensors at the end. A non-finite command is 0 kPa (vent); commands are clamped
  /// to [0, max_pressure_kpa]; dt_s <= 0 or non-finite advances nothing and only samples the
  /// sensors; dt_s is capped at 3600 s. Real-time safe: never throws, allocates or prints.
  JointSample step(const JointCommand& command_kpa, double dt_s) noexcept override;
  /// A constant payload weight [N] from now on (ConfigError if negative or non-finite).
  void set_load(double payload_n) override;
  /// A payload weight profile over joint time [N].
  void set_load_profile(const LoadProfile& profile) override;
  /// Time since reset [s].
  double time_s() const noexcept override { return time_s_; }
  const JointSimulatorParams& params() const noexcept { return params_; }

  /// True (noise-free) internal values, for tests and documentation.
  double true_angle_deg() const noexcept;
  double true_velocity_deg_s() const noexcept;
  double true_pressure_kpa(JointMuscle m) const noexcept;
  /// The muscle's length [mm]: the cable length when taut, its own free length when slack.
  double true_length_mm(JointMuscle m) const noexcept;
  double true_tension_n(JointMuscle m) const noexcept;
  double true_fiber_v(JointMuscle m) const noexcept;
  /// The payload weight now [N].
  double payload_n() const noexcept { return load_.at(time_s_); }

 private:
  struct MuscleState {
    MuscleState(const JointMuscleParams& p, double internal_rate_hz)
        : regulator(p.regulator, internal_rate_hz), fiber(p.fiber) {}
    sim_detail::Regulator regulator;
    sim_detail::Fiber fiber;
    sim_detail::NormalSource normal;
    std::array<double, kHysteresisElements> friction_y{};  // play outputs on s [mm]
    double creep_mm = 0.0;                                 // c
    double static_mm = 0.0;                                // s
    double length_mm = 0.0;
    double tension_n = 0.0;
    double last_command_kpa = 0.0;
  };
  void substep(const JointCommand& command_kpa, double h_s) noexcept;
  void update_muscle(std::size_t i, double cable_mm, double h_s) noexcept;
  double cable_length_mm(std::size_t i, double angle_rad) const noexcept;
  double inertia_kg_m2() const noexcept;
  double gravity_torque_n_m(double angle_rad) const noexcept;
  const JointMuscleParams& mp(std::size_t i) const noexcept {
    return i == 0 ? params_.flexor : params_.extensor;
  }

  JointSimulatorParams params_;
  LoadProfile load_{0.0};
  std::array<MuscleState, kJointMuscles> muscles_;
  std::array<double, kJointMuscles> anchor_mm_{};  // L: each cable's length at 0 deg
  double angle_rad_ = 0.0;
  double velocity_rad_s_ = 0.0;
  double time_s_ = 0.0;
};

}  // namespace pamctl
