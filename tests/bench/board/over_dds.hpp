#pragma once
// bench_bridge --over-dds: the loop a user runs, `pamctl node rig` + `pamctl node control` over
// Fast DDS, on the simulator driver and then on the serial driver (the firmware in simavr behind
// a pty hosted by this process); the sensor -> command latency from the rig nodes' summaries.

#include <string>

namespace pamctl::bench {

struct OverDdsOptions {
  double duration_s = 60.0;
  double rate_hz = 1000.0;
  int domain = 126;                  // the simulator run; the serial run takes domain + 1
  std::string estimator = "linear";  // linear (trained here) or truth
  std::string tool;                  // the pamctl executable
  std::string elf;                   // the firmware
};

// Runs both, prints the table; 0 when no frame or sample was lost, 1 otherwise, 2 when a node
// did not start or did not finish.
int run_over_dds(const OverDdsOptions& options);

}  // namespace pamctl::bench
