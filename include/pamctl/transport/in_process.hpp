#pragma once
/// @file
/// A transport inside one process: every InProcessTransport made on the same InProcessBus sees
/// the others' messages, with the same topic separation (by rig and TopicKind) and the same
/// bounded queues as the DDS transport. For tests, and for running the rig and control nodes
/// as threads of one program. Liveliness: a publisher is alive from creation to destruction.
/// Deadlines are not evented (deadline_missed stays 0); nodes check arrival times themselves.

#include <memory>

#include <pamctl/transport/transport.hpp>

namespace pamctl::transport {

/// The shared medium of in-process transports. Thread-safe.
class InProcessBus {
 public:
  /// A new, empty bus.
  static std::shared_ptr<InProcessBus> create();
  virtual ~InProcessBus() = default;

 protected:
  InProcessBus() = default;
};

/// One participant on an InProcessBus.
class InProcessTransport final : public Transport {
 public:
  /// Throws ConfigError when `options` is invalid.
  InProcessTransport(std::shared_ptr<InProcessBus> bus, TransportOptions options);
  ~InProcessTransport() override;

  const TransportOptions& options() const noexcept override { return options_; }
  std::string_view kind() const noexcept override { return "in_process"; }

 protected:
  std::unique_ptr<Publisher<SensorSample>> make_publisher(const SensorSample*) override;
  std::unique_ptr<Publisher<PressureCommand>> make_publisher(const PressureCommand*) override;
  std::unique_ptr<Publisher<LengthEstimate>> make_publisher(const LengthEstimate*) override;
  std::unique_ptr<Publisher<LengthReference>> make_publisher(const LengthReference*) override;
  std::unique_ptr<Publisher<NodeStatus>> make_publisher(const NodeStatus*) override;
  std::unique_ptr<Subscription<SensorSample>> make_subscription(const SensorSample*) override;
  std::unique_ptr<Subscription<PressureCommand>> make_subscription(const PressureCommand*) override;
  std::unique_ptr<Subscription<LengthEstimate>> make_subscription(const LengthEstimate*) override;
  std::unique_ptr<Subscription<LengthReference>> make_subscription(const LengthReference*) override;
  std::unique_ptr<Subscription<NodeStatus>> make_subscription(const NodeStatus*) override;

 private:
  std::shared_ptr<InProcessBus> bus_;
  TransportOptions options_;
};

}  // namespace pamctl::transport
