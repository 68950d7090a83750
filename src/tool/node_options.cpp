#include "node_options.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "tool.hpp"

namespace pamctl::tool {

void add_dds_options(CLI::App* cmd, DdsOptions& o) {
  cmd->add_option("--domain", o.domain, "DDS domain id, 0..232")->capture_default_str();
  cmd->add_option("--transport", o.transport,
                  "default (Fast DDS defaults) or loopback (UDPv4 on 127.0.0.1, initial "
                  "peers, no shared memory)")
      ->capture_default_str();
  cmd->add_flag("--ros2", o.ros2, "ROS 2 names: rt/ topic prefix, pamctl_msgs::msg::dds_::X_");
}

void add_common(CLI::App* cmd, CommonOptions& o) {
  add_dds_options(cmd, o);
  cmd->add_option("--rig", o.rigs,
                  "rig name: topics pamctl/<rig>/...; segments joined by '/' name a robot's "
                  "muscles (arm/biceps); repeat it to host several rigs in this process on one "
                  "DDS participant (--rig arm/biceps --rig arm/triceps)")
      ->default_str("rig1")
      ->allow_extra_args(false);
  cmd->add_option("--rate-hz", o.rate_hz,
                  "sensor and command rate [Hz] (both nodes must agree; each warns on stdout "
                  "when the other runs at another rate)")
      ->capture_default_str();
  cmd->add_option("--duration-s", o.duration_s, "stop after this long [s] (0: until SIGINT)")
      ->capture_default_str();
  cmd->add_option("--realtime-priority", o.realtime_priority,
                  "SCHED_FIFO priority 1..99 for the node and its DDS threads, memory locked "
                  "(0: normal scheduling)")
      ->capture_default_str();
}

void check_duration_s(double duration_s) {
  if (!(duration_s >= 0.0) || !std::isfinite(duration_s))
    throw UsageError("--duration-s is " + std::to_string(duration_s) + ", expected >= 0");
}

template <class T>
std::vector<T> per_rig(const char* option, const std::vector<T>& values, std::size_t rigs) {
  if (values.size() == rigs) return values;
  if (values.size() == 1) return std::vector<T>(rigs, values.front());
  throw UsageError(std::string(option) + ": expected one value, or one per --rig (" +
                   std::to_string(rigs) + "), found " + std::to_string(values.size()));
}
template std::vector<double> per_rig(const char*, const std::vector<double>&, std::size_t);
template std::vector<std::uint64_t> per_rig(const char*, const std::vector<std::uint64_t>&,
                                            std::size_t);
template std::vector<std::string> per_rig(const char*, const std::vector<std::string>&,
                                          std::size_t);

std::string rig_list(const std::vector<std::string>& rigs) {
  std::string s;
  for (const auto& r : rigs) s += (s.empty() ? "" : ",") + r;
  return s;
}

void check_common(const CommonOptions& o) {
  check_duration_s(o.duration_s);
  for (std::size_t i = 0; i < o.rigs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (o.rigs[i] == o.rigs[j])
        throw UsageError("--rig: '" + o.rigs[i] +
                         "' is given twice; expected distinct rig names, one per muscle");
  if (o.realtime_priority < 0 || o.realtime_priority > 99)
    throw UsageError("--realtime-priority is " + std::to_string(o.realtime_priority) +
                     ", expected 0 (off) or 1..99");
}

void apply_realtime(int priority) {
  if (priority == 0) return;
  sched_param p{};
  p.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &p) != 0)
    throw UsageError(std::string("--realtime-priority: cannot switch to SCHED_FIFO: ") +
                     std::strerror(errno) + " (needs CAP_SYS_NICE or an rtprio limit)");
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    std::fprintf(stderr, "pamctl node: warning: memory not locked: %s\n", std::strerror(errno));
}

#ifdef PAMCTL_HAVE_FASTDDS
transport::TransportOptions transport_options(const DdsOptions& o, const std::string& rig,
                                              double rate_hz, const char* rate_option) {
  transport::TransportOptions t;
  t.rig = rig;
  t.rate_hz = rate_hz;
  t.naming = o.ros2 ? transport::Naming::kRos2 : transport::Naming::kNative;
  validate_options([&t] { t.validate(); },
                   {{"TransportOptions.rig", "--rig"}, {"TransportOptions.rate_hz", rate_option}});
  return t;
}

transport::FastDdsOptions dds_options(const DdsOptions& o, const char* node,
                                      const std::string& rig) {
  transport::FastDdsOptions d;
  d.domain_id = o.domain;
  if (o.transport != "default" && o.transport != "loopback")
    refuse_name("--transport", o.transport, {"default", "loopback"});
  d.profile = transport::parse_dds_profile(o.transport, "--transport");
  d.participant_name = std::string("pamctl_") + node + "_" + rig;
  if (d.participant_name.size() > 255)
    d.participant_name = d.participant_name.substr(0, 252) + "...";
  validate_options([&d] { d.validate(); }, {{"FastDdsOptions.domain_id", "--domain"}});
  return d;
}
#endif

}  // namespace pamctl::tool
