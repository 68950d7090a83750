#pragma once
/// @file
/// The options of the commands that join a rig's DDS topics (`pamctl node rig|control|echo|
/// list`, `pamctl track --rig dds:NAME`), written once for all of them.
#include <cstddef>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#ifdef PAMCTL_HAVE_FASTDDS
#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/transport.hpp>
#endif

namespace pamctl::tool {

/// Where a participant meets the others: the domain, the network profile and the naming.
struct DdsOptions {
  int domain = 0;
  std::string transport = "default";
  bool ros2 = false;
};

/// What the rig and control nodes share.
struct CommonOptions : DdsOptions {
  /// --rig, once per rig (muscle) the process hosts on its one participant.
  std::vector<std::string> rigs = {"rig1"};
  double rate_hz = 10.0;
  double duration_s = 0.0;
  int realtime_priority = 0;
};

/// Adds --domain, --transport and --ros2.
void add_dds_options(CLI::App* cmd, DdsOptions& o);
/// Adds the DDS options and --rig (repeatable), --rate-hz, --duration-s and
/// --realtime-priority.
void add_common(CLI::App* cmd, CommonOptions& o);

/// The values of `option` for each of `rigs` rigs: `values` as given when there is one per rig,
/// or the one value for every rig; a UsageError naming the option otherwise.
template <class T>
std::vector<T> per_rig(const char* option, const std::vector<T>& values, std::size_t rigs);
/// The names of --rig in a participant's name: the one rig, or them all joined by ','.
std::string rig_list(const std::vector<std::string>& rigs);

/// --duration-s: finite and >= 0 (0: until a signal); a UsageError otherwise.
void check_duration_s(double duration_s);
/// The options both nodes share, before any file is read or any participant made (a rig given
/// twice is refused).
void check_common(const CommonOptions& o);
/// SCHED_FIFO at `priority` and locked memory (0: nothing). Before the participant exists, so
/// that Fast DDS's threads inherit the policy.
void apply_realtime(int priority);

/// Adds `node echo` and `node list` (node_inspect.cpp) to the `node` command.
void add_node_inspection(CLI::App* node);

#ifdef PAMCTL_HAVE_FASTDDS
/// The topics of `rig` at `rate_hz` with the naming of `o`; a bad rig name or rate is a
/// UsageError naming --rig or `rate_option`.
transport::TransportOptions transport_options(const DdsOptions& o, const std::string& rig,
                                              double rate_hz,
                                              const char* rate_option = "--rate-hz");
/// The participant "pamctl_<node>_<rig>" on the domain and profile of `o`.
transport::FastDdsOptions dds_options(const DdsOptions& o, const char* node,
                                      const std::string& rig);
#endif

}  // namespace pamctl::tool
