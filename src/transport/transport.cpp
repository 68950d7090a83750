#include <pamctl/transport/transport.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>

#include <pamctl/error.hpp>

namespace pamctl::transport {

std::string_view NodeStatus::message() const noexcept {
  const auto* end = static_cast<const char*>(std::memchr(text.data(), '\0', text.size()));
  return std::string_view(text.data(),
                          end ? static_cast<std::size_t>(end - text.data()) : text.size());
}

void NodeStatus::set_message(std::string_view m) noexcept {
  const std::size_t n = std::min(m.size(), kMaxMessage);
  std::memcpy(text.data(), m.data(), n);
  text[n] = '\0';
}

std::int64_t now_stamp_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

SensorSample to_message(const Sample& s, std::uint64_t seq, std::int64_t stamp_ns) noexcept {
  SensorSample m;
  m.stamp_ns = stamp_ns;
  m.seq = seq;
  m.pressure_kpa = s.pressure_kpa;
  m.fiber = s.fiber;
  m.load_n = s.load_n;
  m.length_mm = s.length_mm;
  return m;
}

Sample to_sample(const SensorSample& m, double time_s) noexcept {
  Sample s;
  s.time_s = time_s;
  s.pressure_kpa = m.pressure_kpa;
  s.fiber = m.fiber;
  s.load_n = m.load_n;
  s.length_mm = m.length_mm;
  return s;
}

const char* to_string(TopicKind kind) noexcept {
  switch (kind) {
    case TopicKind::kSensor:
      return "sensor";
    case TopicKind::kPressureCommand:
      return "pressure_command";
    case TopicKind::kLengthEstimate:
      return "length_estimate";
    case TopicKind::kReference:
      return "reference";
    case TopicKind::kStatus:
      return "status";
  }
  return "unknown";
}

namespace {
const char* message_name(TopicKind kind) noexcept {
  switch (kind) {
    case TopicKind::kSensor:
      return "SensorSample";
    case TopicKind::kPressureCommand:
      return "PressureCommand";
    case TopicKind::kLengthEstimate:
      return "LengthEstimate";
    case TopicKind::kReference:
      return "LengthReference";
    case TopicKind::kStatus:
      return "NodeStatus";
  }
  return "Unknown";
}

void check_rig_name(const std::string& rig) {
  const std::string why = rig_name_problem(rig);
  if (!why.empty())
    throw ConfigError("TransportOptions.rig",
                      "'" + rig + "' is not a rig name: " + why + "; expected " + kRigNameRule);
}

void check_range(const char* field, double v, double lo, double hi, bool lo_open) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  if (!ok)
    throw ConfigError(field, "is " + std::to_string(v) + ", expected " + (lo_open ? "(" : "[") +
                                 std::to_string(lo) + ", " + std::to_string(hi) + "]");
}
}  // namespace

std::string rig_name_problem(std::string_view rig) {
  if (rig.empty()) return "it is empty";
  if (rig.size() > kMaxRigNameLength) return "it has " + std::to_string(rig.size()) + " characters";
  std::size_t segments = 0;
  std::size_t begin = 0;
  while (true) {
    const std::size_t slash = std::min(rig.find('/', begin), rig.size());
    const std::string_view segment = rig.substr(begin, slash - begin);
    ++segments;
    if (segment.empty()) return "segment " + std::to_string(segments) + " is empty";
    if (segment.size() > kMaxRigSegmentLength)
      return "segment " + std::to_string(segments) + " has " + std::to_string(segment.size()) +
             " characters";
    const auto bad = std::find_if_not(segment.begin(), segment.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    });
    if (bad != segment.end())
      return "segment " + std::to_string(segments) + " has '" + std::string(1, *bad) + "'";
    if (slash == rig.size()) break;
    begin = slash + 1;
  }
  if (segments > kMaxRigSegments) return "it has " + std::to_string(segments) + " segments";
  return "";
}

std::string topic_name(std::string_view rig, TopicKind kind, Naming naming) {
  std::string name = naming == Naming::kRos2 ? "rt/pamctl/" : "pamctl/";
  name.append(rig);
  name += '/';
  name += to_string(kind);
  return name;
}

std::string type_name(TopicKind kind, Naming naming) {
  std::string name = naming == Naming::kRos2 ? "pamctl_msgs::msg::dds_::" : "pamctl_msgs::msg::";
  name += message_name(kind);
  if (naming == Naming::kRos2) name += '_';
  return name;
}

void TransportOptions::validate() const {
  check_rig_name(rig);
  check_range("TransportOptions.rate_hz", rate_hz, 0.0, 10000.0, true);
  check_range("TransportOptions.deadline_periods", deadline_periods, 1.0, 100.0, false);
  check_range("TransportOptions.lease_periods", lease_periods, 2.0, 1000.0, false);
  check_range("TransportOptions.min_lease_s", min_lease_s, 0.01, 60.0, false);
}

double TransportOptions::lease_s() const noexcept {
  return std::max(lease_periods * period_s(), min_lease_s);
}

}  // namespace pamctl::transport
