#pragma once
/// @file
/// The one interface behind which every length controller (PID, MPC) sits.

#include <cstddef>
#include <string_view>

#include <pamctl/fields.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

/// The highest pressure any pamctl controller or safety layer may command [kPa]: the rating
/// of the paper's muscle and E/P regulator (0-300 kPa). Settings above it are refused.
inline constexpr double kMaxCommandKpa = 300.0;

/// What a controller sees at one tick.
struct ControlInput {
  double time_s = 0.0;                   ///< loop time [s]
  double dt_s = 0.1;                     ///< time since the previous tick [s]
  double reference_mm = 100.0;           ///< wanted muscle length [mm]
  double length_est_mm = 100.0;          ///< estimated (or measured) muscle length [mm]
  double pressure_kpa = 0.0;             ///< measured muscle pressure [kPa]
  double load_n = 0.0;                   ///< measured or nominal load [N] (NaN when unknown)
  Status estimate_status = Status::kOk;  ///< status of the estimate
  /// Reference preview: preview_mm[k] is the wanted length at time_s + (k + 1) * dt_s [mm],
  /// k < preview_size. May be null (size 0): a controller then holds reference_mm. The caller
  /// owns the buffer; it must stay valid during update(). Used by MPC, ignored by PID.
  const double* preview_mm = nullptr;
  std::size_t preview_size = 0;  ///< number of entries in preview_mm

  /// The fields (Python bindings): data of one tick, any value. The preview, a buffer the
  /// caller owns, is not listed (Python reads a copy, ControlInput.preview_mm).
  [[nodiscard]] static auto fields() {
    using S = ControlInput;
    const auto x = [](const char* name, double S::*m, const char* unit, const char* help) {
      return field(name, m, unit, help).any_value();
    };
    return field_list<S>(
        "ControlInput", RangeNotation::kInterval, x("time_s", &S::time_s, "s", "loop time [s]"),
        x("dt_s", &S::dt_s, "s", "time since the previous tick [s]"),
        x("reference_mm", &S::reference_mm, "mm", "wanted length [mm]"),
        x("length_est_mm", &S::length_est_mm, "mm", "estimated length [mm]"),
        x("pressure_kpa", &S::pressure_kpa, "kPa", "measured pressure [kPa]"),
        x("load_n", &S::load_n, "N", "measured or nominal load [N]"),
        field("estimate_status", &S::estimate_status, "", "status of the estimate"));
  }
};

/// What a controller commands at one tick.
struct ControlOutput {
  double command_kpa = 0.0;  ///< pressure command to the E/P regulator [kPa]
  Status status = Status::kOk;
  double solve_ms = 0.0;  ///< time spent computing the command [ms] (0 for PID)

  /// The fields (Python bindings): data of one tick, any value.
  [[nodiscard]] static auto fields() {
    using S = ControlOutput;
    return field_list<S>(
        "ControlOutput", RangeNotation::kInterval,
        field("command_kpa", &S::command_kpa, "kPa", "pressure command [kPa]").any_value(),
        field("status", &S::status, "", "whether the command can be used"),
        field("solve_ms", &S::solve_ms, "ms", "time spent computing [ms]").any_value());
  }
};

/// The range a controller keeps its commands in [kPa]: its settings' min_kpa and max_kpa
/// (command_limits.hpp). SafeController refuses a controller whose range is not inside the
/// safety policy's.
struct CommandRange {
  double min_kpa = 0.0;            ///< lowest command [kPa]
  double max_kpa = 0.0;            ///< highest command [kPa]
  const char* settings = nullptr;  ///< the struct that sets it ("PidGains"); null: none stated
};

/// A length controller. A muscle shortens as pressure rises: more pressure, less length.
class Controller {
 public:
  virtual ~Controller() = default;
  /// One tick. Real-time safe: never throws, allocates or prints.
  [[nodiscard]] virtual ControlOutput update(const ControlInput& in) noexcept = 0;
  /// Forgets history; the next command starts from `initial_command_kpa` (bumpless transfer).
  /// NaN means a cold start: no previous command, the controller starts from its own state
  /// (PID: zero integral). Real-time safe.
  virtual void reset(double initial_command_kpa = 0.0) noexcept = 0;
  /// "pid", "mpc", ...
  virtual std::string_view kind() const noexcept = 0;
  /// Reference preview entries (ControlInput::preview_mm) the controller reads when called
  /// every `loop_dt_s`; 0: it reads none. Loops (ClosedLoop, the control node) hand over at
  /// least this many.
  virtual std::size_t preview_ticks(double loop_dt_s) const noexcept {
    (void)loop_dt_s;
    return 0;
  }
  /// The range its commands stay in; `settings` null (the default): it states none (an
  /// open-loop or Python controller), and only the safety policy bounds its commands.
  virtual CommandRange command_range() const noexcept { return {}; }
};

}  // namespace pamctl
