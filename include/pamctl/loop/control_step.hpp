#pragma once
/// @file
/// One control step: the per-tick sequence that the closed loop (ClosedLoop) and the control
/// node (transport::ControlNode) share, written once. Per tick:
///
///   sample -> Estimator::update -> SafeController (safety policy -> Controller::update ->
///   CommandShaper) -> one TickRecord
///
/// Inputs: the sample with its number and loop time, the time since the previous tick, the
/// reference and its preview (preview(), filled by the caller). Output: the TickRecord, with
/// the command to apply until the next tick, its status and the estimate's status. State: the
/// estimator's, the controller's and the safety policy's, all restarted by reset().

#include <cstddef>
#include <cstdint>
#include <vector>

#include <pamctl/controllers/controller.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/sample.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

/// One tick as the loop saw it and decided it. `time_s` is loop time (0 at the end of the
/// pre-roll); the sensors are those read at `time_s`, `command_kpa` is the command decided
/// then and applied until the next tick, and `applied_kpa` the one applied up to `time_s`,
/// which a log of the ticks writes as its `command_kpa` (a rig log's row carries the command
/// in force up to the row's time).
struct TickRecord {
  double time_s = 0.0;
  double reference_mm = 0.0;
  double length_mm = kNotMeasured;  ///< true length where the plant knows it
  double length_est_mm = kNotMeasured;
  /// The command this tick decided [kPa], applied during the interval that starts at the tick;
  /// NaN on a tick that only estimated (ControlStep::observe()).
  double command_kpa = 0.0;
  /// The command in force during the interval that ended at this tick's sample [kPa]: the one
  /// the sample was reached under (StepInput::applied_kpa). A log's `command_kpa` column holds
  /// this one (docs/rig-log.md, "Command timing").
  double applied_kpa = kNotMeasured;
  double pressure_kpa = kNotMeasured;
  double fiber = kNotMeasured;
  double load_n = kNotMeasured;
  double solve_ms = 0.0;
  /// Final status of the tick (SafeController::update); the estimate's on a tick that only
  /// estimated.
  Status status = Status::kOk;
  /// The estimator's own status of the tick (ok, warming_up, invalid_input, out_of_range,
  /// sensor_frozen): why a tick was held or vented.
  Status estimate_status = Status::kOk;
  bool saturated = false;  ///< the command sat at a limit of the command range (0, 300 kPa)
  /// Number of the tick's sample in the run, from 0: SensorSample::seq in the control node,
  /// the plant samples since ClosedLoop::reset() in the closed loop (pre-roll included).
  std::uint64_t seq = 0;
  /// The run the tick belongs to, from 0: always 0 in the closed loop; the control node starts
  /// a new run (and a new time axis) whenever the samples restart after a gap or a rig restart.
  std::uint64_t run = 0;
};

/// What a ControlStep needs for one tick besides the reference preview.
struct StepInput {
  Sample sample;                       ///< the sensors read at `time_s`
  std::uint64_t seq = 0;               ///< the sample's number in the run (TickRecord::seq)
  double time_s = 0.0;                 ///< loop time [s], negative during a pre-roll
  double dt_s = 0.1;                   ///< time since the previous tick [s]
  double reference_mm = kNotMeasured;  ///< wanted length at `time_s` [mm]
  /// The command the plant ran under during the interval that ended at the sample [kPa]
  /// (TickRecord::applied_kpa); NaN when not known.
  double applied_kpa = kNotMeasured;
};

/// Loop time of tick `n` (negative during a pre-roll) at period `dt_s` [s]: n * dt_s, from
/// the count rather than a sum or a difference of times, so that it does not drift and the
/// closed loop and the control node agree to the bit.
inline double tick_time_s(std::int64_t n, double dt_s) noexcept {
  return static_cast<double>(n) * dt_s;
}

/// The one control step. All memory (the reference preview) is sized in the constructor;
/// update(), observe() and reset() never allocate, print or throw (an estimator or controller
/// may allocate: MPC's Ipopt does, see mpc.hpp). The estimator and controller must outlive it.
class ControlStep {
 public:
  /// `preview_ticks`: entries of the reference preview handed to the controller, raised to
  /// what the controller reads at this period (Controller::preview_ticks(dt_s), an MPC's whole
  /// horizon). Throws ConfigError for invalid `safety` settings.
  ControlStep(Estimator& estimator, Controller& controller, const SafetySettings& safety,
              std::size_t preview_ticks, double dt_s);

  /// Starts a run: resets the estimator, the shaper to `command_kpa` (the command the plant
  /// has: the rate limit starts from it) and the controller cold (no previous command: it
  /// never commanded this plant). Real-time safe.
  void reset(double command_kpa) noexcept;

  /// Fills the reference preview the controller sees (ControlInput::preview_mm; set before
  /// update()): the first `from_reference` entries (at most preview_size()) from `reference` at
  /// `time_s`, `time_s + dt_s`, ... (ReferenceSource::preview); the rest repeat the last of
  /// them, or `hold_mm` when there is none. Real-time safe.
  void set_preview(const ReferenceSource& reference, double time_s, double dt_s,
                   std::size_t from_reference, double hold_mm) noexcept;
  /// Sets every preview entry to `reference_mm` (a held or constant reference). Real-time safe.
  void hold_preview(double reference_mm) noexcept;
  /// Entries of the preview: at least the controller's Controller::preview_ticks().
  std::size_t preview_size() const noexcept { return preview_.size(); }

  /// One tick: estimates from `in.sample`, runs the controller behind the safety policy on the
  /// estimate, `in.reference_mm` and the preview, and fills `record` (the sample's values,
  /// the estimate, the shaped command, its status and the estimate's). The command is finite
  /// and inside [safety.min_kpa, safety.max_kpa]. Returns record.status. Real-time safe.
  [[nodiscard]] Status update(const StepInput& in, TickRecord& record) noexcept;
  /// A tick without a command (no reference yet, an open-loop pre-roll): only the estimator
  /// sees the sample; `record` gets command_kpa = NaN, solve_ms = 0 and the estimate's status
  /// as its status. Returns record.status. Real-time safe.
  [[nodiscard]] Status observe(const StepInput& in, TickRecord& record) noexcept;

  /// The controller behind the safety policy.
  const Controller& controller() const noexcept { return safe_.controller(); }
  /// The estimator the step updates.
  const Estimator& estimator() const noexcept { return estimator_; }

 private:
  Estimate estimate(const StepInput& in, TickRecord& record) noexcept;

  Estimator& estimator_;
  SafeController safe_;
  std::vector<double> preview_;
};

}  // namespace pamctl
