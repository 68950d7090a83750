#pragma once
/// @file
/// The closed loop of an antagonistic joint: each tick the joint's sensors go to an angle
/// estimator (any Estimator whose first target is `angle_deg`, fed by column name from both
/// muscles' sensors, or the encoder), the joint controller turns the angle reference and the
/// wanted co-contraction into two pressure commands, and the joint plant applies them. One log
/// holds every channel.
///
/// Usage:
/// @code
///   pamctl::JointSimulator joint;
///   pamctl::JointPidController pid;
///   pamctl::JointLoopSettings s;  // 100 Hz, 30 s, sine 0.2 Hz over +-30 deg, 150 kPa
///   pamctl::JointLoop loop(joint, nullptr, pid, s);  // nullptr: the encoder's angle
///   const pamctl::JointLoopSummary r = loop.run(/*seed=*/1, /*payload_n=*/1.0);
///   // r.angle_rmse_deg, r.co_contraction_max_error; loop.log()
/// @endcode

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <pamctl/controllers/joint_controller.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/dataset.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/joint_plant.hpp>

namespace pamctl {

/// The loop's rate, length, angle reference and co-contraction.
struct JointLoopSettings {
  double rate_hz = 100.0;            ///< control rate [Hz]
  double duration_s = 30.0;          ///< scored time [s]
  double preroll_s = 5.0;            ///< time at the reference's start before scoring [s]
  std::string reference = "sine";    ///< sine, triangle, step, random or smooth-random
  double min_deg = -30.0;            ///< lowest wanted angle [deg]
  double max_deg = 30.0;             ///< highest wanted angle [deg]
  double frequency_hz = 0.2;         ///< sine and triangle frequency [Hz]
  double hold_s = 4.0;               ///< step and random dwell [s]
  std::uint64_t reference_seed = 1;  ///< random levels
  double mean_pressure_kpa = 150.0;  ///< wanted co-contraction (flexor + extensor) / 2 [kPa]

  [[nodiscard]] static auto fields() {
    using S = JointLoopSettings;
    return field_list<S>(
        "JointLoopSettings", RangeNotation::kInterval,
        field("rate_hz", &S::rate_hz, "Hz", "control rate").min(1).max(1000),
        field("duration_s", &S::duration_s, "s", "scored time").above(0).max(86400),
        field("preroll_s", &S::preroll_s, "s", "time before scoring").min(0).max(3600),
        field("reference", &S::reference, "", "sine, triangle, step, random, smooth-random"),
        field("min_deg", &S::min_deg, "deg", "lowest wanted angle").min(-60).max(60),
        field("max_deg", &S::max_deg, "deg", "highest wanted angle")
            .above([](const S& s) { return s.min_deg; }, "min_deg")
            .max(60),
        field("frequency_hz", &S::frequency_hz, "Hz", "sine and triangle frequency")
            .above(0)
            .max(10),
        field("hold_s", &S::hold_s, "s", "step and random dwell").min(0.05).max(3600),
        field("reference_seed", &S::reference_seed, "", "random levels"),
        field("mean_pressure_kpa", &S::mean_pressure_kpa, "kPa", "wanted co-contraction")
            .min(0)
            .max(kMaxCommandKpa));
  }
  /// The most ticks a run may have, (preroll_s + duration_s) * rate_hz: its log is held in
  /// memory (about 200 bytes a tick).
  static constexpr double kMaxTicks = 1e6;
  /// Throws ConfigError naming the field and the range, the reference kind, or a run longer
  /// than kMaxTicks (naming duration_s).
  void validate() const;
};

/// How a run went (scored after the preroll).
struct JointLoopSummary {
  std::size_t ticks = 0;           ///< scored ticks
  double angle_rmse_deg = 0.0;     ///< true (encoder) angle against the reference
  double estimate_rmse_deg = 0.0;  ///< the estimate against the encoder
  /// Measured co-contraction against its reference: max |(p_f + p_e)/2 - mean| / mean over
  /// the scored ticks, and its RMS.
  double co_contraction_max_error = 0.0;
  double co_contraction_rms_error = 0.0;
  std::size_t held_ticks = 0;       ///< ticks the controller held (unusable estimate)
  std::size_t saturated_ticks = 0;  ///< ticks the pressure difference saturated
  bool stopped = false;             ///< the callback stopped the run before its end
};

/// The loop. Not real-time as a whole (it writes the log); each tick's estimator, controller
/// and plant calls are.
class JointLoop {
 public:
  /// `estimator` null: the encoder's angle is the estimate. Otherwise its first target must be
  /// `angle_deg` and its inputs columns a joint log has (`pressure_kpa_flexor`, `fiber_flexor`,
  /// ..., `payload_n`): ConfigError naming the input otherwise. The references are shared
  /// with the plant and controller, which must outlive the loop.
  JointLoop(JointPlant& plant, Estimator* estimator, JointController& controller,
            const JointLoopSettings& settings);
  /// Called before each tick with the ticks done and the total; false stops the run there
  /// (a signal, a progress bar).
  using TickCallback = std::function<bool(std::size_t done, std::size_t total)>;
  /// Resets everything with `seed`, sets the payload, runs preroll + duration (or until
  /// `keep_going` says false) and returns the summary of the ticks run; the log is log().
  JointLoopSummary run(std::uint64_t seed, double payload_n, const TickCallback& keep_going = {});
  /// Ticks of a whole run: (preroll_s + duration_s) * rate_hz.
  std::size_t total_ticks() const noexcept;
  /// The last run's log: time_s, reference_deg, angle_deg (encoder), angle_est_deg,
  /// mean_pressure_ref_kpa, per muscle M command_kpa_M (the command its row was reached under,
  /// command_timing=ending), pressure_kpa_M, fiber_M, load_n_M, length_mm_M; payload_n,
  /// status, estimate_status; preroll rows included (metadata preroll_s).
  const Dataset& log() const noexcept { return log_; }

 private:
  JointPlant& plant_;
  Estimator* estimator_;
  JointController& controller_;
  JointLoopSettings s_;
  std::unique_ptr<ReferenceSource> reference_;
  std::vector<int> input_index_;  // per estimator input: which joint channel
  Dataset log_;
};

}  // namespace pamctl
