#pragma once
/// @file
/// Implementation detail of the simulators, not an API: the parts every simulated muscle has,
/// whether it hangs on the paper's rig (RigSimulator) or pulls on a joint (JointSimulator):
/// the E/P regulator, the braided fiber with its detector, the sensors' quantisation and the
/// deterministic noise source. The equations are documented on the parameter structs
/// (pamctl/sim/params.hpp) and in docs/simulator.md. Real-time safe once constructed.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include <pamctl/sim/params.hpp>

namespace pamctl::sim_detail {

inline constexpr double kPi = 3.14159265358979323846;

/// A play (backlash) operator of half-width r: the output follows the input only once the
/// input has moved more than r away from it. The elementary operator of Prandtl-Ishlinskii.
inline double play(double y, double x, double r) noexcept { return std::clamp(y, x - r, x + r); }

inline double quantize(double v, double quantum) noexcept {
  return quantum > 0.0 ? std::round(v / quantum) * quantum : v;
}

/// Standard normal draws: Box-Muller on 53-bit uniforms of std::mt19937_64. Unlike
/// std::normal_distribution, the same on every standard library.
class NormalSource {
 public:
  void seed(std::uint64_t s) { rng_.seed(s); }
  double operator()() noexcept {
    constexpr double kScale = 1.0 / 9007199254740992.0;                    // 2^-53
    const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * kScale;  // (0, 1]
    const double u2 = static_cast<double>(rng_() >> 11) * kScale;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::mt19937_64 rng_;
};

/// The E/P regulator and its line: a dead time (delay line at the internal rate), then a
/// first-order lag (filling slower than exhausting) and a slew-rate limit.
class Regulator {
 public:
  /// Allocates the delay line of `p.dead_time_s` at `internal_rate_hz`.
  Regulator(const RegulatorParams& p, double internal_rate_hz);
  /// Vented, the delay line full of 0 kPa.
  void reset() noexcept;
  /// One internal step of `h_s` with `command_kpa` at the input; returns the new pressure.
  double step(double command_kpa, double h_s) noexcept;
  double pressure_kpa() const noexcept { return pressure_kpa_; }

 private:
  RegulatorParams p_;
  std::vector<double> delay_line_;  // the commands of the last dead time
  std::size_t pos_ = 0;
  double pressure_kpa_ = 0.0;
};

/// The braided optical fiber and its photo detector (FiberParams): macrobending from the
/// muscle length (Eq. 1), microbending from the sleeve tension and the pressure with the
/// fiber's own hysteresis, creep and first-cycle memory, and the LED's slow drift.
class Fiber {
 public:
  explicit Fiber(const FiberParams& p) : p_(p) {}
  /// A virgin fiber (no pressure history) at rest under `tension_n`, its microbending settled;
  /// the LED at `drift` (relative).
  void reset(double tension_n, double drift) noexcept;
  /// One internal step of `h_s`: the hysteresis and memory follow `pressure_kpa`, the creep
  /// relaxes towards the equilibrium at `tension_n`, the LED drifts with the standard normal
  /// draw `drift_normal`.
  void step(double pressure_kpa, double tension_n, double h_s, double drift_normal) noexcept;
  /// Microbending loss at equilibrium under `tension_n` [dB].
  double micro_equilibrium_db(double tension_n) const noexcept;
  /// Noise-free detector output at `length_mm` and `tension_n` [V].
  double true_v(double length_mm, double tension_n) const noexcept;
  /// The reading of `true_v` with the detector noise `noise_normal` (a standard normal draw)
  /// through the ADC [V].
  double read(double true_v, double noise_normal) const noexcept;
  /// Bend radius of Eq. 1 at `length_mm` [mm].
  double bend_radius_mm(double length_mm) const noexcept;

 private:
  FiberParams p_;
  std::array<double, kHysteresisElements> micro_y_{};  // play outputs on pressure [kPa]
  double micro_pressure_kpa_ = 0.0;
  double peak_kpa_ = 0.0;
  double micro_slow_db_ = 0.0;
  double drift_ = 0.0;
};

}  // namespace pamctl::sim_detail
