#pragma once
/// @file
/// The transport between pamctl's nodes: typed publishers and subscriptions on the five
/// topics of a rig (docs/transport.md). Implementations: the in-process transport
/// (pamctl/transport/in_process.hpp, always built) and Fast DDS
/// (pamctl/transport/fastdds.hpp, target pamctl::transport_fastdds). No DDS header is needed
/// to use this interface.
///
/// Usage:
/// @code
///   auto bus = pamctl::transport::InProcessBus::create();
///   pamctl::transport::InProcessTransport a(bus, options), b(bus, options);
///   auto pub = a.publisher<pamctl::transport::SensorSample>();
///   auto sub = b.subscription<pamctl::transport::SensorSample>();
///   pub->publish(sample);
///   if (sub->wait(std::chrono::milliseconds(100))) sub->take(received);
/// @endcode

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <pamctl/status.hpp>
#include <pamctl/transport/messages.hpp>

namespace pamctl::transport {

/// The five topics of one rig.
enum class TopicKind : std::uint8_t {
  kSensor,           ///< SensorSample, rig -> controller, at the rate
  kPressureCommand,  ///< PressureCommand, controller -> rig, at the rate
  kLengthEstimate,   ///< LengthEstimate, controller -> anyone, at the rate
  kReference,        ///< LengthReference, anyone -> controller, when it changes
  kStatus,           ///< NodeStatus, every node -> anyone, on state changes
};

/// How topic and type names look on the wire.
enum class Naming : std::uint8_t {
  kNative,  ///< topic "pamctl/<rig>/sensor", type "pamctl_msgs::msg::SensorSample"
  kRos2,    ///< topic "rt/pamctl/<rig>/sensor", type "pamctl_msgs::msg::dds_::SensorSample_"
};

/// Rig names (docs/transport.md, "Topics and names"): 1 to kMaxRigSegments segments joined by
/// '/', each 1 to kMaxRigSegmentLength characters among A-Z, a-z, 0-9 and _, at most
/// kMaxRigNameLength characters in all: "rig1", "arm/biceps", "robot2/arm_l/biceps".
inline constexpr std::size_t kMaxRigSegments = 4;
inline constexpr std::size_t kMaxRigSegmentLength = 64;
inline constexpr std::size_t kMaxRigNameLength = 100;
/// The rule above in words, for error messages.
inline constexpr const char* kRigNameRule =
    "1 to 4 segments joined by '/' (e.g. arm/biceps), each 1 to 64 characters among A-Z, a-z, "
    "0-9 and _, at most 100 characters in all";
/// Why `rig` is not a rig name ("segment 2 is empty", ...), or "" when it is one.
std::string rig_name_problem(std::string_view rig);

/// The topic of `kind` for the rig `rig`, e.g. "pamctl/rig1/sensor" (kNative) or
/// "rt/pamctl/rig1/sensor" (kRos2).
std::string topic_name(std::string_view rig, TopicKind kind, Naming naming);
/// The DDS type name of the message on topic `kind`.
std::string type_name(TopicKind kind, Naming naming);
/// "sensor", "pressure_command", "length_estimate", "reference" or "status".
const char* to_string(TopicKind kind) noexcept;

/// What both ends of every stream agree on. The QoS derived from it is in docs/transport.md.
struct TransportOptions {
  std::string rig = "rig1";         ///< rig name (rig_name_problem()): "rig1", "arm/biceps"
  Naming naming = Naming::kNative;  ///< wire names (ROS 2 compatible or not)
  double rate_hz = 10.0;            ///< sensor and command rate [Hz], (0, 10000]
  double deadline_periods = 2.0;    ///< stream deadline [periods], [1, 100]
  double lease_periods = 4.0;       ///< liveliness lease [periods], [2, 1000] ...
  double min_lease_s = 0.1;         ///< ... but at least this long [s], [0.01, 60]

  /// Throws ConfigError naming the field and its allowed range.
  void validate() const;
  /// 1 / rate_hz [s].
  double period_s() const noexcept { return 1.0 / rate_hz; }
  /// Deadline of the sensor and command streams [s].
  double deadline_s() const noexcept { return deadline_periods * period_s(); }
  /// Liveliness lease of every writer [s].
  double lease_s() const noexcept;
};

/// How a subscribed stream is doing. Counters are cumulative since the subscription was made.
struct StreamHealth {
  std::uint64_t received = 0;         ///< samples delivered to this subscription
  std::uint64_t lost = 0;             ///< samples the transport knows it dropped
  std::uint64_t deadline_missed = 0;  ///< deadline periods that passed without a sample
  std::int32_t matched_writers = 0;   ///< publishers currently matched
  std::int32_t alive_writers = 0;     ///< matched publishers whose liveliness holds
  std::uint32_t incompatible = 0;     ///< publishers refused for incompatible QoS (e.g. rate)
  std::int64_t last_receive_ns = 0;   ///< steady_clock time of the last arrival; 0: never
};

/// Sends messages of type Msg on one topic.
template <class Msg>
class Publisher {
 public:
  virtual ~Publisher() = default;
  /// Sends one message. Real-time safe: never throws, allocates or prints. Returns kOk, or
  /// kTransportError when the transport could not take the message.
  virtual Status publish(const Msg& msg) noexcept = 0;
  /// Subscriptions currently matched with this publisher.
  virtual int matched_readers() const noexcept = 0;
};

/// Receives messages of type Msg on one topic into a bounded queue (filled by the transport's
/// own thread; the oldest message is dropped and counted in `lost` when it is full).
template <class Msg>
class Subscription {
 public:
  virtual ~Subscription() = default;
  /// Moves the oldest queued message into `out`; false when the queue is empty. Real-time
  /// safe.
  virtual bool take(Msg& out) noexcept = 0;
  /// Like take(), but keeps only the newest message and discards older ones; false when the
  /// queue is empty. Real-time safe.
  virtual bool take_latest(Msg& out) noexcept = 0;
  /// Blocks until a message is queued, a peer event (match, liveliness, deadline) happens or
  /// `timeout` passes. True when a message is queued. Never allocates or throws.
  virtual bool wait(std::chrono::nanoseconds timeout) noexcept = 0;
  /// Counters and peer state. Real-time safe.
  virtual StreamHealth health() const noexcept = 0;
};

/// A participant on the rig's topics: makes publishers and subscriptions. Making them may
/// allocate and throw (pamctl::Error); using them is real-time safe. A transport must outlive
/// the publishers and subscriptions it made.
class Transport {
 public:
  virtual ~Transport() = default;

  /// The options this transport was made with.
  virtual const TransportOptions& options() const noexcept = 0;
  /// "in_process", "fastdds", ...
  virtual std::string_view kind() const noexcept = 0;

  /// A publisher on the topic that carries Msg.
  template <class Msg>
  std::unique_ptr<Publisher<Msg>> publisher() {
    return make_publisher(static_cast<const Msg*>(nullptr));
  }
  /// A subscription to the topic that carries Msg.
  template <class Msg>
  std::unique_ptr<Subscription<Msg>> subscription() {
    return make_subscription(static_cast<const Msg*>(nullptr));
  }

 protected:
  // One overload per message type (the pointer argument only selects it).
  virtual std::unique_ptr<Publisher<SensorSample>> make_publisher(const SensorSample*) = 0;
  virtual std::unique_ptr<Publisher<PressureCommand>> make_publisher(const PressureCommand*) = 0;
  virtual std::unique_ptr<Publisher<LengthEstimate>> make_publisher(const LengthEstimate*) = 0;
  virtual std::unique_ptr<Publisher<LengthReference>> make_publisher(const LengthReference*) = 0;
  virtual std::unique_ptr<Publisher<NodeStatus>> make_publisher(const NodeStatus*) = 0;
  virtual std::unique_ptr<Subscription<SensorSample>> make_subscription(const SensorSample*) = 0;
  virtual std::unique_ptr<Subscription<PressureCommand>> make_subscription(
      const PressureCommand*) = 0;
  virtual std::unique_ptr<Subscription<LengthEstimate>> make_subscription(
      const LengthEstimate*) = 0;
  virtual std::unique_ptr<Subscription<LengthReference>> make_subscription(
      const LengthReference*) = 0;
  virtual std::unique_ptr<Subscription<NodeStatus>> make_subscription(const NodeStatus*) = 0;
};

/// The topic that carries Msg.
template <class Msg>
constexpr TopicKind topic_of() noexcept;
template <>
constexpr TopicKind topic_of<SensorSample>() noexcept {
  return TopicKind::kSensor;
}
template <>
constexpr TopicKind topic_of<PressureCommand>() noexcept {
  return TopicKind::kPressureCommand;
}
template <>
constexpr TopicKind topic_of<LengthEstimate>() noexcept {
  return TopicKind::kLengthEstimate;
}
template <>
constexpr TopicKind topic_of<LengthReference>() noexcept {
  return TopicKind::kReference;
}
template <>
constexpr TopicKind topic_of<NodeStatus>() noexcept {
  return TopicKind::kStatus;
}

/// Queue depth of a subscription on `kind`: deep enough for the streams that a slow reader
/// thread does not drop samples at 1 kHz.
constexpr std::size_t queue_depth(TopicKind kind) noexcept {
  return kind == TopicKind::kStatus ? 32 : kind == TopicKind::kReference ? 4 : 64;
}

}  // namespace pamctl::transport
