#pragma once
/// @file
/// Reference sources: the wanted muscle length over time (step, triangle, sine, random steps,
/// smooth random, CSV). Used by ClosedLoop, `pamctl track` and the DDS control node. Every
/// query is const, real-time safe and deterministic (random levels come from a counter-based
/// hash of the seed, so nothing is stored or drawn at run time).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <pamctl/fields.hpp>

namespace pamctl {

/// A wanted length over time.
class ReferenceSource {
 public:
  virtual ~ReferenceSource() = default;
  /// The wanted length at `time_s` [mm]. Real-time safe.
  virtual double at(double time_s) const noexcept = 0;
  /// True if the reference jumps somewhere in (t0_s, t1_s] (a step for the step metrics).
  /// Real-time safe.
  virtual bool jumps_between(double t0_s, double t1_s) const noexcept = 0;
  /// "step", "triangle", "sine", "random", "smooth-random", "csv".
  virtual std::string_view kind() const noexcept = 0;
  /// Fills out[k] = at(t0_s + (k + 1) * dt_s) for k < n. Real-time safe.
  void preview(double t0_s, double dt_s, std::size_t n, double* out) const noexcept;
};

/// Settings shared by the built-in references. Defaults: inside 85–99 mm (issue targets).
struct ReferenceSettings {
  double min_mm = 85.0;        ///< lowest wanted length [mm]
  double max_mm = 99.0;        ///< highest wanted length [mm]
  double frequency_hz = 0.05;  ///< triangle and sine frequency [Hz]
  double hold_s = 6.0;         ///< step and random-step dwell time [s]
  std::uint64_t seed = 1;      ///< random and smooth-random levels
  /// A CSV reference's rows changing faster than this make a step for the step metrics
  /// [mm/s] (infinity: only rows with equal times, true jumps). 20 mm/s is below the
  /// simulated muscle's top speed (29-35 mm/s on full 0 <-> 300 kPa swings, any load) and far
  /// above what it tracks as a ramp: a plateau change written as a short ramp is a step.
  double step_slope_mm_per_s = 20.0;
  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = ReferenceSettings;
    return field_list<S>(
        "ReferenceSettings", RangeNotation::kInequality,
        field("min_mm", &S::min_mm, "mm", "lowest wanted length").min(20.0).max(200.0),
        field("max_mm", &S::max_mm, "mm", "highest wanted length")
            .above([](const S& s) { return s.min_mm; }, "min_mm")
            .max(200.0),
        field("frequency_hz", &S::frequency_hz, "Hz", "triangle and sine frequency")
            .above(0.0)
            .max(10.0),
        field("hold_s", &S::hold_s, "s", "step and random-step dwell time").min(0.05).max(3600.0),
        field("seed", &S::seed, "", "random and smooth-random levels"),
        field("step_slope_mm_per_s", &S::step_slope_mm_per_s, "mm/s",
              "a CSV reference changing faster than this makes a step for the metrics")
            .above(0.0)
            .infinity_allowed());
  }
  /// Throws ConfigError naming the field: 20 <= min_mm < max_mm <= 200, 0 < frequency_hz <= 10,
  /// 0.05 <= hold_s <= 3600, step_slope_mm_per_s > 0 (infinity allowed).
  void validate() const;
};

/// Steps through a fixed cycle of levels spread over [min_mm, max_mm], `hold_s` each:
/// max, mid-low, high, min, mid, ... (both directions, several sizes).
class StepReference final : public ReferenceSource {
 public:
  explicit StepReference(const ReferenceSettings& s = {});
  double at(double time_s) const noexcept override;
  bool jumps_between(double t0_s, double t1_s) const noexcept override;
  std::string_view kind() const noexcept override { return "step"; }

 private:
  ReferenceSettings s_;
};

/// Triangle wave between min_mm and max_mm, starting at max_mm going down.
class TriangleReference final : public ReferenceSource {
 public:
  explicit TriangleReference(const ReferenceSettings& s = {});
  double at(double time_s) const noexcept override;
  bool jumps_between(double, double) const noexcept override { return false; }
  std::string_view kind() const noexcept override { return "triangle"; }

 private:
  ReferenceSettings s_;
};

/// Cosine wave between min_mm and max_mm, starting at max_mm.
class SineReference final : public ReferenceSource {
 public:
  explicit SineReference(const ReferenceSettings& s = {});
  double at(double time_s) const noexcept override;
  bool jumps_between(double, double) const noexcept override { return false; }
  std::string_view kind() const noexcept override { return "sine"; }

 private:
  ReferenceSettings s_;
};

/// Random levels uniform in [min_mm, max_mm], a new one every `hold_s` (like the paper's random
/// pressure pattern, Section 3.1). With `smooth`, consecutive levels are joined by a raised
/// cosine over the whole dwell (continuous slope, "smooth random"); otherwise they are steps.
class RandomReference final : public ReferenceSource {
 public:
  RandomReference(const ReferenceSettings& s = {}, bool smooth = false);
  double at(double time_s) const noexcept override;
  bool jumps_between(double t0_s, double t1_s) const noexcept override;
  std::string_view kind() const noexcept override { return smooth_ ? "smooth-random" : "random"; }
  /// The k-th level [mm] (k = 0 is the start). Real-time safe.
  double level(std::int64_t k) const noexcept;

 private:
  ReferenceSettings s_;
  bool smooth_;
};

/// A reference read from a CSV with columns `time_s,reference_mm` (header required, `#` lines
/// ignored). Times must not decrease; two rows with the same time make a jump. Linear between
/// rows, held before the first and after the last. For the step metrics, a step starts where
/// the reference jumps or starts a run of segments, all in one direction, each at least
/// `step_slope_mm_per_s` steep (a plateau change written as a short ramp, faster than the
/// muscle can follow); the run is one step, its size the change over the whole run.
class CsvReference final : public ReferenceSource {
 public:
  /// Reads `path`. Throws DataError naming file, line, column and value for a missing file,
  /// header or column, an unparsable or non-finite value, or decreasing time.
  explicit CsvReference(const std::string& path,
                        double step_slope_mm_per_s = ReferenceSettings{}.step_slope_mm_per_s);
  /// Reads `path` like CsvReference(path) and also refuses, naming its line, a row whose
  /// reference_mm lies outside [min_mm, max_mm] (the lengths the loop can reach).
  CsvReference(const std::string& path, double min_mm, double max_mm,
               double step_slope_mm_per_s = ReferenceSettings{}.step_slope_mm_per_s);
  /// Builds from points already in memory (same rules; `name` is used in errors).
  CsvReference(std::vector<std::pair<double, double>> points, const std::string& name,
               double step_slope_mm_per_s = ReferenceSettings{}.step_slope_mm_per_s);
  double at(double time_s) const noexcept override;
  bool jumps_between(double t0_s, double t1_s) const noexcept override;
  std::string_view kind() const noexcept override { return "csv"; }
  const std::vector<std::pair<double, double>>& points() const noexcept { return points_; }
  /// Where the steps start [s], increasing (see the class comment).
  const std::vector<double>& step_times_s() const noexcept { return step_times_s_; }

 private:
  std::vector<std::pair<double, double>> points_;
  std::vector<double> step_times_s_;
};

/// Makes a reference from a spec: "step", "triangle", "sine", "random", "smooth-random", or a
/// path to a CSV file (anything else) whose every reference_mm lies inside
/// [settings.min_mm, settings.max_mm] (85-99 mm by default). Throws ConfigError for invalid
/// settings and for a near miss of a name that is no file ("stepp": the valid names and "did
/// you mean 'step'?"), DataError for a bad CSV (a row out of the range names its line).
[[nodiscard]] std::unique_ptr<ReferenceSource> make_reference(
    const std::string& spec, const ReferenceSettings& settings = {});

}  // namespace pamctl
