#pragma once
/// @file
/// The rig as controllers and transports see it: a plant that takes a pressure command and
/// returns what the sensors measured. The simulator (pamctl/sim/simulator.hpp) and hardware
/// drivers implement it; Python subclasses can too.

#include <cstdint>
#include <utility>
#include <vector>

#include <pamctl/sample.hpp>

namespace pamctl {

/// A load on the muscle over time: piecewise linear through (time_s, load_n) points, held
/// constant before the first and after the last point. One point is a constant load.
class LoadProfile {
 public:
  LoadProfile() = default;
  /// A constant load [N].
  explicit LoadProfile(double load_n) : points_{{0.0, load_n}} {}
  /// Points sorted by strictly increasing time; throws ConfigError otherwise or if empty or
  /// any load is negative or non-finite.
  explicit LoadProfile(std::vector<std::pair<double, double>> time_load_points);
  /// The load at `time_s` [N]. Real-time safe.
  double at(double time_s) const noexcept;
  const std::vector<std::pair<double, double>>& points() const noexcept { return points_; }

 private:
  std::vector<std::pair<double, double>> points_{{0.0, 1.2}};
};

/// What a plant knows of its own hardware (the simulator is always healthy): a driver whose
/// board went silent, whose line is gone or corrupted, or that restarted reports it here, and
/// the rig node vents and says so until it is healthy again.
struct PlantHealth {
  bool ok = true;            ///< sensors and actuator reachable
  const char* reason = "";   ///< a static text when not ok, e.g. "no sample from the board"
  std::uint64_t faults = 0;  ///< fault events so far
};

/// A rig: E/P regulator, muscle and sensors. step() is the per-tick call.
class Plant {
 public:
  virtual ~Plant() = default;
  /// Back to the initial state (vented, at rest); `seed` fixes every random element.
  virtual void reset(std::uint64_t seed) = 0;
  /// Applies `command_kpa` for `dt_s` seconds and returns the sensors at the end of the step
  /// (`command_kpa` and `time_s` filled in). Real-time safe: never throws, allocates or prints;
  /// a hardware plant that cannot read its sensors returns NaN fields.
  [[nodiscard]] virtual Sample step(double command_kpa, double dt_s) noexcept = 0;
  /// Sets a constant load [N] from now on.
  virtual void set_load(double load_n) = 0;
  /// Sets a load profile over plant time.
  virtual void set_load_profile(const LoadProfile& profile) = 0;
  /// Plant time since reset [s].
  virtual double time_s() const noexcept = 0;
  /// The hardware's state after the last step(); the default (a simulation) is always ok.
  /// Real-time safe.
  virtual PlantHealth health() const noexcept { return {}; }
  /// When the sensors of the last step()'s sample became available to the driver, on the
  /// steady clock [ns since its epoch] (e.g. when a board's SAMPLE frame was read from the
  /// line); 0, the default: not known, the caller takes the moment step() returned. The rig
  /// node's sensor -> command latency starts here. Real-time safe.
  virtual std::int64_t sample_time_ns() const noexcept { return 0; }
  /// True for a hardware plant whose step() blocks until the hardware's next sample (a sensor
  /// board sampling at its own rate): the hardware's clock paces the caller, which must not
  /// sleep a period on top (the rig node, docs/transport.md). False, the default: step()
  /// returns at once (a simulation) and the caller paces. Real-time safe.
  virtual bool paced_by_hardware() const noexcept { return false; }
};

}  // namespace pamctl
