#pragma once
/// @file
/// The safety policy every pressure command passes through, in the closed loop and in a DDS
/// control node alike: a defined safe command when the estimate or the controller fails (hold
/// the last valid command, then vent to 0 kPa), clamping to the regulator's range and a rate
/// limit. Real-time safe: no allocation after construction.

#include <limits>

#include <pamctl/controllers/command_limits.hpp>
#include <pamctl/controllers/controller.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

/// Settings of the safety policy. The defaults suit the paper's rig (0–300 kPa regulator).
struct SafetySettings {
  double min_kpa = 0.0;    ///< lowest command [kPa]; also the vent pressure
  double max_kpa = 300.0;  ///< highest command [kPa] (the paper's maximum, Section 2.4)
  /// Largest command change per second [kPa/s]; infinity disables the limit. Venting is not
  /// rate-limited (it is the safe action); the ramp back up after a vent is.
  double rate_kpa_per_s = 2000.0;
  /// How long the last valid command is held while the input is invalid [s] before venting.
  double hold_s = 0.5;

  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = SafetySettings;
    return field_list<S>(
        "SafetySettings", RangeNotation::kInequality,
        // command_limits.hpp; the policy vents to min_kpa, so it is a pressure >= 0
        min_command_field(&S::min_kpa).min(0.0).below(kMaxCommandKpa),
        max_command_field(&S::max_kpa),
        command_rate_field("rate_kpa_per_s", &S::rate_kpa_per_s).infinity_allowed(),
        field("hold_s", &S::hold_s, "s", "hold time of the last valid command before venting")
            .min(0.0)
            .max(3600.0));
  }
  /// Throws ConfigError naming the field: 0 <= min_kpa < max_kpa <= 300 (kMaxCommandKpa),
  /// rate_kpa_per_s > 0,
  /// 0 <= hold_s <= 3600 (all finite except rate_kpa_per_s, which may be infinite).
  void validate() const;
};

/// The shaped command of one tick.
struct ShapedCommand {
  double command_kpa = 0.0;     ///< what goes to the regulator [kPa]
  Status status = Status::kOk;  ///< kOk, kSaturated (clamped or rate-limited), kHolding, kVented
  bool clamped = false;         ///< the request lay outside [min_kpa, max_kpa]
};

/// Turns requested commands into safe ones. One instance per regulator channel.
///
/// Policy per tick (`dt_s` since the previous tick):
///   - valid, finite request: clamp to [min_kpa, max_kpa], then limit the change from the last
///     command to rate_kpa_per_s * dt_s; status kSaturated if either changed the request.
///   - invalid or non-finite request: hold the last command (kHolding) while the time since
///     the last valid request is <= hold_s, then command min_kpa (kVented) until a valid
///     request arrives; from there the command ramps up at the rate limit.
class CommandShaper {
 public:
  /// Throws ConfigError if `settings` is invalid.
  explicit CommandShaper(const SafetySettings& settings = {});
  /// Starts from `command_kpa` (clamped) as the last command, with no invalid time.
  void reset(double command_kpa = 0.0) noexcept;
  /// One tick. Real-time safe.
  [[nodiscard]] ShapedCommand shape(double requested_kpa, bool request_valid, double dt_s) noexcept;
  /// The last command returned [kPa].
  double last_command_kpa() const noexcept { return last_kpa_; }
  /// Time since the last valid request [s] (0 while requests are valid).
  double invalid_time_s() const noexcept { return invalid_s_; }
  /// True after the hold time ran out and until the next valid request.
  bool vented() const noexcept { return vented_; }
  const SafetySettings& settings() const noexcept { return settings_; }

 private:
  SafetySettings settings_;
  double last_kpa_ = 0.0;
  double invalid_s_ = 0.0;
  bool vented_ = false;
};

/// A controller behind the safety policy: the per-tick piece shared by ClosedLoop and the DDS
/// control node. It skips the controller while the estimate is unusable, resets it bumplessly
/// (to the command actually applied) when the estimate returns, and shapes every command. A
/// controller that ran but whose command was held or vented (it failed, or its fallback plans
/// outlasted hold_s) is not reset: it keeps its state and its work, e.g. an MPC continuing a
/// solve that ran out of budget, and its commands pass again once it succeeds.
class SafeController {
 public:
  /// `controller` must outlive this object. Throws ConfigError if `settings` is invalid, or
  /// if the controller's command range (Controller::command_range(): a PID's or MPC's min_kpa
  /// and max_kpa) is not inside [settings.min_kpa, settings.max_kpa], naming the controller's
  /// field: the policy would clamp what the controller plans with (command_limits.hpp).
  SafeController(Controller& controller, const SafetySettings& settings = {});
  /// How reset() restarts the controller.
  enum class Start {
    kBumpless,  ///< from the shaper's (clamped) initial command: it commanded this plant
    kCold,      ///< from its own state (Controller::reset(NaN)): it never commanded it
  };
  /// Resets the shaper to `initial_command_kpa` (clamped) and the controller as `start` says.
  /// Real-time safe.
  void reset(double initial_command_kpa = 0.0, Start start = Start::kBumpless) noexcept;
  /// One tick: `in.estimate_status` and `in.length_est_mm` decide whether the estimate is
  /// usable. Returns the shaped command; `status` is the shaper's status when it overrides
  /// (kHolding, kVented, kSaturated), otherwise the controller's (kOk, kSolverFailed,
  /// kDeadlineMissed, ...); `solve_ms` is the controller's. A controller that keeps failing
  /// (only fallback plans, kSolverFailed / kDeadlineMissed) for longer than `hold_s` is
  /// treated like an invalid estimate: hold, then vent, until it solves again. Real-time safe.
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept;
  /// The controller's own status of the last tick (kInvalidInput when it was skipped).
  Status controller_status() const noexcept { return controller_status_; }
  /// The last shaped command, with its clamp flag.
  const ShapedCommand& last() const noexcept { return last_; }
  const CommandShaper& shaper() const noexcept { return shaper_; }
  Controller& controller() noexcept { return controller_; }
  const Controller& controller() const noexcept { return controller_; }

 private:
  Controller& controller_;
  CommandShaper shaper_;
  ShapedCommand last_;
  Status controller_status_ = Status::kOk;
  bool was_invalid_ = false;
  double failing_s_ = 0.0;  ///< time the controller has only produced fallback plans [s]
};

}  // namespace pamctl
