#pragma once
/// @file
/// Fitting a rig config from a recording (docs/board-protocol.md, "Calibrating a rig"): for
/// each channel a least-squares line `value = scale * counts + offset` through the rows of a
/// counts column (from record_staircase(), <pamctl/board/rig_recording.hpp>) against a column
/// of known reference values (a reference gauge, hung weights, the laser), and optionally the
/// regulator's kPa per setpoint count from the settled pressure of each staircase step.
///
/// Not real-time safe: allocates and throws.

#include <cstddef>
#include <string>
#include <vector>

#include <pamctl/board/board_plant.hpp>
#include <pamctl/dataset.hpp>
#include <pamctl/fields.hpp>

namespace pamctl::board {

/// A straight-line fit and how well it fits.
struct LineFit {
  double scale = 0.0;       ///< slope [unit per count]
  double offset = 0.0;      ///< intercept [unit]
  std::size_t points = 0;   ///< rows (or steps) used
  std::size_t levels = 0;   ///< distinct x values among them
  double x_min = 0.0;       ///< smallest x (counts)
  double x_max = 0.0;       ///< largest x
  double rms = 0.0;         ///< residual RMS [unit]
  double max_abs = 0.0;     ///< largest residual magnitude [unit]
  double r2 = 0.0;          ///< coefficient of determination, 1 - SSres / SStot
  double value_span = 0.0;  ///< max - min of the known values [unit]
};

/// Least squares of y = scale * x + offset (`through_origin`: offset fixed at 0). The sums are
/// taken about the means, so counts near 1023 lose no precision. Preconditions (checked by
/// calibrate_rig(), not here): equal sizes, finite values, at least 2 distinct x and y not all
/// equal; otherwise the result has a non-finite or zero scale.
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y,
                 bool through_origin = false);

/// What calibrate_rig() accepts.
struct CalibrationSettings {
  /// A fit is refused when its residual RMS exceeds this fraction of the span of its known
  /// values (max - min): 0.01 = 1 %. The quantisation of a 10-bit ADC over its full range
  /// is 0.03 %; a sensor that needs more than 1 % is not linear, or the reference was not
  /// read at the same moment as the counts. 1e-6 ... 1.
  double max_rms_fraction = 0.01;
  /// The regulator fit leaves out the rows this long after each setpoint change [s] (the
  /// pressure is still moving there). 0 ... 600.
  double settle_s = 1.0;

  /// The fields and their ranges (<pamctl/fields.hpp>): the one list validate() checks.
  [[nodiscard]] static auto fields() {
    using S = CalibrationSettings;
    return field_list<S>("CalibrationSettings", RangeNotation::kEllipsis,
                         field("max_rms_fraction", &S::max_rms_fraction, "",
                               "Largest residual RMS, a fraction of the known values' span.")
                             .min(1e-6)
                             .max(1.0),
                         field("settle_s", &S::settle_s, "s",
                               "Rows left out of the regulator fit after each setpoint change.")
                             .min(0.0)
                             .max(600.0));
  }
  /// Throws ConfigError naming the field ("CalibrationSettings.max_rms_fraction", ...) and
  /// the allowed range.
  void validate() const { validate_fields(*this); }
};

/// A channel to fit and its reference: `channel` is a rig-config channel (`pressure_kpa`,
/// `fiber`, `load_n`, `length_mm`), `column` the recording's column of known values.
struct KnownColumn {
  std::string channel;
  std::string column;
};

/// One fitted channel.
struct ChannelCalibration {
  std::string channel;        ///< `pressure_kpa`, ...
  std::string counts_column;  ///< `pressure_counts`, ...
  std::string known_column;   ///< the reference column
  std::string unit;           ///< "kPa", "V", "N", "mm"
  LineFit fit;
};

/// The regulator fit: settled pressure [kPa] = kpa_per_count * setpoint counts, one point per
/// staircase step with a non-zero setpoint (fit.scale is kpa_per_count, fit.offset 0).
struct RegulatorCalibration {
  LineFit fit;
  std::size_t rows = 0;  ///< settled rows averaged into the steps
};

/// Everything calibrate_rig() fitted, and the config with the fits applied.
struct RigCalibration {
  RigConfig config;                          ///< the base config with the fitted fields replaced
  std::vector<ChannelCalibration> channels;  ///< in the order of the KnownColumns
  bool regulator_fitted = false;
  RegulatorCalibration regulator;  ///< when regulator_fitted
};

/// The recording's counts column of a rig-config channel: "pressure_kpa" -> "pressure_counts",
/// "fiber" -> "fiber_counts", "load_n" -> "load_counts", "length_mm" -> "laser_counts"; ""
/// for another name.
std::string counts_column_of(const std::string& channel);

/// Fits the channels named in `known` (each at most once) and, with `fit_regulator`, the
/// regulator's kpa_per_count (from `setpoint_counts`, `pressure_counts` and `time_s`, the
/// pressure through the fitted pressure map if `known` has one, else through the base's), and
/// returns `base` with those fields replaced (a laser fitted on a base without one is wired
/// to channel 4). `recording` was read with every column used required (read_rig_log's own
/// errors name the line of a missing or non-finite value); `name` is its path, for messages.
/// Throws ConfigError for an unknown or repeated channel and for settings out of range, and
/// DataError naming the file and the column for: a column the recording lacks, fewer than 2
/// distinct count levels, known values that are all equal, a fit whose residual RMS exceeds
/// `settings.max_rms_fraction` of the span of its known values, a regulator fit with fewer
/// than 2 settled non-zero steps.
RigCalibration calibrate_rig(const Dataset& recording, const std::string& name,
                             const std::vector<KnownColumn>& known, bool fit_regulator,
                             const RigConfig& base, const CalibrationSettings& settings = {});

}  // namespace pamctl::board
