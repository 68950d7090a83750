#pragma once
/// @file
/// The Fast DDS transport (target pamctl::transport_fastdds, built when Fast DDS is found).
/// One DomainParticipant per transport (or per group of rigs: make_fastdds_transports); its
/// publishers and subscriptions are DataWriters and DataReaders with the QoS of
/// docs/transport.md. Fast DDS headers stay inside the library.

#include <memory>
#include <string>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/transport/transport.hpp>

namespace pamctl::transport {

/// Which network a participant uses.
enum class DdsProfile : std::uint8_t {
  kDefault,   ///< Fast DDS defaults: UDPv4 multicast discovery and shared memory on one host
  kLoopback,  ///< UDPv4 on 127.0.0.1 only, discovery through initial peers, builtin
              ///< transports (shared memory) and data-sharing off: nothing in /dev/shm
};

/// "default" or "loopback".
const char* to_string(DdsProfile profile) noexcept;
/// Parses "default" or "loopback"; throws ConfigError naming `field` otherwise.
[[nodiscard]] DdsProfile parse_dds_profile(const std::string& text,
                                           const char* field = "transport");

/// Settings of one Fast DDS participant.
struct FastDdsOptions {
  int domain_id = 0;                          ///< DDS domain, [0, 232]
  DdsProfile profile = DdsProfile::kDefault;  ///< network profile
  int loopback_participants = 8;  ///< kLoopback: participant ids 0..n-1 probed as peers, [1, 120]
  std::string participant_name = "pamctl";  ///< shown by DDS tools, 1..255 characters

  /// Throws ConfigError naming the field and its allowed range.
  void validate() const;
};

/// A Fast DDS failure that is not a bad setting (participant or endpoint creation refused).
class TransportError : public Error {
 public:
  using Error::Error;
};

/// A participant on `dds.domain_id` with the rig topics of `options`. Throws ConfigError for
/// invalid options, TransportError when Fast DDS refuses the participant. Deleting the
/// transport deletes the participant (after its publishers and subscriptions are gone).
std::unique_ptr<Transport> make_fastdds_transport(const TransportOptions& options,
                                                  const FastDdsOptions& dds);
/// One participant on `dds.domain_id` hosting several rigs (the muscles of a robot): one
/// transport per element of `options`, in order, all on the same DomainParticipant, which goes
/// with the last of them. Each rig has its own topics, so deadlines and liveliness stay per
/// rig. The rig names must differ. Throws as make_fastdds_transport().
std::vector<std::unique_ptr<Transport>> make_fastdds_transports(
    const std::vector<TransportOptions>& options, const FastDdsOptions& dds);

/// One DDS endpoint seen on a domain: a writer or a reader of a topic, and its participant.
struct DiscoveredEndpoint {
  std::string participant;  ///< the participant's name (ours: "pamctl_<node>_<rig>"); may be ""
  std::string topic;        ///< e.g. "pamctl/rig1/sensor" or "rt/pamctl/rig1/sensor"
  std::string type;         ///< e.g. "pamctl_msgs::msg::SensorSample"
  bool writer = false;      ///< a writer (publisher); else a reader (subscription)
};

/// Every endpoint of every participant on `dds.domain_id` that discovery reports within
/// `listen_s` seconds (0, 600], by topic: `pamctl node list`. Makes a participant of its own
/// (no endpoints) and deletes it before returning. Throws ConfigError for invalid options,
/// TransportError when Fast DDS refuses the participant.
std::vector<DiscoveredEndpoint> discover_endpoints(const FastDdsOptions& dds, double listen_s);

}  // namespace pamctl::transport
