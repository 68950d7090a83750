#include "over_dds.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "board_sim.hpp"
#include "child_process.hpp"
#include "wired_rig.hpp"

namespace pamctl::bench {
namespace {

using namespace std::chrono_literals;
using pamctl::test::ChildProcess;

// The key=value fields of the last line of `text` that starts with `prefix`.
std::map<std::string, std::string> fields_of(const std::string& text, const std::string& prefix) {
  std::map<std::string, std::string> out;
  std::istringstream lines(text);
  std::string line, last;
  while (std::getline(lines, line))
    if (line.rfind(prefix, 0) == 0) last = line;
  std::istringstream words(last.substr(std::min(last.size(), prefix.size())));
  std::string w;
  while (words >> w) {
    const auto eq = w.find('=');
    if (eq != std::string::npos) out[w.substr(0, eq)] = w.substr(eq + 1);
  }
  return out;
}

const char* str(const std::map<std::string, std::string>& f, const char* key) {
  const auto it = f.find(key);
  return it == f.end() ? "?" : it->second.c_str();
}

double num(const std::map<std::string, std::string>& f, const char* key) {
  const auto it = f.find(key);
  return it == f.end() ? NAN : std::atof(it->second.c_str());
}

struct Result {
  std::map<std::string, std::string> rig, control, board;
  bool ok = false;  // both nodes started, ran and printed their summaries
  std::string output;
};

// One run: the control node first (it waits for samples), then the rig node for the duration.
Result run_pair(const OverDdsOptions& o, const std::string& driver, int domain,
                const std::string& estimator) {
  const std::string rate = std::to_string(o.rate_hz), dom = std::to_string(domain);
  Result r;
  ChildProcess control({o.tool, "node", "control", "--domain", dom, "--rate-hz", rate,
                        "--transport", "loopback", "--estimator", estimator, "--controller", "pid",
                        "--reference-mm", "93"});
  if (!control.wait_line("control: control_waiting", 20s)) {
    r.output = control.output();
    return r;
  }
  std::vector<std::string> rig_cmd = {o.tool,
                                      "node",
                                      "rig",
                                      "--domain",
                                      dom,
                                      "--rate-hz",
                                      rate,
                                      "--transport",
                                      "loopback",
                                      "--driver",
                                      driver,
                                      "--duration-s",
                                      std::to_string(o.duration_s)};
  if (driver == "sim")  // the simulated rig behind the board (WiredRig): seed 3, 1.5 N
    rig_cmd.insert(rig_cmd.end(), {"--seed", "3", "--load-n", "1.5"});
  ChildProcess rig(rig_cmd);
  const auto limit = std::chrono::milliseconds(static_cast<long>(o.duration_s * 1000) + 60000);
  const std::optional<int> rig_code = rig.wait_exit(limit);
  control.signal(SIGINT);
  const std::optional<int> control_code = control.wait_exit(20s);
  (void)rig.wait_eof(5s);
  (void)control.wait_eof(5s);
  r.output = rig.output() + control.output();
  r.rig = fields_of(rig.output(), "rig: summary:");
  r.board = fields_of(rig.output(), "rig: board:");
  r.control = fields_of(control.output(), "control: summary:");
  r.ok = rig_code == 0 && control_code == 0 && !r.rig.empty() && !r.control.empty();
  return r;
}

// A linear estimator on pressure and fiber, trained by the tool on the simulator's train set
// (what test_serial_node and the docs do); its path.
std::string train_linear(const std::string& tool) {
  char dir[] = "/tmp/bench_bridge_XXXXXX";
  if (!::mkdtemp(dir)) return "";
  const std::string d = dir;
  const auto sim =
      test::run_to_end({tool, "simulate", "--protocol", "train", "--out", d + "/train.csv"}, 120s);
  if (sim.first != 0) return "";
  const auto fit = test::run_to_end(
      {tool, "train", "--model", "linear", "--data", d + "/train.csv", "--out", d + "/lin.json"},
      120s);
  return fit.first == 0 ? d + "/lin.json" : "";
}

void print_row(const char* name, const Result& r) {
  std::printf("%-32s %9.1f %9.1f %9.1f %8.0f %8.0f %8.0f %7.0f %7.0f %7.0f %7.0f\n", name,
              num(r.rig, "latency_p50_us"), num(r.rig, "latency_p99_us"),
              num(r.rig, "latency_max_us"), num(r.rig, "latency_count"), num(r.rig, "ticks"),
              num(r.control, "samples"), num(r.control, "lost"), num(r.control, "deadline_missed"),
              num(r.rig, "vent_events"), num(r.rig, "overruns"));
}

}  // namespace

int run_over_dds(const OverDdsOptions& o) {
  std::string estimator = "truth";
  if (o.estimator == "linear") {
    std::printf("training a linear estimator (pamctl simulate + train) ...\n");
    std::fflush(stdout);
    estimator = train_linear(o.tool);
    if (estimator.empty()) {
      std::fprintf(stderr, "bench_bridge: training the linear estimator failed\n");
      return 2;
    }
  }
  std::printf("simulator driver: pamctl node rig --driver sim, %.0f Hz for %.0f s, domain %d ...\n",
              o.rate_hz, o.duration_s, o.domain);
  std::fflush(stdout);
  const Result sim = run_pair(o, "sim", o.domain, estimator);

  std::printf(
      "serial driver: pamctl node rig --driver serial:PTY, the firmware in simavr, "
      "%.0f Hz for %.0f s, domain %d ...\n",
      o.rate_hz, o.duration_s, o.domain + 1);
  std::fflush(stdout);
  Result serial;
  {
    test::WiredRig rig;
    test::PtyBoard board(o.elf, [&rig](test::BoardSim& b, double dt) { rig(b, dt); });
    serial = run_pair(o, "serial:" + board.device(), o.domain + 1, estimator);
  }
  if (!sim.ok || !serial.ok) {
    std::printf("a node did not start or finish:\n%s%s", sim.output.c_str(), serial.output.c_str());
    return 2;
  }

  std::printf(
      "\nsensor -> command latency over DDS (rig node summary), %.0f Hz, %.0f s per "
      "driver, estimator %s, PID, loopback\n",
      o.rate_hz, o.duration_s, o.estimator.c_str());
  std::printf("%-32s %9s %9s %9s %8s %8s %8s %7s %7s %7s %7s\n", "driver", "p50_us", "p99_us",
              "max_us", "count", "ticks", "samples", "lost", "dl_miss", "vents", "overrun");
  print_row("simulator (--driver sim)", sim);
  print_row("serial (simavr firmware, pty)", serial);
  const double r50 = num(serial.rig, "latency_p50_us") / num(sim.rig, "latency_p50_us");
  const double r99 = num(serial.rig, "latency_p99_us") / num(sim.rig, "latency_p99_us");
  std::printf("ratio serial/simulator: p50 %.2f, p99 %.2f (target p99 <= 1.5 and <= 2000 us)\n",
              r50, r99);
  std::printf(
      "board (serial run): samples=%s timeouts=%s frames=%s frames_lost=%s "
      "frames_dropped=%s\n",
      str(serial.board, "samples"), str(serial.board, "timeouts"), str(serial.board, "frames"),
      str(serial.board, "frames_lost"), str(serial.board, "frames_dropped"));
  std::printf("control loss events: simulator %s, serial %s\n", str(sim.control, "loss_events"),
              str(serial.control, "loss_events"));
  const bool ok = num(sim.control, "lost") == 0 && num(serial.control, "lost") == 0 &&
                  num(serial.board, "frames_lost") == 0 && num(serial.board, "frames_dropped") == 0;
  std::printf("%s\n", ok ? "no frame or sample lost" : "FRAMES OR SAMPLES LOST");
  return ok ? 0 : 1;
}

}  // namespace pamctl::bench
