#pragma once
/// @file
/// The messages pamctl's nodes exchange, as plain C++ structs. Their wire layout is
/// src/transport/idl/pamctl_msgs.idl (installed to share/pamctl/idl/); docs/transport.md.
/// No DDS header is needed to use them.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include <pamctl/sample.hpp>
#include <pamctl/status.hpp>

namespace pamctl::transport {

/// One reading of the rig's sensor board (IDL pamctl_msgs::msg::SensorSample).
struct SensorSample {
  std::int64_t stamp_ns = 0;           ///< when taken [ns, CLOCK_REALTIME since the Unix epoch]
  std::uint64_t seq = 0;               ///< 0, 1, 2, ... per rig run; a gap is a lost sample
  double pressure_kpa = kNotMeasured;  ///< muscle pressure [kPa gauge]
  double fiber = kNotMeasured;         ///< optical fiber sensor output [V]
  double load_n = kNotMeasured;        ///< load on the muscle [N]
  double length_mm = kNotMeasured;     ///< laser ground truth [mm]; NaN when no laser
};

/// The pressure the E/P regulator should apply (IDL pamctl_msgs::msg::PressureCommand).
struct PressureCommand {
  std::int64_t stamp_ns = 0;  ///< when computed [ns, CLOCK_REALTIME]
  std::uint64_t seq = 0;      ///< seq of the SensorSample this command answers
  double pressure_kpa = 0.0;  ///< commanded pressure [kPa gauge], 0..300
};

/// The estimated muscle length for one sensor sample (IDL pamctl_msgs::msg::LengthEstimate).
struct LengthEstimate {
  std::int64_t stamp_ns = 0;               ///< stamp_ns of the SensorSample it was estimated from
  std::uint64_t seq = 0;                   ///< seq of that SensorSample
  double length_mm = kNotMeasured;         ///< estimated length [mm]
  Status status = Status::kNotConfigured;  ///< the estimator's status (octet on the wire)
};

/// The wanted muscle length; the latest one holds (IDL pamctl_msgs::msg::LengthReference).
struct LengthReference {
  std::int64_t stamp_ns = 0;        ///< when set [ns, CLOCK_REALTIME]
  double length_mm = kNotMeasured;  ///< wanted length [mm]
};

/// NodeStatus.state values (IDL constants NODE_STATE_*).
enum class NodeState : std::uint8_t {
  kUnknown = 0,
  kRigWaiting = 1,         ///< rig up, no command yet: regulator at 0 kPa
  kRigRunning = 2,         ///< rig applies the latest command
  kRigVented = 3,          ///< no command for its deadline: vented to 0 kPa
  kRigStopped = 4,         ///< rig shutting down (vented)
  kControlWaiting = 5,     ///< controller up, no sensor sample yet
  kControlRunning = 6,     ///< controller commanding
  kControlSensorLost = 7,  ///< sensor deadline missed: not commanding
  kControlRigLost = 8,     ///< rig liveliness lost: not commanding
  kControlStopped = 9,     ///< controller shutting down
  kRigFault = 10,          ///< the rig's hardware failed (board silent, line gone): vented
};

/// A static name for a node state ("rig_waiting", ...).
constexpr const char* to_string(NodeState s) noexcept {
  switch (s) {
    case NodeState::kUnknown:
      return "unknown";
    case NodeState::kRigWaiting:
      return "rig_waiting";
    case NodeState::kRigRunning:
      return "rig_running";
    case NodeState::kRigVented:
      return "rig_vented";
    case NodeState::kRigStopped:
      return "rig_stopped";
    case NodeState::kControlWaiting:
      return "control_waiting";
    case NodeState::kControlRunning:
      return "control_running";
    case NodeState::kControlSensorLost:
      return "control_sensor_lost";
    case NodeState::kControlRigLost:
      return "control_rig_lost";
    case NodeState::kControlStopped:
      return "control_stopped";
    case NodeState::kRigFault:
      return "rig_fault";
  }
  return "unknown";
}

/// A node's state, published on every change (IDL pamctl_msgs::msg::NodeStatus). The message
/// is a fixed buffer so that a status can be built without allocating.
struct NodeStatus {
  /// Longest message carried (IDL `string<255>`), in bytes, without the terminating NUL.
  static constexpr std::size_t kMaxMessage = 255;
  std::int64_t stamp_ns = 0;                 ///< when the state changed [ns, CLOCK_REALTIME]
  NodeState state = NodeState::kUnknown;     ///< the new state
  std::array<char, kMaxMessage + 1> text{};  ///< NUL-terminated message; use message()

  /// The message as a view (up to the first NUL).
  std::string_view message() const noexcept;
  /// Sets the message, truncated to kMaxMessage bytes. Real-time safe.
  void set_message(std::string_view m) noexcept;
};

/// Nanoseconds of CLOCK_REALTIME since the Unix epoch: the stamp of every message. Real-time
/// safe.
std::int64_t now_stamp_ns() noexcept;

/// A SensorSample from a plant Sample (`time_s` and `command_kpa` are not carried).
SensorSample to_message(const Sample& s, std::uint64_t seq, std::int64_t stamp_ns) noexcept;

/// A plant Sample from a SensorSample; `time_s` is supplied by the receiver's clock.
Sample to_sample(const SensorSample& m, double time_s) noexcept;

}  // namespace pamctl::transport
