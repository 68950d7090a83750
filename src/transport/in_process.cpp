#include <pamctl/transport/in_process.hpp>

#include <algorithm>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/error.hpp>

#include "message_queue.hpp"

namespace pamctl::transport {
namespace {

// Every subscription and publisher of one topic. The channel's mutex orders publishes with
// (un)subscriptions; queues have their own lock for the reader side.
template <class Msg>
struct Channel {
  std::mutex mutex;
  std::vector<std::shared_ptr<detail::MessageQueue<Msg>>> queues;
  // Transient-local topics (reference, status) keep each live publisher's last message.
  std::vector<std::pair<const void*, Msg>> last;
  int publishers = 0;
  bool transient_local = false;

  void set_writers_locked() {
    for (auto& q : queues) {
      q->update([&](StreamHealth& h) {
        h.matched_writers = publishers;
        h.alive_writers = publishers;
      });
    }
  }
};

}  // namespace

class InProcessBusImpl final : public InProcessBus {
 public:
  template <class Msg>
  std::shared_ptr<Channel<Msg>> channel(const std::string& topic) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& slot = channels_[topic];
    if (!slot) {
      auto c = std::make_shared<Channel<Msg>>();
      c->transient_local =
          topic_of<Msg>() == TopicKind::kStatus || topic_of<Msg>() == TopicKind::kReference;
      slot = c;
    }
    return std::static_pointer_cast<Channel<Msg>>(slot);
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<void>> channels_;
};

std::shared_ptr<InProcessBus> InProcessBus::create() {
  return std::make_shared<InProcessBusImpl>();
}

namespace {

template <class Msg>
class InProcessPublisher final : public Publisher<Msg> {
 public:
  explicit InProcessPublisher(std::shared_ptr<Channel<Msg>> c) : channel_(std::move(c)) {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    ++channel_->publishers;
    channel_->set_writers_locked();
  }
  ~InProcessPublisher() override {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    --channel_->publishers;
    auto& last = channel_->last;
    last.erase(
        std::remove_if(last.begin(), last.end(), [this](const auto& p) { return p.first == this; }),
        last.end());
    channel_->set_writers_locked();
  }
  Status publish(const Msg& msg) noexcept override {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    for (auto& q : channel_->queues) q->push(msg);
    if (channel_->transient_local) {
      for (auto& p : channel_->last) {
        if (p.first == this) {
          p.second = msg;
          return Status::kOk;
        }
      }
      // First message of this publisher: the only allocation, outside the steady state.
      try {
        channel_->last.emplace_back(this, msg);
      } catch (...) {
        return Status::kTransportError;
      }
    }
    return Status::kOk;
  }
  int matched_readers() const noexcept override {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    return static_cast<int>(channel_->queues.size());
  }

 private:
  std::shared_ptr<Channel<Msg>> channel_;
};

template <class Msg>
class InProcessSubscription final : public Subscription<Msg> {
 public:
  explicit InProcessSubscription(std::shared_ptr<Channel<Msg>> c)
      : channel_(std::move(c)),
        queue_(std::make_shared<detail::MessageQueue<Msg>>(queue_depth(topic_of<Msg>()))) {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    channel_->queues.push_back(queue_);
    const int writers = channel_->publishers;
    queue_->update([&](StreamHealth& h) {
      h.matched_writers = writers;
      h.alive_writers = writers;
    });
    for (const auto& p : channel_->last) queue_->push(p.second);
  }
  ~InProcessSubscription() override {
    std::lock_guard<std::mutex> lock(channel_->mutex);
    auto& qs = channel_->queues;
    qs.erase(std::remove(qs.begin(), qs.end(), queue_), qs.end());
  }
  bool take(Msg& out) noexcept override { return queue_->pop(out); }
  bool take_latest(Msg& out) noexcept override { return queue_->pop_latest(out); }
  bool wait(std::chrono::nanoseconds timeout) noexcept override { return queue_->wait(timeout); }
  StreamHealth health() const noexcept override { return queue_->health(); }

 private:
  std::shared_ptr<Channel<Msg>> channel_;
  std::shared_ptr<detail::MessageQueue<Msg>> queue_;
};

}  // namespace

InProcessTransport::InProcessTransport(std::shared_ptr<InProcessBus> bus, TransportOptions options)
    : bus_(std::move(bus)), options_(std::move(options)) {
  options_.validate();
  if (!bus_)
    throw ConfigError("InProcessTransport.bus", "is null; make one with InProcessBus::create()");
}

InProcessTransport::~InProcessTransport() = default;

#define PAMCTL_IN_PROCESS_TYPE(Msg)                                                      \
  std::unique_ptr<Publisher<Msg>> InProcessTransport::make_publisher(const Msg*) {       \
    auto& bus = static_cast<InProcessBusImpl&>(*bus_);                                   \
    return std::make_unique<InProcessPublisher<Msg>>(                                    \
        bus.channel<Msg>(topic_name(options_.rig, topic_of<Msg>(), options_.naming)));   \
  }                                                                                      \
  std::unique_ptr<Subscription<Msg>> InProcessTransport::make_subscription(const Msg*) { \
    auto& bus = static_cast<InProcessBusImpl&>(*bus_);                                   \
    return std::make_unique<InProcessSubscription<Msg>>(                                 \
        bus.channel<Msg>(topic_name(options_.rig, topic_of<Msg>(), options_.naming)));   \
  }

PAMCTL_IN_PROCESS_TYPE(SensorSample)
PAMCTL_IN_PROCESS_TYPE(PressureCommand)
PAMCTL_IN_PROCESS_TYPE(LengthEstimate)
PAMCTL_IN_PROCESS_TYPE(LengthReference)
PAMCTL_IN_PROCESS_TYPE(NodeStatus)
#undef PAMCTL_IN_PROCESS_TYPE

}  // namespace pamctl::transport
