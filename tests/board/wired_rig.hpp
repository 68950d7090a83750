#pragma once
/// @file
/// The rig simulator wired to the simulated board's pins (PtyBoard's physics): the E/P
/// regulator takes the PWM (0-5 V for 0-500 kPa, an ideal RC filter), the pressure sensor gives
/// 0.5-4.5 V for 0-500 kPa, the photo-IC its volts, the load cell 1 V per N: the defaults of
/// board::RigConfig (docs/board-protocol.md, "Rig config").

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

/// The simulated rig behind the board (seed 3, 1.5 N), its truth readable from the test.
class WiredRig {
 public:
  WiredRig() : rig_(SimulatorParams::paper(), 3) { rig_.set_load(1.5); }
  void operator()(BoardSim& b, double dt_s) {
    const double command = std::min(b.pwm_counts() * 500.0 / 1023.0, 300.0);
    const Sample s = rig_.step(command, dt_s);
    b.set_adc_mv(0, mv(0.5 + 4.0 * s.pressure_kpa / 500.0));
    b.set_adc_mv(1, mv(s.fiber));
    b.set_adc_mv(2, mv(s.load_n));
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
  double load_n_ = 1.5;
  bool load_changed_ = false;
  bool keep_history_ = false;
  std::vector<Sample> history_;
};

}  // namespace pamctl::test
