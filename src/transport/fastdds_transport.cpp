// The Fast DDS transport. Fast DDS 2.x API (package fastrtps); the only file to port for 3.x.
// Note: no `using namespace eprosima::fastdds::dds`: its Publisher would clash with ours.

#include <pamctl/transport/fastdds.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "fastdds_types.hpp"
#include "message_queue.hpp"

namespace pamctl::transport {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

const char* to_string(DdsProfile profile) noexcept {
  return profile == DdsProfile::kLoopback ? "loopback" : "default";
}

DdsProfile parse_dds_profile(const std::string& text, const char* field) {
  if (text == "default") return DdsProfile::kDefault;
  if (text == "loopback") return DdsProfile::kLoopback;
  throw ConfigError(field, "is '" + text + "', expected 'default' or 'loopback'");
}

void FastDdsOptions::validate() const {
  if (domain_id < 0 || domain_id > 232)
    throw ConfigError("FastDdsOptions.domain_id",
                      "is " + std::to_string(domain_id) + ", expected [0, 232]");
  if (loopback_participants < 1 || loopback_participants > 120)
    throw ConfigError("FastDdsOptions.loopback_participants",
                      "is " + std::to_string(loopback_participants) + ", expected [1, 120]");
  if (participant_name.empty() || participant_name.size() > 255)
    throw ConfigError("FastDdsOptions.participant_name",
                      "'" + participant_name + "' must have 1 to 255 characters");
}

namespace {

eprosima::fastrtps::Duration_t duration(double s) {
  const double whole = std::floor(s);
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(whole),
                                        static_cast<std::uint32_t>((s - whole) * 1e9));
}

bool is_stream(TopicKind kind) {
  return kind == TopicKind::kSensor || kind == TopicKind::kPressureCommand ||
         kind == TopicKind::kLengthEstimate;
}

// The QoS of docs/transport.md. Streams: best effort, keep last, deadline of
// `deadline_periods`; configuration and status: reliable, transient local. Every writer
// asserts liveliness automatically with a lease of `lease_periods`.
dds::DataWriterQos writer_qos(TopicKind kind, const TransportOptions& o, DdsProfile profile) {
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  if (is_stream(kind)) {
    q.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 4;
    q.deadline().period = duration(o.deadline_s());
  } else {
    q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = kind == TopicKind::kStatus ? 16 : 1;
  }
  q.liveliness().kind = dds::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = duration(o.lease_s());
  q.liveliness().announcement_period = duration(0.25 * o.lease_s());
  if (profile == DdsProfile::kLoopback) q.data_sharing().off();
  return q;
}

dds::DataReaderQos reader_qos(TopicKind kind, const TransportOptions& o, DdsProfile profile) {
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = static_cast<std::int32_t>(queue_depth(kind));
  if (is_stream(kind)) {
    q.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
    q.deadline().period = duration(o.deadline_s());
  } else {
    q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  }
  q.liveliness().kind = dds::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = duration(o.lease_s());
  if (profile == DdsProfile::kLoopback) q.data_sharing().off();
  return q;
}

// A participant of `o` (validated here), its discovery events going to `listener` (may be
// null). Throws TransportError when Fast DDS refuses it.
dds::DomainParticipant* create_participant(const FastDdsOptions& o,
                                           dds::DomainParticipantListener* listener) {
  o.validate();
  dds::DomainParticipantQos pqos = dds::PARTICIPANT_QOS_DEFAULT;
  pqos.name(o.participant_name);
  if (o.profile == DdsProfile::kLoopback) {
    pqos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    pqos.transport().user_transports.push_back(udp);
    // Unicast discovery to the well-known metatraffic ports of participants 0..n-1 on this
    // host (RTPS port mapping: 7400 + 250 domain + 10 + 2 participant).
    for (int pid = 0; pid < o.loopback_participants; ++pid) {
      rtps::Locator_t peer;
      rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
      peer.port = static_cast<std::uint32_t>(7400 + 250 * o.domain_id + 10 + 2 * pid);
      pqos.wire_protocol().builtin.initialPeersList.push_back(peer);
    }
  }
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipant* p = factory->create_participant(static_cast<dds::DomainId_t>(o.domain_id),
                                                          pqos, listener, dds::StatusMask::all());
  if (!p)
    throw TransportError("Fast DDS: cannot create a participant on domain " +
                         std::to_string(o.domain_id) + " with the '" + to_string(o.profile) +
                         "' profile");
  return p;
}

template <class Msg>
class DdsPublisher final : public Publisher<Msg>, public dds::DataWriterListener {
 public:
  DdsPublisher(dds::Publisher* publisher, dds::Topic* topic, const dds::DataWriterQos& qos)
      : publisher_(publisher) {
    writer_ =
        publisher_->create_datawriter(topic, qos, this, dds::StatusMask::publication_matched());
    if (!writer_)
      throw TransportError("Fast DDS: cannot create a writer on topic '" + topic->get_name() + "'");
  }
  ~DdsPublisher() override {
    writer_->set_listener(nullptr);
    publisher_->delete_datawriter(writer_);
  }
  Status publish(const Msg& msg) noexcept override {
    return writer_->write(const_cast<Msg*>(&msg)) ? Status::kOk : Status::kTransportError;
  }
  int matched_readers() const noexcept override { return matched_.load(); }
  void on_publication_matched(dds::DataWriter*,
                              const dds::PublicationMatchedStatus& info) override {
    matched_.store(info.current_count);
  }

 private:
  dds::Publisher* publisher_;
  dds::DataWriter* writer_ = nullptr;
  std::atomic<int> matched_{0};
};

template <class Msg>
class DdsSubscription final : public Subscription<Msg>, public dds::DataReaderListener {
 public:
  DdsSubscription(dds::Subscriber* subscriber, dds::Topic* topic, const dds::DataReaderQos& qos)
      : subscriber_(subscriber), queue_(queue_depth(topic_of<Msg>())) {
    dds::StatusMask mask = dds::StatusMask::data_available();
    mask << dds::StatusMask::subscription_matched() << dds::StatusMask::requested_deadline_missed()
         << dds::StatusMask::liveliness_changed() << dds::StatusMask::sample_lost()
         << dds::StatusMask::requested_incompatible_qos();
    reader_ = subscriber_->create_datareader(topic, qos, this, mask);
    if (!reader_)
      throw TransportError("Fast DDS: cannot create a reader on topic '" + topic->get_name() + "'");
  }
  ~DdsSubscription() override {
    reader_->set_listener(nullptr);
    subscriber_->delete_datareader(reader_);
  }
  bool take(Msg& out) noexcept override { return queue_.pop(out); }
  bool take_latest(Msg& out) noexcept override { return queue_.pop_latest(out); }
  bool wait(std::chrono::nanoseconds timeout) noexcept override { return queue_.wait(timeout); }
  StreamHealth health() const noexcept override { return queue_.health(); }

  // Fast DDS's threads: move every sample into our queue right away.
  void on_data_available(dds::DataReader* reader) override {
    dds::SampleInfo info;
    while (reader->take_next_sample(&scratch_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) queue_.push(scratch_);
    }
  }
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    queue_.update([&](StreamHealth& h) { h.matched_writers = s.current_count; });
  }
  void on_requested_deadline_missed(dds::DataReader*,
                                    const dds::RequestedDeadlineMissedStatus& s) override {
    queue_.update(
        [&](StreamHealth& h) { h.deadline_missed = static_cast<std::uint64_t>(s.total_count); });
  }
  void on_liveliness_changed(dds::DataReader*, const dds::LivelinessChangedStatus& s) override {
    queue_.update([&](StreamHealth& h) { h.alive_writers = s.alive_count; });
  }
  void on_requested_incompatible_qos(dds::DataReader*,
                                     const dds::RequestedIncompatibleQosStatus& s) override {
    queue_.update(
        [&](StreamHealth& h) { h.incompatible = static_cast<std::uint32_t>(s.total_count); });
  }
  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& s) override {
    queue_.update(
        [&](StreamHealth& h) { h.lost += static_cast<std::uint64_t>(s.total_count_change); });
  }

 private:
  dds::Subscriber* subscriber_;
  dds::DataReader* reader_ = nullptr;
  Msg scratch_{};
  detail::MessageQueue<Msg> queue_;
};

// One DomainParticipant with its Publisher and Subscriber, shared by every transport made on
// it (one per rig: make_fastdds_transports). Topics are made once per name and kept until the
// participant goes, with the last transport.
class SharedParticipant {
 public:
  explicit SharedParticipant(const FastDdsOptions& dds) : profile(dds.profile) {
    participant_ = create_participant(dds, nullptr);
    publisher = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (!publisher || !subscriber) {
      destroy();
      throw TransportError("Fast DDS: cannot create a publisher or subscriber");
    }
  }
  ~SharedParticipant() { destroy(); }
  SharedParticipant(const SharedParticipant&) = delete;
  SharedParticipant& operator=(const SharedParticipant&) = delete;

  // The topic `name` of Msg's type, registered with its type on first use.
  template <class Msg>
  dds::Topic* topic(const std::string& name, Naming naming) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    const std::string type = type_name(topic_of<Msg>(), naming);
    if (types_.count(type) == 0) {
      dds::TypeSupport support(new detail::MessageType<Msg>(type));
      if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK)
        throw TransportError("Fast DDS: cannot register type '" + type + "'");
      types_.insert(type);
    }
    dds::Topic* t = participant_->create_topic(name, type, dds::TOPIC_QOS_DEFAULT);
    if (!t) throw TransportError("Fast DDS: cannot create topic '" + name + "'");
    topics_.emplace(name, t);
    return t;
  }

  const DdsProfile profile;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;

 private:
  void destroy() {
    if (!participant_) return;
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
  }

  dds::DomainParticipant* participant_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, dds::Topic*> topics_;
  std::set<std::string> types_;
};

// The topics of one rig on a (possibly shared) participant.
class FastDdsTransport final : public Transport {
 public:
  FastDdsTransport(const TransportOptions& options, std::shared_ptr<SharedParticipant> participant)
      : options_(options), participant_(std::move(participant)) {}

  const TransportOptions& options() const noexcept override { return options_; }
  std::string_view kind() const noexcept override { return "fastdds"; }

 protected:
#define PAMCTL_DDS_TYPE(Msg)                                                                       \
  std::unique_ptr<Publisher<Msg>> make_publisher(const Msg*) override {                            \
    constexpr TopicKind kind = topic_of<Msg>();                                                    \
    return std::make_unique<DdsPublisher<Msg>>(participant_->publisher, topic<Msg>(),              \
                                               writer_qos(kind, options_, participant_->profile)); \
  }                                                                                                \
  std::unique_ptr<Subscription<Msg>> make_subscription(const Msg*) override {                      \
    constexpr TopicKind kind = topic_of<Msg>();                                                    \
    return std::make_unique<DdsSubscription<Msg>>(                                                 \
        participant_->subscriber, topic<Msg>(),                                                    \
        reader_qos(kind, options_, participant_->profile));                                        \
  }
  PAMCTL_DDS_TYPE(SensorSample)
  PAMCTL_DDS_TYPE(PressureCommand)
  PAMCTL_DDS_TYPE(LengthEstimate)
  PAMCTL_DDS_TYPE(LengthReference)
  PAMCTL_DDS_TYPE(NodeStatus)
#undef PAMCTL_DDS_TYPE

 private:
  template <class Msg>
  dds::Topic* topic() {
    return participant_->topic<Msg>(topic_name(options_.rig, topic_of<Msg>(), options_.naming),
                                    options_.naming);
  }

  TransportOptions options_;
  std::shared_ptr<SharedParticipant> participant_;
};

}  // namespace

std::unique_ptr<Transport> make_fastdds_transport(const TransportOptions& options,
                                                  const FastDdsOptions& dds) {
  options.validate();
  return std::make_unique<FastDdsTransport>(options, std::make_shared<SharedParticipant>(dds));
}

std::vector<std::unique_ptr<Transport>> make_fastdds_transports(
    const std::vector<TransportOptions>& options, const FastDdsOptions& dds) {
  if (options.empty())
    throw ConfigError("TransportOptions.rig", "no rig given: expected at least one");
  for (std::size_t i = 0; i < options.size(); ++i) {
    options[i].validate();
    for (std::size_t j = 0; j < i; ++j)
      if (options[j].rig == options[i].rig)
        throw ConfigError("TransportOptions.rig",
                          "'" + options[i].rig + "' is given twice: expected distinct rig names");
  }
  auto participant = std::make_shared<SharedParticipant>(dds);
  std::vector<std::unique_ptr<Transport>> out;
  out.reserve(options.size());
  for (const TransportOptions& o : options)
    out.push_back(std::make_unique<FastDdsTransport>(o, participant));
  return out;
}

namespace {

// Collects the endpoints that discovery reports, by GUID (a removed one is forgotten).
class DiscoveryListener final : public dds::DomainParticipantListener {
 public:
  void on_participant_discovery(dds::DomainParticipant*,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    names_[info.info.m_guid.guidPrefix] = info.info.m_participantName.to_string();
  }
  void on_publisher_discovery(dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    const bool gone = info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER &&
                      info.status != rtps::WriterDiscoveryInfo::CHANGED_QOS_WRITER;
    note(info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
         true, gone);
  }
  void on_subscriber_discovery(dds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    const bool gone = info.status != rtps::ReaderDiscoveryInfo::DISCOVERED_READER &&
                      info.status != rtps::ReaderDiscoveryInfo::CHANGED_QOS_READER;
    note(info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
         false, gone);
  }

  std::vector<DiscoveredEndpoint> endpoints() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<DiscoveredEndpoint> out;
    for (const auto& [guid, e] : endpoints_) {
      DiscoveredEndpoint d = e;
      const auto name = names_.find(guid.guidPrefix);
      d.participant = name != names_.end() ? name->second : "";
      out.push_back(std::move(d));
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
      return std::tie(a.topic, a.participant, a.writer) <
             std::tie(b.topic, b.participant, b.writer);
    });
    return out;
  }

 private:
  void note(const rtps::GUID_t& guid, std::string topic, std::string type, bool writer, bool gone) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (gone) {
      endpoints_.erase(guid);
      return;
    }
    DiscoveredEndpoint& e = endpoints_[guid];
    e.topic = std::move(topic);
    e.type = std::move(type);
    e.writer = writer;
  }

  mutable std::mutex mutex_;
  std::map<rtps::GuidPrefix_t, std::string> names_;
  std::map<rtps::GUID_t, DiscoveredEndpoint> endpoints_;
};

}  // namespace

std::vector<DiscoveredEndpoint> discover_endpoints(const FastDdsOptions& dds, double listen_s) {
  if (!(listen_s > 0.0 && listen_s <= 600.0))
    throw ConfigError("listen_s", "is " + std::to_string(listen_s) + ", expected (0, 600]");
  DiscoveryListener listener;
  dds::DomainParticipant* p = create_participant(dds, &listener);
  std::this_thread::sleep_for(std::chrono::duration<double>(listen_s));
  // No more events once the participant is gone; only then is the listener read.
  p->set_listener(nullptr);
  dds::DomainParticipantFactory::get_instance()->delete_participant(p);
  return listener.endpoints();
}

}  // namespace pamctl::transport
