#pragma once
/// @file
/// The status that every per-tick call returns instead of throwing.

#include <cstdint>

namespace pamctl {

/// Outcome of one real-time call (estimator update, controller update, plant step, transport).
enum class Status : std::uint8_t {
  kOk = 0,          ///< result valid
  kWarmingUp,       ///< result valid but based on a window not yet filled with real samples
  kInvalidInput,    ///< an input was NaN or infinite (or missing); output held
  kHolding,         ///< safety policy: the last valid command is held
  kVented,          ///< safety policy: the command was set to 0 kPa
  kSolverFailed,    ///< an optimiser failed; a fallback plan was used
  kDeadlineMissed,  ///< a computation exceeded its deadline; a fallback was used
  kSaturated,       ///< output valid but clamped to a limit
  kNotConfigured,   ///< the object was used before it was set up
  kTransportError,  ///< a message could not be sent or a peer is lost
  /// A finite input outside the plausible range the model learned from its training data;
  /// output held, the sample does not enter the window (appended: integer values of the
  /// statuses above are unchanged for logs and DDS messages).
  kOutOfRange,
  /// An input has repeated the same value for longer than the frozen-sensor limit (a sensor
  /// or its acquisition stopped updating); output held until the value changes.
  kSensorFrozen,
};

/// The last enumerator: loops over every status run from kOk to it.
inline constexpr Status kLastStatus = Status::kSensorFrozen;

/// A static, never-null name for a status ("ok", "warming_up", ...), used in logs.
constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kWarmingUp:
      return "warming_up";
    case Status::kInvalidInput:
      return "invalid_input";
    case Status::kHolding:
      return "holding";
    case Status::kVented:
      return "vented";
    case Status::kSolverFailed:
      return "solver_failed";
    case Status::kDeadlineMissed:
      return "deadline_missed";
    case Status::kSaturated:
      return "saturated";
    case Status::kNotConfigured:
      return "not_configured";
    case Status::kTransportError:
      return "transport_error";
    case Status::kOutOfRange:
      return "out_of_range";
    case Status::kSensorFrozen:
      return "sensor_frozen";
  }
  return "unknown";
}

/// True for statuses whose accompanying value may be used (ok, warming up, saturated).
constexpr bool is_usable(Status s) noexcept {
  return s == Status::kOk || s == Status::kWarmingUp || s == Status::kSaturated;
}

}  // namespace pamctl
