#pragma once
/// @file
/// The paper's experimental protocols (Section 3.1) and the simulated data sets built from
/// them: pressure patterns, the train/test/manual sets and simulate_set().

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/sim/simulator.hpp>

namespace pamctl {

/// A driving pattern of the muscle pressure.
enum class Pattern {
  kStep,      ///< 0 -> 300 kPa in 50 kPa steps of 5 s, then back down (65 s, periodic)
  kTriangle,  ///< 0 -> 300 kPa over 30 s, back to 0 over 30 s (periodic, 60 s)
  kRandom,    ///< a uniform level in [10, 300] kPa every 4 s
  kManual,    ///< a hand-turned regulator: smooth random motion in [0, 300] kPa
  /// Not the paper's: random levels in [0, 300] kPa, half of them small moves (5-60 kPa)
  /// from the last one, reached by a jump or a ramp of 5-100 kPa/s and held 2-15 s.
  kDwell,
  /// Not the paper's: smooth (cosine) glides of 0.5-8 s, three quarters of them reversals
  /// of 2-60 kPa (log-uniform) against the last move (minor loops), the others to anywhere
  /// in [0, 300] kPa; pauses of 0.5-5 s before 30 % of them.
  kGlide,
};

/// "step", "triangle", "random", "manual", "dwell", "glide".
const char* to_string(Pattern p) noexcept;
/// The pattern named `name` (as to_string); ConfigError naming the value otherwise.
Pattern pattern_from_string(std::string_view name);

/// Pattern constants of the paper [kPa, s].
inline constexpr double kPatternMaxKpa = 300.0;    ///< top of every pattern
inline constexpr double kStepIncrementKpa = 50.0;  ///< step pattern increment
inline constexpr double kStepDurationS = 5.0;      ///< step pattern hold per level
inline constexpr double kStepPeriodS = 65.0;       ///< 7 levels up + 6 down
inline constexpr double kTrianglePeriodS = 60.0;   ///< 30 s up, 30 s down
inline constexpr double kRandomMinKpa = 10.0;      ///< random pattern lower bound
inline constexpr double kRandomHoldS = 4.0;        ///< random pattern hold per level
inline constexpr double kRunDurationS = 60.0;      ///< triangle/random run length
inline constexpr double kManualDurationS = 120.0;  ///< manual run length
inline constexpr double kExciteDurationS = 120.0;  ///< dwell and glide run length

/// Command profile of a pattern [kPa], one value per output sample at rate_hz over
/// duration_s: value k is the command for t = k / rate_hz, k = 0 .. round(duration_s *
/// rate_hz) - 1. Step and triangle are periodic; random and manual depend on `seed` only
/// (deterministic). ConfigError for a non-positive or non-finite duration or rate.
std::vector<double> command_profile(Pattern p, double duration_s, double rate_hz,
                                    std::uint64_t seed);

/// The run length of a pattern in a data set [s]: 65 s step (one full up-down cycle), 60 s
/// triangle and random, 120 s manual, dwell and glide.
double run_duration_s(Pattern p) noexcept;

/// A data set of the paper.
enum class ProtocolSet {
  kTrain,   ///< step, triangle, random x loads 1.2, 1.7, 2.1, 2.6 N (12 runs)
  kTest,    ///< step, triangle, random x loads 1.4, 1.9, 2.4 N (9 runs)
  kManual,  ///< manual x 1.5 N (1 run of 2 minutes)
  /// Not the paper's: the train set's 12 runs, then dwell and glide x the same loads (20
  /// runs). Calibration runs a lab records with the laser, as the paper's, with the long
  /// holds, small moves, varied rates and reversals a closed loop drives the muscle through.
  kTrainRich,
};

/// "train", "test", "manual", "train-rich".
const char* to_string(ProtocolSet s) noexcept;
/// Every set's name, in declaration order (for messages and option checks).
std::vector<std::string> protocol_set_names();
/// The set named `name` (as to_string); ConfigError naming the value otherwise.
ProtocolSet protocol_set_from_string(std::string_view name);

/// One (pattern, load) run of a set.
struct RunSpec {
  Pattern pattern = Pattern::kStep;
  double load_n = 0.0;
};
/// The runs of a set, in the order simulate_set() produces them (pattern-major, loads
/// ascending, as the paper's Figs. 10-15).
std::vector<RunSpec> protocol_runs(ProtocolSet set);

/// Options of simulate_set().
struct SimulateOptions {
  std::uint64_t seed = 1;  ///< fixes noise and the random/manual patterns
  double rate_hz = 10.0;   ///< output sample rate [Hz], (0, internal_rate_hz]
  SimulatorParams params = SimulatorParams::paper();
  double rest_s = 10.0;  ///< vented rest before each run while the load is applied [s], >= 0
  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = SimulateOptions;
    return field_list<S>(
        "SimulateOptions", RangeNotation::kInterval,
        field("seed", &S::seed, "", "Fixes noise and random/manual patterns."),
        field("rate_hz", &S::rate_hz, "Hz", "Output sample rate (at most the internal rate).")
            .above(0.0)
            .max([](const S& s) { return s.params.internal_rate_hz; }, nullptr),
        field("params", &S::params, "", "The simulator's parameters."),
        field("rest_s", &S::rest_s, "s", "Vented rest before each run.").min(0.0).max(3600.0));
  }
  /// Throws ConfigError naming the field and allowed range.
  void validate() const;
};

/// Every (pattern, load) of the set as its own run (run ids 0..n-1, `pattern` labels, metadata
/// sim_seed, rate_hz, set, runs); columns time_s (restarting at 0 each run), pressure_kpa,
/// fiber, load_n, length_mm, command_kpa, pattern, run. The runs are measured one after the
/// other on one simulated muscle (vented for rest_s in between, not recorded), so the fiber's
/// history carries over as on the real rig; the first run of a set meets a virgin fiber.
/// Row k of a run is at time k / rate_hz; its command_kpa is the command applied during the
/// interval that ends at that row (row 0 is the state at the start of the run).
Dataset simulate_set(ProtocolSet set, const SimulateOptions& options = {});

/// Progress callback of simulate_set(): runs finished so far and the total number of runs.
using SimulateProgress = std::function<void(std::size_t done, std::size_t total)>;
/// simulate_set() reporting progress after each run.
Dataset simulate_set(ProtocolSet set, const SimulateOptions& options,
                     const SimulateProgress& progress);

}  // namespace pamctl
