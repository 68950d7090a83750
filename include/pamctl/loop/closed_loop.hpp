#pragma once
/// @file
/// The closed loop Plant -> Estimator -> Controller -> Plant at a fixed rate, with a reference
/// source, a load profile, the safety policy, a log of every tick and summary metrics. Each
/// tick is one ControlStep (control_step.hpp), the step the control node runs too.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <pamctl/controllers/controller.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/dataset.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/loop/control_step.hpp>
#include <pamctl/plant.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

/// Settings of a closed-loop run.
struct ClosedLoopSettings {
  double rate_hz = 10.0;     ///< loop rate [Hz], 0.1 ... 1000 (the paper samples at 10 Hz)
  double duration_s = 60.0;  ///< logged run length [s]
  /// Time before the logged run [s]: the estimator's lookback window fills with real samples
  /// (LSTM: 30 samples = 3 s at 10 Hz) and, with preroll_closed_loop, the controller brings
  /// the muscle to the reference's starting length (as an operator would before a run).
  double preroll_s = 5.0;
  /// true: the loop runs during the pre-roll on the reference's value at t = 0 (not logged);
  /// false: the pre-roll holds `preroll_command_kpa` open loop.
  bool preroll_closed_loop = true;
  double preroll_command_kpa = 0.0;  ///< open-loop pre-roll command, and the first command
  /// Reference preview handed to the controller [ticks]; at least Controller::preview_ticks()
  /// (an MPC's whole horizon at the loop's period) whatever is set here.
  std::size_t preview_ticks = 20;
  SafetySettings safety;          ///< hold / vent / clamp / rate limit
  double settle_fraction = 0.02;  ///< settling band as a fraction of the step size (2 %)
  double settle_floor_mm = 0.0;   ///< smallest settling band half-width [mm]
  /// Each step's overshoot and settling are measured up to this long before the next step
  /// [s], [0, 60]: a controller with a reference preview (MPC, the PID's feedforward lead)
  /// starts the next step early, and that move is not part of the current step's response.
  double step_guard_s = 0.5;
  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = ClosedLoopSettings;
    return field_list<S>(
        "ClosedLoopSettings", RangeNotation::kInequality,
        field("rate_hz", &S::rate_hz, "Hz", "loop rate").min(0.1).max(1000.0),
        field("duration_s", &S::duration_s, "s", "logged run length").above(0.0).max(1e6),
        field("preroll_s", &S::preroll_s, "s", "time before the logged run").min(0.0).max(600.0),
        field("preroll_closed_loop", &S::preroll_closed_loop, "",
              "run the loop during the pre-roll (else hold preroll_command_kpa)"),
        field("preroll_command_kpa", &S::preroll_command_kpa, "kPa",
              "open-loop pre-roll command, and the first command"),
        field("preview_ticks", &S::preview_ticks, "", "reference preview handed to the controller")
            .max(10000.0),
        field("safety", &S::safety, "", "hold / vent / clamp / rate limit"),
        field("settle_fraction", &S::settle_fraction, "",
              "settling band as a fraction of the step size")
            .above(0.0)
            .below(1.0),
        field("settle_floor_mm", &S::settle_floor_mm, "mm", "smallest settling band half-width")
            .min(0.0),
        field("step_guard_s", &S::step_guard_s, "s",
              "each step is measured up to this long before the next one")
            .min(0.0)
            .max(60.0));
  }
  /// Throws ConfigError naming the field: 0.1 <= rate_hz <= 1000, 0 < duration_s <= 1e6,
  /// 0 <= preroll_s <= 600, preview_ticks <= 10000, settle_fraction in (0, 1),
  /// settle_floor_mm >= 0, 0 <= step_guard_s <= 60, plus SafetySettings::validate().
  void validate() const;
};

/// Metrics of one step of the reference (step-like references only).
struct StepMetrics {
  double time_s = 0.0;        ///< when the reference jumped (or its steep ramp began)
  double from_mm = 0.0;       ///< reference before
  double to_mm = 0.0;         ///< reference after (at the end of a steep ramp)
  double overshoot_mm = 0.0;  ///< largest excursion of the true length beyond `to_mm` [mm]
  /// Time after the jump from which the true length stays within the settling band around
  /// `to_mm` until the next step (minus the guard) [s]; NaN if it never settles.
  double settling_s = kNotMeasured;
  /// The same two for the estimated length, what the controller sees: with an estimator in
  /// the loop they separate the controller's settling from the estimate's own error (a 2 %
  /// band of a 5 mm step is 0.1 mm, about an LSTM estimate's error). NaN where the step has no
  /// finite estimate.
  double estimate_overshoot_mm = kNotMeasured;
  double estimate_settling_s = kNotMeasured;
};

/// Summary of a run.
struct LoopSummary {
  std::size_t ticks = 0;
  double tracking_rmse_mm = kNotMeasured;    ///< RMS of true length - reference (eq. 3)
  double estimation_rmse_mm = kNotMeasured;  ///< RMS of estimate - true length (eq. 3)
  double max_error_mm = kNotMeasured;        ///< max |true length - reference|
  double saturation_s = 0.0;                 ///< time with the command at 0 or 300 kPa [s]
  /// Solve times over the ticks that solved (solve_ms > 0: every MPC tick, or one per grid
  /// step of a multi-rate MPC); 0 for a PID [ms].
  double solve_ms_median = 0.0;
  double solve_ms_p99 = 0.0;
  double solve_ms_max = 0.0;
  std::size_t fallback_ticks = 0;                   ///< ticks with kSolverFailed / kDeadlineMissed
  std::size_t safety_ticks = 0;                     ///< ticks with kHolding / kVented
  std::vector<StepMetrics> steps;                   ///< one per reference jump
  double max_overshoot_mm = kNotMeasured;           ///< max over steps
  double max_settling_s = kNotMeasured;             ///< max over steps (NaN if one never settled)
  double max_estimate_overshoot_mm = kNotMeasured;  ///< as max_overshoot_mm, of the estimate
  double max_estimate_settling_s = kNotMeasured;    ///< as max_settling_s, of the estimate

  /// Calls `f(name, value)` for every scalar field, in declaration order, with the names that
  /// `pamctl track --format json` and Python's LoopSummary.to_dict() use; counts are passed as
  /// std::size_t, the rest as double (so `f` is usually a generic lambda). The one list of
  /// fields, so every output carries all of them.
  template <class F>
  void for_each_scalar(F&& f) const {
    f("ticks", ticks);
    f("tracking_rmse_mm", tracking_rmse_mm);
    f("estimation_rmse_mm", estimation_rmse_mm);
    f("max_error_mm", max_error_mm);
    f("saturation_s", saturation_s);
    f("solve_ms_median", solve_ms_median);
    f("solve_ms_p99", solve_ms_p99);
    f("solve_ms_max", solve_ms_max);
    f("fallback_ticks", fallback_ticks);
    f("safety_ticks", safety_ticks);
    f("max_overshoot_mm", max_overshoot_mm);
    f("max_settling_s", max_settling_s);
    f("max_estimate_overshoot_mm", max_estimate_overshoot_mm);
    f("max_estimate_settling_s", max_estimate_settling_s);
  }
};

/// Calls `f(name, value)` for every field of a step's metrics (see LoopSummary::for_each_scalar).
template <class F>
void for_each_field(const StepMetrics& m, F&& f) {
  f("time_s", m.time_s);
  f("from_mm", m.from_mm);
  f("to_mm", m.to_mm);
  f("overshoot_mm", m.overshoot_mm);
  f("settling_s", m.settling_s);
  f("estimate_overshoot_mm", m.estimate_overshoot_mm);
  f("estimate_settling_s", m.estimate_settling_s);
}

/// Computes the summary of a logged run (also usable on logs from elsewhere).
/// `step_times_s` are the times of reference jumps; each step is measured from its jump to
/// `step_guard_s` before the next one (to the end of the log for the last).
LoopSummary summarize(const std::vector<TickRecord>& log, const std::vector<double>& step_times_s,
                      double settle_fraction = 0.02, double settle_floor_mm = 0.0,
                      double step_guard_s = 0.0);

/// The loop. All objects passed in must outlive it. All memory (log, preview buffer) is sized
/// in the constructor; tick() does not allocate (a controller or estimator may: MPC's Ipopt
/// does, see mpc.hpp).
class ClosedLoop {
 public:
  /// Throws ConfigError for invalid settings.
  ClosedLoop(Plant& plant, Estimator& estimator, Controller& controller,
             const ReferenceSource& reference, const ClosedLoopSettings& settings = {});
  /// Resets plant (with `seed`), estimator, controller and shaper, applies `load`, runs the
  /// pre-roll and clears the log.
  void reset(std::uint64_t seed, const LoadProfile& load);
  /// One tick: the ControlStep on the latest sample (estimate, control, shape), then the plant
  /// steps by one period. Appends the TickRecord. Real-time safe in the loop's own code.
  const TickRecord& tick() noexcept;
  /// reset(seed, load) then ticks for duration_s; returns summary().
  LoopSummary run(std::uint64_t seed, const LoadProfile& load);
  /// The summary of what was logged so far.
  LoopSummary summary() const;
  /// The log so far.
  const std::vector<TickRecord>& log() const noexcept { return log_; }
  /// The log as a dataset with the columns of closed_loop_log_columns() (tick_log.hpp):
  /// time_s, reference_mm, length_mm, length_est_mm, command_kpa, pressure_kpa, fiber, load_n,
  /// solve_ms (numeric), status and estimate_status (text), and metadata command_timing=ending
  /// (command_kpa is the command in force up to the row: TickRecord::applied_kpa), rate_hz,
  /// reference, estimator and controller; ready for write_rig_log().
  Dataset log_dataset() const;
  const ClosedLoopSettings& settings() const noexcept { return settings_; }
  double dt_s() const noexcept { return dt_s_; }

 private:
  /// Steps the plant by one period with `command_kpa`; the new sample is the next tick's.
  void step_plant(double command_kpa) noexcept;

  Plant& plant_;
  const ReferenceSource& reference_;
  ClosedLoopSettings settings_;
  double dt_s_;
  ControlStep step_;
  StepInput next_;  // the latest sample, its number, and the next tick's time
  std::size_t tick_index_ = 0;
  std::size_t run_ticks_;  // ticks of duration_s: the last one is the run's end
  std::vector<TickRecord> log_;
  std::vector<double> step_times_s_;
  TickRecord last_record_;  // returned by tick() when the log is full
};

}  // namespace pamctl
