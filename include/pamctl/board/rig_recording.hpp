#pragma once
/// @file
/// A short recording of a rig's raw counts for calibration (docs/board-protocol.md,
/// "Calibrating a rig"): the regulator is driven through a staircase of setpoints and every
/// board sample is kept as counts, not physical units, so that `pamctl rig calibrate` can fit
/// the scales and offsets against known reference values afterwards.
///
/// Not real-time safe: record_staircase() allocates all its columns before the first step
/// (the steps themselves are BoardPlant::step(), which is), and builds a Dataset at the end.

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include <pamctl/board/board_plant.hpp>
#include <pamctl/dataset.hpp>

namespace pamctl::board {

/// The recording's column of the counts of a board channel: "pressure_counts",
/// "fiber_counts", "load_counts", "laser_counts"; "" for another id.
const char* counts_column(std::uint8_t channel);

/// The staircase a recording drives the regulator through.
struct StaircaseSettings {
  /// Pressure of each step [kPa], in order; each in [0, max_kpa] of the rig config. The
  /// default: 0, 20, 40, 60 and 80 % of max_kpa (see default_levels_kpa()).
  std::vector<double> levels_kpa;
  double hold_s = 3.0;  ///< how long each level is held [s], 0.1 ... 600
  /// The default staircase of a rig config: 0, 20, 40, 60, 80 % of its max_kpa, so that a
  /// recording never asks for the rig's full pressure.
  static std::vector<double> default_levels_kpa(const RigConfig& config);
  /// Throws ConfigError naming the field ("StaircaseSettings.levels_kpa[2]",
  /// "StaircaseSettings.hold_s") and the allowed range: at least 2 levels, each finite and in
  /// [0, max_kpa].
  void validate(const RigConfig& config) const;
};

/// Drives `plant` through the staircase (one BoardPlant::step() per board sample, at the
/// config's rate) and returns its samples as a rig log: `time_s` (the board's clock from the
/// first sample), `board_time_us`, `flags` (PAMCTL_WIRE_FLAG_*), `setpoint_counts` (the
/// setpoint sent with the step), `command_kpa` (the staircase level), then one counts column
/// per board channel (counts_column(), in the board's order). Metadata: `firmware`,
/// `rate_hz`, `adc_bits`, `setpoint_max`, `hold_s`, `missed_samples`. Vents (setpoint 0) at
/// the end. A step that got no sample adds no row (counted in `missed_samples`); throws IoError
/// with the health's reason, the level and the time when the board faults otherwise: silent for
/// more than 0.5 s, the line gone, a CRC storm, a restart (a recording with a fault in it
/// calibrates nothing). When
/// `stop` becomes true the recording ends early (vented) and what was recorded so far is returned.
Dataset record_staircase(BoardPlant& plant, const StaircaseSettings& settings,
                         const std::atomic<bool>* stop = nullptr);

}  // namespace pamctl::board
