#pragma once
/// @file
/// The rig simulator wired to the simulated board's pins (PtyBoard's physics): the E/P
/// regulator takes the PWM (0-5 V for 0-500 kPa, an ideal RC filter), the pressure sensor gives
/// 0.5-4.5 V for 0-500 kPa, the photo-IC its volts, the load cell 1 V per N: the defaults of
/// board::RigConfig (docs/board-protocol.md, "Rig config"). WiredRig::Laser::kWired also wires
/// the true length to ADC3 (a laser displacement meter, 0-5 V for kMinMm ... kMinMm + kSpanMm),
/// for the firmware built with the laser channel (PAMCTL_FIRMWARE_LASER_ELF).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <vector>

#include <pamctl/sim/simulator.hpp>

#include "board_sim.hpp"

namespace pamctl::test {

inline std::uint32_t mv(double volts) {
  return static_cast<std::uint32_t>(std::lround(std::clamp(volts, 0.0, 5.0) * 1000.0));
}

/// The simulated rig behind the board (seed 3, 1.5 N by default), its truth readable from the
/// test.
class WiredRig {
 public:
  enum class Laser { kNotWired, kWired };
  /// The laser's transfer curve: 0-5 V for 70-120 mm, linear (the muscle's 76.5 ... 100.5 mm
  /// with margin). simavr reads 1023 counts per 5 V and truncates, so the board's length is
  /// kMinMm + kMmPerCount * (counts + 0.5), within half a count (0.024 mm) of the truth.
  static constexpr double kLaserMinMm = 70.0;
  static constexpr double kLaserSpanMm = 50.0;
  static constexpr double kLaserMmPerCount = kLaserSpanMm / 1023.0;

  explicit WiredRig(std::uint64_t seed = 3, double load_n = 1.5, Laser laser = Laser::kNotWired)
      : rig_(SimulatorParams::paper(), seed), load_n_(load_n), laser_(laser) {
    rig_.set_load(load_n);
  }
  void operator()(BoardSim& b, double dt_s) {
    const double command = std::min(b.pwm_counts() * 500.0 / 1023.0, 300.0);
    const Sample s = rig_.step(command, dt_s);
    b.set_adc_mv(0, mv(0.5 + 4.0 * s.pressure_kpa / 500.0));
    b.set_adc_mv(1, mv(s.fiber));
    b.set_adc_mv(2, mv(s.load_n));
    if (laser_ == Laser::kWired)
      b.set_adc_mv(3, mv(5.0 * (s.length_mm - kLaserMinMm) / kLaserSpanMm));
    std::lock_guard<std::mutex> lock(mutex_);
    if (load_changed_) {
      rig_.set_load(load_n_);
      load_changed_ = false;
    }
    truth_ = s;
    if (keep_history_) {
      Sample at = s;
      at.time_s = b.time_s();  // the board's simulated time when its pins took these values
      history_.push_back(at);
    }
  }
  /// Hangs another weight [N] (from the next millisecond on).
  void set_load(double load_n) {
    std::lock_guard<std::mutex> lock(mutex_);
    load_n_ = load_n;
    load_changed_ = true;
  }
  /// Keeps every millisecond's truth from now on (history()), for references of a recording.
  void keep_history() {
    std::lock_guard<std::mutex> lock(mutex_);
    keep_history_ = true;
  }
  /// The truth of every millisecond since keep_history(), time_s the board's simulated time.
  std::vector<Sample> history() {
    std::lock_guard<std::mutex> lock(mutex_);
    return history_;
  }
  Sample truth() {
    std::lock_guard<std::mutex> lock(mutex_);
    return truth_;
  }

 private:
  RigSimulator rig_;
  std::mutex mutex_;
  Sample truth_;
  double load_n_;
  Laser laser_;
  bool load_changed_ = false;
  bool keep_history_ = false;
  std::vector<Sample> history_;
};

}  // namespace pamctl::test
