// `pamctl node list` and `pamctl node echo`: what is on a DDS domain, and what one of a rig's
// topics carries, for a user at a terminal (docs/transport.md).

#include <csignal>
#include <cstdio>
#include <string>
#include <string_view>

#include "node_options.hpp"
#include "tool.hpp"

#ifdef PAMCTL_HAVE_FASTDDS
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/transport.hpp>
#endif

namespace pamctl::tool {
namespace {

#ifdef PAMCTL_HAVE_FASTDDS
namespace pt = transport;

// A reader that matches writers at any rate: a DDS reader's deadline and lease must be at
// least the writer's, so it asks for the loosest ones (0.01 Hz x the default periods).
constexpr double kListenerRateHz = 0.01;

enum class Format { kCsv, kJson };

// A number as the rig log writes it: NaN is an empty field.
void put_number(std::FILE* out, double v) {
  if (std::isfinite(v)) std::fprintf(out, "%.10g", v);
}

// A text field, quoted (RFC 4180).
void put_text(std::FILE* out, std::string_view s) {
  std::fputc('"', out);
  for (char c : s) {
    if (c == '"') std::fputc('"', out);
    std::fputc(c, out);
  }
  std::fputc('"', out);
}

// One field of a message: an integer, a number or a text.
struct Field {
  enum class Kind { kInteger, kNumber, kText };
  const char* name;
  Kind kind;
  long long integer = 0;
  double number = 0.0;
  std::string_view text = {};
};

Field integer(const char* name, long long v) { return {name, Field::Kind::kInteger, v}; }
Field number(const char* name, double v) { return {name, Field::Kind::kNumber, 0, v}; }
Field text(const char* name, std::string_view v) { return {name, Field::Kind::kText, 0, 0.0, v}; }

// One message as a CSV row or a JSON object (NaN: an empty field, or null).
void put_row(std::FILE* out, const std::vector<Field>& fields, Format f) {
  if (f == Format::kJson) {
    nlohmann::json j = nlohmann::json::object();
    for (const Field& x : fields) {
      if (x.kind == Field::Kind::kInteger)
        j[x.name] = x.integer;
      else if (x.kind == Field::Kind::kText)
        j[x.name] = std::string(x.text);
      else
        j[x.name] = std::isfinite(x.number) ? nlohmann::json(x.number) : nlohmann::json();
    }
    std::fprintf(out, "%s\n",
                 j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    return;
  }
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const Field& x = fields[i];
    if (i > 0) std::fputc(',', out);
    if (x.kind == Field::Kind::kInteger)
      std::fprintf(out, "%lld", x.integer);
    else if (x.kind == Field::Kind::kText)
      put_text(out, x.text);
    else
      put_number(out, x.number);
  }
  std::fputc('\n', out);
}

std::vector<Field> fields_of(const pt::SensorSample& m) {
  return {integer("stamp_ns", m.stamp_ns),
          integer("seq", static_cast<long long>(m.seq)),
          number("pressure_kpa", m.pressure_kpa),
          number("fiber", m.fiber),
          number("load_n", m.load_n),
          number("length_mm", m.length_mm)};
}
std::vector<Field> fields_of(const pt::PressureCommand& m) {
  return {integer("stamp_ns", m.stamp_ns), integer("seq", static_cast<long long>(m.seq)),
          number("pressure_kpa", m.pressure_kpa)};
}
std::vector<Field> fields_of(const pt::LengthEstimate& m) {
  return {integer("stamp_ns", m.stamp_ns), integer("seq", static_cast<long long>(m.seq)),
          number("length_mm", m.length_mm), text("status", to_string(m.status))};
}
std::vector<Field> fields_of(const pt::LengthReference& m) {
  return {integer("stamp_ns", m.stamp_ns), number("length_mm", m.length_mm)};
}
std::vector<Field> fields_of(const pt::NodeStatus& m) {
  return {integer("stamp_ns", m.stamp_ns), text("state", pt::to_string(m.state)),
          text("message", m.message())};
}

struct EchoOptions {
  DdsOptions dds;
  std::string rig = "rig1";
  std::string topic = "sensor";
  std::string format = "csv";
  long long count = 0;
  double duration_s = 0.0;
};

// Prints the messages of one topic until `count` messages, `duration_s` or a signal.
template <class Msg>
void echo(pt::Transport& bus, const EchoOptions& o, Format f, const std::atomic<bool>& stop) {
  auto sub = bus.subscription<Msg>();
  if (f == Format::kCsv) {
    const std::vector<Field> names = fields_of(Msg{});
    for (std::size_t i = 0; i < names.size(); ++i)
      std::printf("%s%s", i > 0 ? "," : "", names[i].name);
    std::printf("\n");
    std::fflush(stdout);
  }
  const auto end = o.duration_s > 0.0
                       ? std::chrono::steady_clock::now() +
                             std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(o.duration_s))
                       : std::chrono::steady_clock::time_point::max();
  long long printed = 0;
  Msg m;
  while (!stop.load() && (o.count == 0 || printed < o.count) &&
         std::chrono::steady_clock::now() < end) {
    (void)sub->wait(std::chrono::milliseconds(100));
    while ((o.count == 0 || printed < o.count) && sub->take(m)) {
      put_row(stdout, fields_of(m), f);
      ++printed;
    }
    std::fflush(stdout);
  }
}

// "pamctl/<rig>/<kind>" or "rt/pamctl/<rig>/<kind>" (the rig may have segments, arm/biceps:
// the kind is the last one): the rig and kind, or false.
bool parse_topic(const std::string& topic, std::string& rig, std::string& kind, bool& ros2) {
  std::string rest = topic;
  ros2 = rest.rfind("rt/", 0) == 0;
  if (ros2) rest = rest.substr(3);
  if (rest.rfind("pamctl/", 0) != 0) return false;
  rest = rest.substr(7);
  const std::size_t slash = rest.rfind('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == rest.size()) return false;
  rig = rest.substr(0, slash);
  kind = rest.substr(slash + 1);
  return pt::rig_name_problem(rig).empty();
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + (x.empty() ? "(unnamed)" : x);
  return s.empty() ? "-" : s;
}

void print_list(const std::vector<pt::DiscoveredEndpoint>& endpoints, Format f) {
  static const std::string kRos2Suffix = " (ROS 2 names)";
  struct Topic {
    std::string type;
    std::vector<std::string> writers, readers;
  };
  // rig (with " (ROS 2 names)") -> kind -> topic
  std::map<std::string, std::map<std::string, Topic>> rigs;
  std::size_t other = 0;
  for (const auto& e : endpoints) {
    std::string rig, kind;
    bool ros2 = false;
    if (!parse_topic(e.topic, rig, kind, ros2)) {
      ++other;
      continue;
    }
    Topic& t = rigs[ros2 ? rig + kRos2Suffix : rig][kind];
    t.type = e.type;
    (e.writer ? t.writers : t.readers).push_back(e.participant);
  }
  if (f == Format::kJson) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& [rig, topics] : rigs) {
      const std::size_t ros2 = rig.find(kRos2Suffix);
      nlohmann::json r = {{"rig", rig.substr(0, ros2)},
                          {"naming", ros2 == std::string::npos ? "native" : "ros2"},
                          {"topics", nlohmann::json::array()}};
      for (const auto& [kind, t] : topics)
        r["topics"].push_back(
            {{"kind", kind}, {"type", t.type}, {"writers", t.writers}, {"readers", t.readers}});
      list.push_back(std::move(r));
    }
    const nlohmann::json j = {{"rigs", std::move(list)}, {"other_topics", other}};
    std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    return;
  }
  if (rigs.empty()) std::printf("no pamctl rig on this domain\n");
  for (const auto& [rig, topics] : rigs) {
    std::printf("%s\n", rig.c_str());
    for (const auto& [kind, t] : topics)
      std::printf("  %-16s writers: %s; readers: %s\n", kind.c_str(), join(t.writers).c_str(),
                  join(t.readers).c_str());
  }
  if (other > 0) std::printf("(and %zu endpoints on other topics)\n", other);
}

// `s` must be one of `names` (echo: csv, json; list: text, json).
Format parse_format(const std::string& s, std::initializer_list<std::string> names) {
  if (std::find(names.begin(), names.end(), s) == names.end()) refuse_name("--format", s, names);
  return s == "json" ? Format::kJson : Format::kCsv;
}
#endif

}  // namespace

void add_node_inspection(CLI::App* node) {
  static EchoOptions echo_options;
  auto* echo_cmd = node->add_subcommand(
      "echo",
      "print the messages on one of a rig's topics as they come, one line each (CSV with a "
      "header, or JSON lines), e.g. to watch a rig node or check its wiring");
  add_dds_options(echo_cmd, echo_options.dds);
  echo_cmd
      ->add_option("--rig", echo_options.rig, "rig name: topics pamctl/<rig>/... (e.g. arm/biceps)")
      ->capture_default_str();
  echo_cmd
      ->add_option("topic", echo_options.topic,
                   "sensor, pressure_command, length_estimate, reference or status")
      ->capture_default_str();
  echo_cmd->add_option("--format", echo_options.format, "csv or json")->capture_default_str();
  echo_cmd->add_option("--count", echo_options.count, "stop after this many messages (0: never)")
      ->capture_default_str();
  echo_cmd
      ->add_option("--duration-s", echo_options.duration_s,
                   "stop after this long [s] (0: until SIGINT or --count)")
      ->capture_default_str();

  static DdsOptions list_dds;
  static double listen_s = 2.0;
  static std::string list_format = "text";
  auto* list_cmd = node->add_subcommand(
      "list",
      "list the rigs on a DDS domain: each rig's topics with the nodes that write and read "
      "them (a node is a participant named pamctl_<node>_<rig>)");
  add_dds_options(list_cmd, list_dds);
  list_cmd->add_option("--listen-s", listen_s, "how long to listen to discovery [s], (0, 600]")
      ->capture_default_str();
  list_cmd->add_option("--format", list_format, "text or json")->capture_default_str();

#ifndef PAMCTL_HAVE_FASTDDS
  auto unavailable = [] {
    throw UsageError(
        "`pamctl node` is unavailable: this pamctl was built without Fast DDS "
        "(configure with -DPAMCTL_WITH_FASTDDS=ON and Fast DDS 2.x installed)");
  };
  echo_cmd->callback(unavailable);
  list_cmd->callback(unavailable);
#else
  echo_cmd->callback([] {
    const EchoOptions& o = echo_options;
    const Format f = parse_format(o.format, {"csv", "json"});
    if (o.count < 0) throw UsageError("--count is " + std::to_string(o.count) + ", expected >= 0");
    check_duration_s(o.duration_s);
    static const std::vector<std::string> kTopics = {"sensor", "pressure_command",
                                                     "length_estimate", "reference", "status"};
    if (std::find(kTopics.begin(), kTopics.end(), o.topic) == kTopics.end())
      refuse_name("TOPIC", o.topic,
                  {"sensor", "pressure_command", "length_estimate", "reference", "status"});
    const auto topts = transport_options(o.dds, o.rig, kListenerRateHz);
    const auto dopts = dds_options(o.dds, "echo", o.rig);
    StopSignals stop_signals({SIGINT, SIGTERM});
    auto bus = pt::make_fastdds_transport(topts, dopts);
    if (o.topic == "sensor")
      echo<pt::SensorSample>(*bus, o, f, stop_signals.flag());
    else if (o.topic == "pressure_command")
      echo<pt::PressureCommand>(*bus, o, f, stop_signals.flag());
    else if (o.topic == "length_estimate")
      echo<pt::LengthEstimate>(*bus, o, f, stop_signals.flag());
    else if (o.topic == "reference")
      echo<pt::LengthReference>(*bus, o, f, stop_signals.flag());
    else
      echo<pt::NodeStatus>(*bus, o, f, stop_signals.flag());
  });
  list_cmd->callback([] {
    const Format f = parse_format(list_format, {"text", "json"});
    check_option_range("--listen-s", listen_s, 0.0, 600.0, "s");
    if (!(listen_s > 0.0)) throw UsageError("--listen-s: expected > 0 s, found 0");
    pt::FastDdsOptions d = dds_options(list_dds, "list", "any");
    d.participant_name = "pamctl_node_list";
    print_list(pt::discover_endpoints(d, listen_s), f);
  });
#endif
}

}  // namespace pamctl::tool
