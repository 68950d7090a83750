// Transport benchmarks; see docs/transport.md for how to run them and what they showed.
//
//   bench_transport latency [--samples N] [--rate-hz HZ] [--domain D] [--controller C]
//       [--estimator E] [--tool PATH-TO-pamctl]
//     Baseline: a raw Fast DDS ping-pong (this program in `pong` mode echoes each SensorSample
//     from its listener). Subject: `pamctl node control --estimator truth --controller ...`,
//     which answers each SensorSample with a PressureCommand (seq = the sample's seq). Both are
//     driven by the same pinger with the same 48-byte SensorSample, same QoS, same run.
//   bench_transport stream [--rate-hz HZ] [--duration-s S] [--domain D] [--controller C]
//       [--estimator E] [--realtime-priority P]
//     `pamctl node rig` and `pamctl node control` at the rate for the duration; reports
//     samples, lost samples and missed deadlines from the nodes' summaries.
//   bench_transport muscles [--rate-hz HZ] [--duration-s S] [--muscles N] [--processes P]
//       [--domain D] [--controller C] [--estimator E]
//     Many rigs on one domain (issue 21): first 1 muscle (one `node rig`, one `node control`),
//     then N muscles named arm/j<k>/flexor|extensor hosted by P rig processes and commanded by
//     P control processes (grouped the other way round, so every control process talks to
//     every rig process), each for the duration, in the same run. Reports each setup's
//     sensor -> command p99 latency (the rig nodes' latency_p99_us: median and worst over the
//     muscles) and lost samples (seq gaps at the control nodes), and the p99 ratios.
//   bench_transport pong DOMAIN  (internal)
//
// Raw Fast DDS with fastddsgen type support: no pamctl code on the pinging side.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "child_process.hpp"
#include "pamctl_msgs.h"
#include "pamctl_msgsPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
namespace msg = pamctl_msgs::msg;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

// One loopback participant (the profile of docs/transport.md).
struct Participant {
  explicit Participant(int domain, const char* name) {
    fdds::DomainParticipantQos q;
    q.name(name);
    q.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    q.transport().user_transports.push_back(udp);
    for (int pid = 0; pid < 8; ++pid) {
      eprosima::fastrtps::rtps::Locator_t l;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(l, 127, 0, 0, 1);
      l.port = static_cast<uint32_t>(7400 + 250 * domain + 10 + 2 * pid);
      q.wire_protocol().builtin.initialPeersList.push_back(l);
    }
    p = fdds::DomainParticipantFactory::get_instance()->create_participant(domain, q);
    if (!p) std::exit(1);
    pub = p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~Participant() {
    p->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(p);
  }
  fdds::Topic* topic(const std::string& name, fdds::TopicDataType* type) {
    fdds::TypeSupport ts(type);
    ts.register_type(p);
    return p->create_topic(name, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }
  // The stream QoS of docs/transport.md, so that pamctl's endpoints match.
  fdds::DataWriter* writer(fdds::Topic* t, double rate_hz) {
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().depth = 4;
    q.deadline().period = eprosima::fastrtps::Duration_t(2.0 / rate_hz);
    const double lease = std::max(4.0 / rate_hz, 0.1);
    q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(lease);
    q.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0.25 * lease);
    q.data_sharing().off();
    return pub->create_datawriter(t, q);
  }
  fdds::DataReader* reader(fdds::Topic* t, double rate_hz, fdds::DataReaderListener* l) {
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().depth = 64;
    q.deadline().period = eprosima::fastrtps::Duration_t(2.0 / rate_hz);
    q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(std::max(4.0 / rate_hz, 0.1));
    q.data_sharing().off();
    return sub->create_datareader(t, q, l);
  }
  fdds::DomainParticipant* p;
  fdds::Publisher* pub;
  fdds::Subscriber* sub;
};

volatile std::sig_atomic_t g_stop = 0;

// pong: echo every SensorSample from the listener, the cheapest possible reply.
struct Echo : fdds::DataReaderListener {
  fdds::DataWriter* out = nullptr;
  void on_data_available(fdds::DataReader* r) override {
    msg::SensorSample s;
    fdds::SampleInfo info;
    while (r->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) out->write(&s);
  }
};

int run_pong(int domain, double rate_hz) {
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::signal(SIGTERM, [](int) { g_stop = 1; });
  Participant part(domain, "bench_pong");
  auto* in = part.topic("bench/ping", new msg::SensorSamplePubSubType);
  auto* out = part.topic("bench/pong", new msg::SensorSamplePubSubType);
  Echo echo;
  echo.out = part.writer(out, rate_hz);
  part.reader(in, rate_hz, &echo);
  std::printf("pong ready\n");
  std::fflush(stdout);
  while (!g_stop) std::this_thread::sleep_for(20ms);
  return 0;
}

// The pinger: sends SensorSamples at `rate_hz` on `out`, records when each seq comes back on
// `in` (PressureCommand or SensorSample echo).
template <class Reply>
struct Pinger : fdds::DataReaderListener {
  std::mutex m;
  std::vector<std::int64_t> sent, back;
  void on_data_available(fdds::DataReader* r) override {
    Reply x;
    fdds::SampleInfo info;
    while (r->take_next_sample(&x, &info) == ReturnCode_t::RETCODE_OK) {
      const std::int64_t t = now_ns();
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(m);
      if (x.seq() < back.size() && back[x.seq()] == 0) back[x.seq()] = t;
    }
  }
};

struct LatencyResult {
  double median_us = NAN, p99_us = NAN;
  std::size_t replies = 0, sent = 0;
};

template <class ReplyPubSub, class Reply>
LatencyResult ping(Participant& part, const std::string& out_topic, const std::string& out_type,
                   const std::string& in_topic, const std::string& in_type, int samples,
                   double rate_hz) {
  auto* out_type_support = new msg::SensorSamplePubSubType;
  out_type_support->setName(out_type.c_str());
  auto* in_type_support = new ReplyPubSub;
  in_type_support->setName(in_type.c_str());
  auto* out_t = part.topic(out_topic, out_type_support);
  auto* in_t = part.topic(in_topic, in_type_support);
  Pinger<Reply> pinger;
  const int warmup = static_cast<int>(rate_hz);  // one second, not measured
  pinger.sent.assign(static_cast<std::size_t>(samples + warmup), 0);
  pinger.back.assign(pinger.sent.size(), 0);
  auto* w = part.writer(out_t, rate_hz);
  auto* r = part.reader(in_t, rate_hz, &pinger);
  // Wait for both directions to match.
  fdds::PublicationMatchedStatus pm;
  fdds::SubscriptionMatchedStatus sm;
  const auto end = Clock::now() + 20s;
  do {
    std::this_thread::sleep_for(20ms);
    w->get_publication_matched_status(pm);
    r->get_subscription_matched_status(sm);
  } while ((pm.current_count == 0 || sm.current_count == 0) && Clock::now() < end);
  std::this_thread::sleep_for(300ms);
  const std::int64_t period = static_cast<std::int64_t>(1e9 / rate_hz);
  std::int64_t next = now_ns();
  for (std::size_t i = 0; i < pinger.sent.size(); ++i) {
    msg::SensorSample s;
    s.seq(i);
    s.stamp_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                   std::chrono::system_clock::now().time_since_epoch())
                   .count());
    s.pressure_kpa(100.0);
    s.fiber(1.9);
    s.load_n(1.2);
    s.length_mm(95.0);
    {
      std::lock_guard<std::mutex> lock(pinger.m);
      pinger.sent[i] = now_ns();
    }
    w->write(&s);
    next += period;
    std::this_thread::sleep_for(
        std::chrono::nanoseconds(std::max<std::int64_t>(0, next - now_ns())));
  }
  std::this_thread::sleep_for(200ms);
  part.sub->delete_datareader(r);
  part.pub->delete_datawriter(w);
  LatencyResult res;
  std::vector<double> us;
  for (std::size_t i = static_cast<std::size_t>(warmup); i < pinger.sent.size(); ++i)
    if (pinger.back[i] != 0)
      us.push_back(static_cast<double>(pinger.back[i] - pinger.sent[i]) * 1e-3);
  res.sent = static_cast<std::size_t>(samples);
  res.replies = us.size();
  if (!us.empty()) {
    std::sort(us.begin(), us.end());
    res.median_us = us[us.size() / 2];
    res.p99_us = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  }
  return res;
}

std::string arg(int argc, char** argv, const char* name, const char* def) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], name) == 0) return argv[i + 1];
  return def;
}

int run_latency(int argc, char** argv) {
  const int samples = std::stoi(arg(argc, argv, "--samples", "5000"));
  const double rate_hz = std::stod(arg(argc, argv, "--rate-hz", "500"));
  const int domain = std::stoi(arg(argc, argv, "--domain", "90"));
  const std::string controller = arg(argc, argv, "--controller", "constant");
  const std::string estimator = arg(argc, argv, "--estimator", "truth");
  const std::string tool = arg(argc, argv, "--tool", PAMCTL_TOOL_PATH);
  const std::string rate = std::to_string(rate_hz);
  Participant part(domain, "bench_ping");

  pamctl::test::ChildProcess pong({"/proc/self/exe", "pong", std::to_string(domain), rate});
  if (!pong.wait_line("pong ready", 15s)) return 1;
  const LatencyResult raw = ping<msg::SensorSamplePubSubType, msg::SensorSample>(
      part, "bench/ping", "pamctl_msgs::msg::SensorSample", "bench/pong",
      "pamctl_msgs::msg::SensorSample", samples, rate_hz);
  pong.signal(SIGTERM);
  pong.wait_exit(10s);

  std::vector<std::string> cmd = {
      tool,        "node",         "control",     "--domain",       std::to_string(domain),
      "--rate-hz", rate,           "--transport", "loopback",       "--estimator",
      estimator,   "--controller", controller,    "--reference-mm", "95"};
  if (controller == "constant") {
    cmd.push_back("--command-kpa");
    cmd.push_back("150");
  }
  pamctl::test::ChildProcess control(cmd);
  const LatencyResult node = ping<msg::PressureCommandPubSubType, msg::PressureCommand>(
      part, "pamctl/rig1/sensor", "pamctl_msgs::msg::SensorSample", "pamctl/rig1/pressure_command",
      "pamctl_msgs::msg::PressureCommand", samples, rate_hz);
  control.signal(SIGINT);
  control.wait_exit(10s);

  std::printf(
      "# bench_transport latency: %d samples at %.0f Hz over 127.0.0.1 (loopback "
      "profile), 48-byte SensorSample out\n",
      samples, rate_hz);
  std::printf("%-44s %10s %10s %9s\n", "path", "median_us", "p99_us", "replies");
  std::printf("%-44s %10.1f %10.1f %5zu/%zu\n", "raw Fast DDS ping-pong (baseline)", raw.median_us,
              raw.p99_us, raw.replies, raw.sent);
  std::printf("%-44s %10.1f %10.1f %5zu/%zu\n",
              ("sensor->estimate->command (" + estimator + ", " + controller + ")").c_str(),
              node.median_us, node.p99_us, node.replies, node.sent);
  std::printf("ratio median node/raw = %.2f (target <= 2)\n", node.median_us / raw.median_us);
  std::printf("%s", control.output().c_str());
  return 0;
}

int run_stream(int argc, char** argv) {
  const double rate_hz = std::stod(arg(argc, argv, "--rate-hz", "1000"));
  const double duration_s = std::stod(arg(argc, argv, "--duration-s", "60"));
  const int domain = std::stoi(arg(argc, argv, "--domain", "91"));
  const std::string controller = arg(argc, argv, "--controller", "constant");
  const std::string estimator = arg(argc, argv, "--estimator", "truth");
  const std::string priority = arg(argc, argv, "--realtime-priority", "0");
  const std::string rate = std::to_string(rate_hz);
  std::vector<std::string> ccmd = {PAMCTL_TOOL_PATH,
                                   "node",
                                   "control",
                                   "--domain",
                                   std::to_string(domain),
                                   "--rate-hz",
                                   rate,
                                   "--transport",
                                   "loopback",
                                   "--estimator",
                                   estimator,
                                   "--controller",
                                   controller,
                                   "--reference-mm",
                                   "92",
                                   "--realtime-priority",
                                   priority};
  if (controller == "constant") {
    ccmd.push_back("--command-kpa");
    ccmd.push_back("150");
  }
  pamctl::test::ChildProcess control(ccmd);
  if (!control.wait_line("control_waiting", 15s)) return 1;
  pamctl::test::ChildProcess rig({PAMCTL_TOOL_PATH, "node", "rig", "--domain",
                                  std::to_string(domain), "--rate-hz", rate, "--transport",
                                  "loopback", "--duration-s", std::to_string(duration_s),
                                  "--realtime-priority", priority});
  if (!control.wait_line("control_running", 20s)) {
    std::printf("%s%s", control.output().c_str(), rig.output().c_str());
    return 1;
  }
  rig.wait_exit(std::chrono::milliseconds(static_cast<long>(duration_s * 1000 + 20000)));
  control.signal(SIGINT);
  control.wait_exit(10s);
  rig.wait_line("rig: summary", 2s);
  control.wait_line("control: summary", 2s);
  std::printf(
      "# bench_transport stream: rig + control at %.0f Hz for %.0f s, estimator %s, "
      "controller %s, SCHED_FIFO priority %s (0: off), loopback\n",
      rate_hz, duration_s, estimator.c_str(), controller.c_str(), priority.c_str());
  // The summaries and the first state changes (each loss is one line pair).
  int shown = 0;
  for (const std::string& text : {rig.output(), control.output()}) {
    std::size_t pos = 0, end;
    while ((end = text.find('\n', pos)) != std::string::npos) {
      const std::string line = text.substr(pos, end - pos);
      if (line.find("summary") != std::string::npos || shown++ < 6)
        std::printf("%s\n", line.c_str());
      pos = end + 1;
    }
    shown = 0;
  }
  return 0;
}

// `key=` of a summary line ("... key=12.5 ..."), NaN when absent.
double field(const std::string& line, const std::string& key) {
  const std::size_t at = line.find(" " + key + "=");
  return at == std::string::npos ? std::nan("") : std::atof(line.c_str() + at + key.size() + 2);
}

// The summary lines "<kind>: summary: ... rig=NAME" in a node's output, by rig.
std::map<std::string, std::string> summaries(const std::string& output, const std::string& kind) {
  std::map<std::string, std::string> out;
  std::size_t pos = 0, end;
  while ((end = output.find('\n', pos)) != std::string::npos) {
    const std::string line = output.substr(pos, end - pos);
    pos = end + 1;
    const std::size_t rig = line.rfind(" rig=");
    if (line.rfind(kind + ": summary:", 0) == 0 && rig != std::string::npos)
      out[line.substr(rig + 5)] = line;
  }
  return out;
}

struct MuscleRun {
  std::vector<double> p99_us, p50_us;
  double samples = 0, lost = 0, loss_events = 0, vents = 0, ticks = 0, commands = 0;
  std::size_t muscles = 0;
  std::string failure;  // a muscle without summaries, or nodes that did not start
};

// `muscles` muscles, hosted by `processes` rig and control processes, for `duration_s`.
MuscleRun run_muscles(int muscles, int processes, double rate_hz, double duration_s, int domain,
                      const std::string& controller, const std::string& estimator) {
  auto name = [](int i) {
    return "arm/j" + std::to_string(i / 2) + (i % 2 == 0 ? "/flexor" : "/extensor");
  };
  const std::string rate = std::to_string(rate_hz);
  std::vector<std::unique_ptr<pamctl::test::ChildProcess>> controls, rigs;
  const int per = (muscles + processes - 1) / processes;
  for (int p = 0; p < processes; ++p) {
    std::vector<std::string> extra = {"--estimator", estimator,        "--controller",
                                      controller,    "--reference-mm", "92"};
    std::vector<std::string> names;
    for (int i = p; i < muscles; i += processes) {
      names.push_back(name(i));
      if (controller == "constant") {
        extra.push_back("--command-kpa");
        extra.push_back(std::to_string(60 + 5 * i));
      }
    }
    controls.push_back(std::make_unique<pamctl::test::ChildProcess>(
        pamctl::test::node_argv("control", domain, rate, extra, names)));
  }
  MuscleRun run;
  for (int p = 0; p < processes; ++p)
    if (!controls[p]->wait_line("control_waiting", 20s)) {
      run.failure = controls[p]->output();
      return run;
    }
  for (int p = 0; p < processes; ++p) {
    std::vector<std::string> names;
    for (int i = p * per; i < std::min(muscles, (p + 1) * per); ++i) names.push_back(name(i));
    rigs.push_back(std::make_unique<pamctl::test::ChildProcess>(pamctl::test::node_argv(
        "rig", domain, rate,
        {"--duration-s", std::to_string(duration_s), "--seed", std::to_string(1 + 100 * p)},
        names)));
  }
  const auto timeout = std::chrono::milliseconds(static_cast<long>(duration_s * 1000 + 30000));
  for (auto& r : rigs) r->wait_exit(timeout);
  for (auto& c : controls) c->signal(SIGINT);
  for (auto& c : controls) c->wait_exit(10s);
  for (auto& c : controls) c->wait_eof(2s);
  for (auto& r : rigs) r->wait_eof(2s);
  std::map<std::string, std::string> rig_lines, control_lines;
  for (auto& r : rigs) rig_lines.merge(summaries(r->output(), "rig"));
  for (auto& c : controls) control_lines.merge(summaries(c->output(), "control"));
  for (int i = 0; i < muscles; ++i) {
    const auto r = rig_lines.find(name(i));
    const auto c = control_lines.find(name(i));
    if (r == rig_lines.end() || c == control_lines.end()) {
      run.failure += "no summary for " + name(i) + "\n";
      continue;
    }
    ++run.muscles;
    run.p99_us.push_back(field(r->second, "latency_p99_us"));
    run.p50_us.push_back(field(r->second, "latency_p50_us"));
    run.ticks += field(r->second, "ticks");
    run.commands += field(r->second, "commands");
    run.vents += field(r->second, "vent_events");
    run.samples += field(c->second, "samples");
    run.lost += field(c->second, "lost");
    run.loss_events += field(c->second, "loss_events");
  }
  if (!run.failure.empty())
    for (auto* set : {&rigs, &controls})
      for (auto& p : *set) run.failure += p->output();
  return run;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? std::nan("") : v[v.size() / 2];
}
double max_of(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
}

int run_many_muscles(int argc, char** argv) {
  const double rate_hz = std::stod(arg(argc, argv, "--rate-hz", "100"));
  const double duration_s = std::stod(arg(argc, argv, "--duration-s", "60"));
  const int muscles = std::stoi(arg(argc, argv, "--muscles", "16"));
  const int processes = std::stoi(arg(argc, argv, "--processes", "4"));
  const int domain = std::stoi(arg(argc, argv, "--domain", "92"));
  const std::string controller = arg(argc, argv, "--controller", "constant");
  const std::string estimator = arg(argc, argv, "--estimator", "truth");
  if (muscles < 1 || processes < 1 || processes > muscles || 2 * processes > 8) {
    std::fprintf(stderr,
                 "muscles: expected 1 <= --processes <= --muscles and --processes <= 4 (the "
                 "loopback profile's 8 discovery peers hold 2 x processes participants)\n");
    return 2;
  }
  const MuscleRun one = run_muscles(1, 1, rate_hz, duration_s, domain, controller, estimator);
  const MuscleRun many =
      run_muscles(muscles, processes, rate_hz, duration_s, domain, controller, estimator);
  std::printf(
      "# bench_transport muscles: %.0f Hz for %.0f s each, estimator %s, controller %s, "
      "loopback; %d muscles on %d rig + %d control processes\n",
      rate_hz, duration_s, estimator.c_str(), controller.c_str(), muscles, processes, processes);
  std::printf("%-28s %7s %10s %12s %12s %9s %6s %11s %6s\n", "setup", "muscles", "p50_us",
              "p99_us(med)", "p99_us(max)", "samples", "lost", "loss_events", "vents");
  for (const auto* r : {&one, &many}) {
    const std::string setup = r == &one ? "1 muscle (1 + 1 processes)"
                                        : std::to_string(muscles) + " muscles (" +
                                              std::to_string(processes) + " + " +
                                              std::to_string(processes) + ")";
    std::printf("%-28s %7zu %10.1f %12.1f %12.1f %9.0f %6.0f %11.0f %6.0f\n", setup.c_str(),
                r->muscles, median_of(r->p50_us), median_of(r->p99_us), max_of(r->p99_us),
                r->samples, r->lost, r->loss_events, r->vents);
  }
  const double single = median_of(one.p99_us);
  std::printf(
      "ratio p99 %d muscles / 1 muscle: median %.2f, worst %.2f (target <= 1.5); lost "
      "samples %.0f (target 0)\n",
      muscles, median_of(many.p99_us) / single, max_of(many.p99_us) / single, many.lost);
  for (const auto* r : {&one, &many})
    if (!r->failure.empty()) std::printf("FAILED:\n%s", r->failure.c_str());
  return one.failure.empty() && many.failure.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::string(argv[1]) == "pong")
    return run_pong(std::atoi(argv[2]), argc > 3 ? std::atof(argv[3]) : 500.0);
  if (argc >= 2 && std::string(argv[1]) == "latency") return run_latency(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "stream") return run_stream(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "muscles") return run_many_muscles(argc, argv);
  std::fprintf(stderr,
               "usage: bench_transport latency|stream|muscles [options] (see the source)\n");
  return 2;
}
