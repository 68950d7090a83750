#pragma once
/// @file
/// The parameters of the simulated rig's parts: E/P regulator, McKibben muscle, braided fiber
/// and detector, sensors (used by RigSimulator, pamctl/sim/simulator.hpp, and by the joint's
/// muscles, pamctl/sim/joint.hpp). The equations are documented on each struct and in
/// docs/simulator.md.

#include <array>
#include <cstddef>

#include <pamctl/fields.hpp>

namespace pamctl {

/// Number of elementary hysteresis operators (play operators / Maxwell-slip elements) per
/// hysteretic path. Fixed so that the real-time state has a fixed size.
inline constexpr std::size_t kHysteresisElements = 3;

/// E/P regulator and pneumatic line: dead time, first-order lag, rate limit.
struct RegulatorParams {
  double dead_time_s = 0.08;              ///< transport delay command -> valve [s], [0, 1]
  double fill_time_constant_s = 0.30;     ///< first-order lag when filling [s], (0, 10]
  double exhaust_time_constant_s = 0.20;  ///< first-order lag when exhausting [s], (0, 10]
  double rate_limit_kpa_per_s = 500.0;    ///< max |dp/dt| of the muscle pressure [kPa/s], > 0
  double max_pressure_kpa = 500.0;        ///< supply pressure: commands are clamped [kPa], > 0

  /// The fields and their ranges (validate(), the Python attributes).
  [[nodiscard]] static auto fields() {
    using S = RegulatorParams;
    return field_list<S>(
        "SimulatorParams.regulator", RangeNotation::kInterval,
        field("dead_time_s", &S::dead_time_s, "s", "transport delay command -> valve")
            .min(0)
            .max(1),
        field("fill_time_constant_s", &S::fill_time_constant_s, "s", "lag when filling")
            .above(0)
            .max(10),
        field("exhaust_time_constant_s", &S::exhaust_time_constant_s, "s", "lag when exhausting")
            .above(0)
            .max(10),
        field("rate_limit_kpa_per_s", &S::rate_limit_kpa_per_s, "kPa/s", "max |dp/dt|").above(0),
        field("max_pressure_kpa", &S::max_pressure_kpa, "kPa", "supply pressure").above(0));
  }
  /// Throws ConfigError("SimulatorParams.regulator.<field>", the range) for a field out of range.
  void validate() const { validate_fields(*this); }
};

/// The McKibben muscle: quasi-static contraction, load effect, braid-friction hysteresis,
/// second-order mechanics.
///
/// Backbone length (no friction):
///   l_bb(p, F) = rest_length_mm + F * rest_compliance_mm_per_n / (1 + p / stiffening_kpa)
///                - max_contraction_mm * (1 - exp(-max(p - threshold_kpa, 0) / saturation_kpa))
///                  * (1 - load_contraction_loss_per_n * F)
/// Friction (Prandtl-Ishlinskii play operators of half-widths friction_play_mm on l_bb, with
/// weights friction_weights) shifts the length by phi(p) * sum_i w_i d_i with
/// phi(p) = p / (p + friction_pressure_kpa), because the braid's contact force grows with the
/// pressure (no friction in a vented muscle). Rubber viscoelasticity: a part creep_fraction of
/// that quasi-static length is reached only through a first-order creep of time constant
/// creep_time_constant_s; the mechanics (natural_frequency_hz, damping_ratio) follow the result.
struct MuscleParams {
  double rest_length_mm = 100.0;              ///< length vented and unloaded [mm], (0, 1000]
  double max_contraction_mm = 23.5;           ///< contraction asymptote [mm], [0, rest)
  double threshold_kpa = 15.0;                ///< pressure before the tube starts to expand [kPa]
  double saturation_kpa = 150.0;              ///< pressure scale of the contraction curve [kPa]
  double load_contraction_loss_per_n = 0.03;  ///< relative contraction lost per newton [1/N]
  double rest_compliance_mm_per_n = 0.30;     ///< elastic stretch under load, vented [mm/N]
  double stiffening_kpa = 100.0;              ///< pressure that halves the compliance [kPa]
  std::array<double, kHysteresisElements> friction_play_mm{1.0, 2.5, 4.5};  ///< [mm], >= 0
  std::array<double, kHysteresisElements> friction_weights{0.3, 0.3, 0.4};  ///< [-], >= 0
  double friction_pressure_kpa = 60.0;  ///< pressure at which friction is half developed
  double creep_fraction = 0.30;         ///< part of the length change that creeps [-], [0, 1]
  double creep_time_constant_s = 4.0;   ///< viscoelastic creep time constant [s], > 0
  double natural_frequency_hz = 4.0;    ///< load-muscle mass-spring frequency [Hz], > 0
  double damping_ratio = 0.9;           ///< well damped [-], > 0
  /// Clamped (hold_length): the sleeve carries the load plus this stiffness times the distance
  /// between the clamp and the muscle's unloaded length [N/mm], >= 0.
  double held_stiffness_n_per_mm = 3.0;

  /// The fields and their ranges (validate(), the Python attributes). The upper bound of
  /// natural_frequency_hz depends on the simulator's rate: SimulatorParams::validate().
  [[nodiscard]] static auto fields() {
    using S = MuscleParams;
    return field_list<S>(
        "SimulatorParams.muscle", RangeNotation::kInterval,
        field("rest_length_mm", &S::rest_length_mm, "mm", "length vented and unloaded")
            .above(0)
            .max(1000),
        field("max_contraction_mm", &S::max_contraction_mm, "mm", "contraction asymptote")
            .min(0)
            .below([](const S& m) { return m.rest_length_mm; }, "rest_length_mm"),
        field("threshold_kpa", &S::threshold_kpa, "kPa", "pressure before the tube expands").min(0),
        field("saturation_kpa", &S::saturation_kpa, "kPa", "pressure scale of the contraction")
            .above(0),
        field("load_contraction_loss_per_n", &S::load_contraction_loss_per_n, "1/N",
              "relative contraction lost per newton")
            .min(0)
            .max(0.2),
        field("rest_compliance_mm_per_n", &S::rest_compliance_mm_per_n, "mm/N",
              "elastic stretch under load, vented")
            .min(0),
        field("stiffening_kpa", &S::stiffening_kpa, "kPa", "pressure that halves the compliance")
            .above(0),
        field("friction_play_mm", &S::friction_play_mm, "mm", "friction play half-widths, >= 0"),
        field("friction_weights", &S::friction_weights, "", "friction play weights, >= 0"),
        field("friction_pressure_kpa", &S::friction_pressure_kpa, "kPa",
              "pressure at which friction is half developed")
            .above(0),
        field("creep_fraction", &S::creep_fraction, "", "part of the length change that creeps")
            .min(0)
            .max(1),
        field("creep_time_constant_s", &S::creep_time_constant_s, "s", "creep time constant")
            .above(0),
        field("natural_frequency_hz", &S::natural_frequency_hz, "Hz",
              "load-muscle mass-spring frequency (<= internal_rate_hz / 20)")
            .above(0),
        field("damping_ratio", &S::damping_ratio, "", "damping of the mechanics").above(0).max(10),
        field("held_stiffness_n_per_mm", &S::held_stiffness_n_per_mm, "N/mm",
              "stiffness of a clamped sleeve")
            .min(0));
  }
  /// Throws ConfigError("SimulatorParams.muscle.<field>", the range) for a field or a play
  /// element out of range.
  void validate() const;
};

/// The optical fiber and its photo detector: macrobending (Eq. 1), microbending from load and
/// pressure with its own hysteresis, creep and first-cycle (Mullins-like) memory, LED drift,
/// detector noise and ADC quantization.
///
/// Bend radius (Eq. 1): R = r0 / (sin(theta0) * sqrt(1 - (l / l0)^2 cos^2(theta0))).
/// Macrobending loss [dB]: macro_gain_db * exp(-R / macro_radius_mm).
/// Microbending loss [dB]: m = (1 - creep_fraction) * m_eq + creep_fraction * m_slow with
///   m_eq = [load_gain_db_per_n * T / (1 + T / load_saturation_n) * (1 + load_pressure_coupling
///          * p_h / reference_pressure_kpa) + pressure_gain_db * (p_h / reference_pressure_kpa)^
///          pressure_exponent] * (1 - memory_softening * (1 - p_h / peak)),
///   T the sleeve tension [N] (the load, or the force gauge when the length is held), p_h the
///   pressure through play operators of half-widths micro_play_kpa (the fiber's own
///   hysteresis), peak the largest p_h seen (decays towards p_h with memory_recovery_s), and
///   m_slow relaxing towards m_eq with creep_time_constant_s.
/// Detector: V = led_volts * (1 + drift) * 10^(-(macro + micro) / 10) + noise, quantized by an
/// adc_bits converter over [0, adc_full_scale_v].
struct FiberParams {
  double r0_mm = 2.5;                     ///< Eq. 1 r0: sleeve radius at l0 [mm], > 0
  double l0_mm = 100.0;                   ///< Eq. 1 l0: sleeve length at braiding [mm], > 0
  double theta0_deg = 25.0;               ///< Eq. 1 theta0: braid angle at l0 [deg], (0, 90)
  double macro_gain_db = 14.0;            ///< macrobending loss scale [dB], >= 0
  double macro_radius_mm = 5.0;           ///< decay radius of the macrobending loss [mm], > 0
  double load_gain_db_per_n = 0.35;       ///< microbending per newton of sleeve tension [dB/N]
  double load_saturation_n = 10.0;        ///< tension at which that gain halves [N], > 0
  double load_pressure_coupling = 1.0;    ///< growth of the load term at reference pressure [-]
  double pressure_gain_db = 0.55;         ///< microbending from pressure at reference [dB], >= 0
  double pressure_exponent = 2.0;         ///< shape of the pressure microbending [-], >= 1
  double reference_pressure_kpa = 300.0;  ///< normalising pressure [kPa], > 0
  std::array<double, kHysteresisElements> micro_play_kpa{8.0, 20.0, 40.0};  ///< [kPa], >= 0
  std::array<double, kHysteresisElements> micro_weights{0.1, 0.1, 0.1};     ///< [-], sum <= 1
  double creep_fraction = 0.4;         ///< part of the microbending that creeps [-], [0, 1]
  double creep_time_constant_s = 4.0;  ///< creep time constant [s], > 0
  double memory_softening = 0.10;      ///< Mullins-like softening below the past peak [-], [0,1)
  double memory_recovery_s = 120.0;    ///< time for the past peak to fade [s], > 0
  double led_volts = 2.6;              ///< detector output with no loss [V], > 0
  double led_drift_fraction = 0.0005;  ///< std of the slow LED drift (relative) [-], >= 0
  double led_drift_time_s = 300.0;     ///< correlation time of the LED drift [s], > 0
  double detector_noise_v = 0.0006;    ///< white detector noise std [V], >= 0
  int adc_bits = 12;                   ///< ADC resolution [bits], [1, 24]; 0 = no quantization
  double adc_full_scale_v = 3.3;       ///< ADC full scale [V], > 0

  /// The fields and their ranges (validate(), the Python attributes).
  [[nodiscard]] static auto fields() {
    using S = FiberParams;
    return field_list<S>(
        "SimulatorParams.fiber", RangeNotation::kInterval,
        field("r0_mm", &S::r0_mm, "mm", "Eq. 1 r0: sleeve radius at l0").above(0),
        field("l0_mm", &S::l0_mm, "mm", "Eq. 1 l0: sleeve length at braiding").above(0),
        field("theta0_deg", &S::theta0_deg, "deg", "Eq. 1 theta0: braid angle at l0")
            .above(0)
            .below(90),
        field("macro_gain_db", &S::macro_gain_db, "dB", "macrobending loss scale").min(0),
        field("macro_radius_mm", &S::macro_radius_mm, "mm", "decay radius of the macrobending")
            .above(0),
        field("load_gain_db_per_n", &S::load_gain_db_per_n, "dB/N",
              "microbending per newton of sleeve tension")
            .min(0),
        field("load_saturation_n", &S::load_saturation_n, "N", "tension that halves that gain")
            .above(0),
        field("load_pressure_coupling", &S::load_pressure_coupling, "",
              "growth of the load term at reference pressure")
            .min(0),
        field("pressure_gain_db", &S::pressure_gain_db, "dB",
              "microbending from pressure at reference")
            .min(0),
        field("pressure_exponent", &S::pressure_exponent, "", "shape of the pressure term")
            .min(1)
            .max(5),
        field("reference_pressure_kpa", &S::reference_pressure_kpa, "kPa", "normalising pressure")
            .above(0),
        field("micro_play_kpa", &S::micro_play_kpa, "kPa", "fiber play half-widths, >= 0"),
        field("micro_weights", &S::micro_weights, "", "fiber play weights, >= 0, sum <= 1"),
        field("creep_fraction", &S::creep_fraction, "", "part of the microbending that creeps")
            .min(0)
            .max(1),
        field("creep_time_constant_s", &S::creep_time_constant_s, "s", "creep time constant")
            .above(0),
        field("memory_softening", &S::memory_softening, "",
              "Mullins-like softening below the past peak")
            .min(0)
            .below(1),
        field("memory_recovery_s", &S::memory_recovery_s, "s", "time for the past peak to fade")
            .above(0),
        field("led_volts", &S::led_volts, "V", "detector output with no loss").above(0),
        field("led_drift_fraction", &S::led_drift_fraction, "", "std of the slow LED drift")
            .min(0)
            .max(0.1),
        field("led_drift_time_s", &S::led_drift_time_s, "s", "correlation time of the drift")
            .above(0),
        field("detector_noise_v", &S::detector_noise_v, "V", "white detector noise std").min(0),
        field("adc_bits", &S::adc_bits, "bits", "ADC resolution (0: no quantization)")
            .min(0)
            .max(24),
        field("adc_full_scale_v", &S::adc_full_scale_v, "V", "ADC full scale").above(0));
  }
  /// Throws ConfigError("SimulatorParams.fiber.<field>", the range) for a field or a play
  /// element out of range, or play weights that sum above 1.
  void validate() const;
};

/// The other sensors.
struct SensorParams {
  double pressure_noise_kpa = 0.2;       ///< pressure sensor white noise std [kPa], >= 0
  double pressure_resolution_kpa = 0.1;  ///< pressure sensor quantum [kPa], >= 0 (0 = none)
  double laser_noise_mm = 0.01;          ///< laser displacement meter noise std [mm], >= 0
  double laser_resolution_mm = 0.01;     ///< laser quantum [mm], >= 0 (0 = none)
  double force_noise_n = 0.005;          ///< force gauge noise std [N], >= 0

  /// The fields and their ranges (validate(), the Python attributes).
  [[nodiscard]] static auto fields() {
    using S = SensorParams;
    return field_list<S>(
        "SimulatorParams.sensors", RangeNotation::kInterval,
        field("pressure_noise_kpa", &S::pressure_noise_kpa, "kPa", "pressure noise std").min(0),
        field("pressure_resolution_kpa", &S::pressure_resolution_kpa, "kPa",
              "pressure quantum (0: none)")
            .min(0),
        field("laser_noise_mm", &S::laser_noise_mm, "mm", "laser noise std").min(0),
        field("laser_resolution_mm", &S::laser_resolution_mm, "mm", "laser quantum (0: none)")
            .min(0),
        field("force_noise_n", &S::force_noise_n, "N", "force gauge noise std").min(0));
  }
  /// Throws ConfigError("SimulatorParams.sensors.<field>", the range) for a field out of range.
  void validate() const { validate_fields(*this); }
};

/// Every parameter of the rig simulator. Plain struct with defaulted members (the defaults are
/// the paper() preset); validate() checks the ranges documented on each member.
struct SimulatorParams {
  RegulatorParams regulator;
  MuscleParams muscle;
  FiberParams fiber;
  SensorParams sensors;
  double internal_rate_hz = 1000.0;  ///< integration rate [Hz], [100, 100000]

  /// The fields: the four parts (each validated by its own list) and the rate.
  [[nodiscard]] static auto fields() {
    using S = SimulatorParams;
    return field_list<S>("SimulatorParams", RangeNotation::kInterval,
                         field("regulator", &S::regulator, "", "E/P regulator and line"),
                         field("muscle", &S::muscle, "", "the McKibben muscle"),
                         field("fiber", &S::fiber, "", "the optical fiber and its detector"),
                         field("sensors", &S::sensors, "", "the other sensors"),
                         field("internal_rate_hz", &S::internal_rate_hz, "Hz", "integration rate")
                             .min(100)
                             .max(100000));
  }

  /// The preset calibrated against the paper (Fig. 4-6, Table 2); see docs/simulator.md.
  static SimulatorParams paper();
  /// Throws ConfigError naming the field (e.g. "SimulatorParams.regulator.dead_time_s") and
  /// the allowed range if any member is out of range or non-finite: each part's validate()
  /// (its field list), internal_rate_hz, then muscle.natural_frequency_hz <= internal_rate_hz
  /// / 20.
  void validate() const;
};

}  // namespace pamctl
