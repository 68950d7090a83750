// A separate process on the Fast DDS transport for the two-process tests:
//   transport_peer relay DOMAIN FROM_RIG TO_RIG RATE_HZ [ros2]
// relays every message of the five topics of FROM_RIG to the same topic of TO_RIG until
// SIGINT/SIGTERM, then deletes its participant and exits 0.

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/transport.hpp>

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

template <class Msg>
struct Relay {
  std::unique_ptr<pamctl::transport::Subscription<Msg>> in;
  std::unique_ptr<pamctl::transport::Publisher<Msg>> out;
  Relay(pamctl::transport::Transport& from, pamctl::transport::Transport& to)
      : in(from.subscription<Msg>()), out(to.publisher<Msg>()) {}
  int pump() {
    Msg m;
    int n = 0;
    while (in->take(m)) {
      out->publish(m);
      ++n;
    }
    return n;
  }
};
}  // namespace

int main(int argc, char** argv) {
  using namespace pamctl::transport;
  if (argc < 6 || std::string(argv[1]) != "relay") {
    std::fprintf(stderr, "usage: transport_peer relay DOMAIN FROM_RIG TO_RIG RATE_HZ [ros2]\n");
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  FastDdsOptions dds;
  dds.domain_id = std::atoi(argv[2]);
  dds.profile = DdsProfile::kLoopback;
  dds.participant_name = "transport_peer";
  TransportOptions from_opt, to_opt;
  from_opt.rig = argv[3];
  to_opt.rig = argv[4];
  from_opt.rate_hz = to_opt.rate_hz = std::atof(argv[5]);
  if (argc > 6 && std::string(argv[6]) == "ros2") from_opt.naming = to_opt.naming = Naming::kRos2;
  {
    // One participant for both rigs would do; two show that topics separate rigs, not
    // participants.
    auto from = make_fastdds_transport(from_opt, dds);
    auto to = make_fastdds_transport(to_opt, dds);
    Relay<SensorSample> sensor(*from, *to);
    Relay<PressureCommand> command(*from, *to);
    Relay<LengthEstimate> estimate(*from, *to);
    Relay<LengthReference> reference(*from, *to);
    Relay<NodeStatus> status(*from, *to);
    std::printf("relay ready\n");
    std::fflush(stdout);
    while (!g_stop) {
      sensor.in->wait(std::chrono::milliseconds(2));
      sensor.pump();
      command.pump();
      estimate.pump();
      reference.pump();
      status.pump();
    }
  }
  std::printf("relay stopped\n");
  return 0;
}
