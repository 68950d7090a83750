#pragma once
/// @file
/// The rig simulator: a digital twin of the paper's rig (E/P regulator, smart McKibben muscle
/// with a braided optical fiber, pressure sensor, force gauge, laser displacement meter).
/// Every phenomenon of the paper's Section 2.4 has its own named parameter; the equations and
/// the calibration are documented in docs/simulator.md.
///
/// Usage:
/// @code
///   pamctl::RigSimulator sim(pamctl::SimulatorParams::paper(), /*seed=*/7);
///   sim.set_load(1.2);
///   for (int k = 0; k < 600; ++k) {
///     const pamctl::Sample s = sim.step(/*command_kpa=*/150.0, /*dt_s=*/0.1);
///     // s.pressure_kpa, s.fiber: what an estimator sees; s.length_mm: the laser truth
///   }
/// @endcode

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include <pamctl/plant.hpp>
#include <pamctl/sample.hpp>
#include <pamctl/sim/detail/rig_parts.hpp>
#include <pamctl/sim/params.hpp>

namespace pamctl {

/// The digital twin of the paper's rig, behind the Plant interface.
///
/// State: regulator delay line and pressure, muscle hysteresis and mechanics, fiber hysteresis,
/// creep and memory, LED drift, noise generator. All memory is allocated in the constructor;
/// step() is real-time safe. Deterministic: the same params, seed and calls give bit-identical
/// samples (std::mt19937_64 with our own normal transform).
class RigSimulator final : public Plant {
 public:
  /// Validates `params` (ConfigError) and resets with `seed`.
  explicit RigSimulator(const SimulatorParams& params = SimulatorParams::paper(),
                        std::uint64_t seed = 1);

  /// Vented, at rest under the current load, released (no hold_length), virgin fiber (no
  /// history), time 0; `seed` fixes the noise.
  void reset(std::uint64_t seed) override;
  /// Integrates `dt_s` at the internal rate with `command_kpa` at the regulator input and
  /// returns the sensors at the end: time_s, pressure_kpa (measured muscle pressure, not the
  /// command), fiber [V], load_n (force gauge), length_mm (laser), command_kpa. A non-finite
  /// command is treated as 0 kPa (vent); dt_s <= 0 or non-finite advances nothing and only
  /// samples the sensors; dt_s is capped at 3600 s. Real-time safe: never throws, allocates or
  /// prints.
  Sample step(double command_kpa, double dt_s) noexcept override;
  /// A constant external load [N] from now on (ConfigError if negative or non-finite).
  void set_load(double load_n) override;
  /// A load profile over plant time.
  void set_load_profile(const LoadProfile& profile) override;
  /// Plant time since reset [s].
  double time_s() const noexcept override { return time_s_; }
  /// The parameters in use.
  const SimulatorParams& params() const noexcept { return params_; }

  /// Clamps both ends at `length_mm` (the paper's Fig. 6 experiment: length held while the
  /// pressure changes); std::nullopt releases the muscle, which then moves from there.
  void hold_length(std::optional<double> length_mm);

  /// True (noise-free) internal values, for tests and documentation.
  double true_pressure_kpa() const noexcept { return regulator_.pressure_kpa(); }
  double true_length_mm() const noexcept { return length_mm_; }
  /// Noise-free fiber output before ADC [V].
  double true_fiber_v() const noexcept;
  /// Bend radius of Eq. 1 at length `length_mm` [mm].
  double bend_radius_mm(double length_mm) const noexcept;

 private:
  void substep(double command_kpa, double h_s) noexcept;
  double tension_n() const noexcept;
  double free_length_mm(double load_n) const noexcept;

  SimulatorParams params_;
  LoadProfile load_;
  sim_detail::NormalSource normal_;
  sim_detail::Regulator regulator_;
  sim_detail::Fiber fiber_;
  double last_command_kpa_ = 0.0;
  // muscle
  std::array<double, kHysteresisElements> friction_y_{};  // play outputs on l_bb [mm]
  double backbone_mm_ = 0.0;
  double static_length_mm_ = 0.0;
  double creep_length_mm_ = 0.0;
  double length_mm_ = 0.0;
  double velocity_mm_s_ = 0.0;
  std::optional<double> held_mm_;
  double time_s_ = 0.0;
};

}  // namespace pamctl
