// The closed loop split over DDS tracks like the in-process loop: `pamctl node rig` and
// `pamctl node control` (separate processes, Fast DDS over 127.0.0.1) against ClosedLoop on
// the same simulator seed, estimator, controller, reference, load, rate and pre-roll.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>
#include <nlohmann/json.hpp>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/sim/simulator.hpp>

#include "child_process.hpp"
#include "track_summary.hpp"

using namespace std::chrono_literals;
using pamctl::test::ChildProcess;

namespace {

constexpr std::uint64_t kSeed = 3;
constexpr double kRateHz = 10.0;
constexpr double kPrerollS = 2.0;
constexpr double kDurationS = 20.0;
constexpr double kLoadN = 1.2;

struct LogRow {
  double time_s, reference_mm, length_mm;
  bool commanded;
};

std::vector<LogRow> read_log(const std::string& path) {
  std::vector<LogRow> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("time_s", 0) == 0) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() < 12) continue;  // a row being written
    rows.push_back({std::stod(f[0]), std::stod(f[2]), std::stod(f[3]), f[11] == "1"});
  }
  return rows;
}

/// The controller `pamctl node control --controller <kind>` builds with default options.
std::unique_ptr<pamctl::Controller> node_controller(const std::string& kind) {
  const auto model = pamctl::PlantModel::simulated_rig();
  if (kind == "pid")
    return std::make_unique<pamctl::PidController>(pamctl::PidGains::simulated_rig(), model);
  pamctl::MpcSettings ms = pamctl::MpcSettings::simulated_rig();
  ms.dt_s = 1.0 / kRateHz;
  ms.deadline_ms = std::min(ms.deadline_ms, 500.0 / kRateHz);
  return std::make_unique<pamctl::MpcController>(model, ms);
}

/// Tracking RMSE of the in-process loop and of the rig + control nodes over DDS, same seed.
void compare_tracking(const std::string& kind, int domain) {
  // In process.
  pamctl::ClosedLoopSettings cs;
  cs.rate_hz = kRateHz;
  cs.duration_s = kDurationS;
  cs.preroll_s = kPrerollS;
  const auto controller = node_controller(kind);
  if (kind == "mpc") cs.preview_ticks = 20;  // the node's default --horizon
  pamctl::RigSimulator sim(pamctl::SimulatorParams::paper(), kSeed);
  pamctl::TruthEstimator estimator;
  const auto reference = pamctl::make_reference("triangle");
  pamctl::ClosedLoop loop(sim, estimator, *controller, *reference, cs);
  const double rmse_in_process = loop.run(kSeed, pamctl::LoadProfile(kLoadN)).tracking_rmse_mm;
  ASSERT_TRUE(std::isfinite(rmse_in_process));

  // Over DDS.
  // (the pid in the name: another checkout's suite may run at the same time)
  const std::string log = ::testing::TempDir() + "pamctl_tracking_over_dds_" + kind + "_" +
                          std::to_string(::getpid()) + ".csv";
  std::remove(log.c_str());
  const std::string d = std::to_string(domain), rate = std::to_string(kRateHz);
  ChildProcess rig({PAMCTL_TOOL_PATH, "node", "rig", "--domain", d, "--rate-hz", rate,
                    "--transport", "loopback", "--load-n", std::to_string(kLoadN), "--seed",
                    std::to_string(kSeed)});
  ChildProcess control({PAMCTL_TOOL_PATH, "node", "control", "--domain", d, "--rate-hz", rate,
                        "--transport", "loopback", "--estimator", "truth", "--controller", kind,
                        "--reference", "triangle", "--preroll-s", std::to_string(kPrerollS),
                        "--log", log});
  ASSERT_TRUE(control.wait_line("control: control_running", 15s)) << control.output();
  const auto end = std::chrono::steady_clock::now() + 40s;
  std::vector<LogRow> rows;
  while (std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(500ms);
    rows = read_log(pamctl::partial_path(log));  // the log grows there while the node runs
    if (!rows.empty() && rows.back().time_s >= kDurationS) break;
  }
  control.signal(SIGINT);
  rig.signal(SIGINT);
  ASSERT_EQ(control.wait_exit(10s), 0) << control.output();
  ASSERT_EQ(rig.wait_exit(10s), 0) << rig.output();
  // A loss would reset the controller mid-run: the comparison would then be about the
  // machine's load, not the transport.
  ASSERT_EQ(control.output().find("control_sensor_lost"), std::string::npos) << control.output();
  ASSERT_EQ(rig.output().find("rig_vented"), std::string::npos) << rig.output();

  double sum = 0.0;
  int n = 0;
  for (const auto& r : read_log(log)) {
    if (r.time_s < -1e-9 || r.time_s >= kDurationS - 1e-9) continue;
    ASSERT_TRUE(r.commanded);
    sum += (r.length_mm - r.reference_mm) * (r.length_mm - r.reference_mm);
    ++n;
  }
  ASSERT_EQ(n, static_cast<int>(kDurationS * kRateHz)) << "every tick of the run is logged";
  const double rmse_dds = std::sqrt(sum / n);
  std::printf("%s tracking RMSE: in process %.4f mm, over DDS %.4f mm (ratio %.3f)\n", kind.c_str(),
              rmse_in_process, rmse_dds, rmse_dds / rmse_in_process);
  EXPECT_NEAR(rmse_dds, rmse_in_process, 0.10 * rmse_in_process);
  std::remove(log.c_str());
}

}  // namespace

TEST(NodesOverFastDds, PidTrackingMatchesTheInProcessClosedLoopWithinTenPercent) {
  compare_tracking("pid", 69);
}

TEST(NodesOverFastDds, MpcTrackingMatchesTheInProcessClosedLoopWithinTenPercent) {
  compare_tracking("mpc", 70);
}

namespace {

using pamctl::test::track_summary;

// `pamctl track --rig dds:rig1` on a `pamctl node rig` process against `pamctl track` on the
// simulator: the same loop, command and summary, over DDS.
void compare_track_rigs(const std::string& kind, int domain) {
  const std::string tmp =
      ::testing::TempDir() + "pamctl_track_rig_" + kind + "_" + std::to_string(::getpid());
  const std::string seed = std::to_string(kSeed), rate = std::to_string(kRateHz),
                    duration = std::to_string(kDurationS), d = std::to_string(domain);
  const std::vector<std::string> common = {"track", "--controller", kind,       "--estimator",
                                           "truth", "--reference",  "triangle", "--rate-hz",
                                           rate,    "--duration-s", duration,   "--seed",
                                           seed,    "--format",     "json"};
  std::vector<std::string> here = {PAMCTL_TOOL_PATH};
  here.insert(here.end(), common.begin(), common.end());
  for (const char* x : {"--load-n", "1.2", "--out"}) here.push_back(x);
  here.push_back(tmp + "_sim.csv");
  const nlohmann::json sim = track_summary(here);

  ChildProcess rig({PAMCTL_TOOL_PATH, "node", "rig", "--domain", d, "--rate-hz", rate,
                    "--transport", "loopback", "--load-n", std::to_string(kLoadN), "--seed", seed});
  ASSERT_TRUE(rig.wait_line("rig: rig_waiting", 15s)) << rig.output();
  std::vector<std::string> there = {PAMCTL_TOOL_PATH};
  there.insert(there.end(), common.begin(), common.end());
  for (const char* x : {"--rig", "dds:rig1", "--transport", "loopback", "--domain"})
    there.push_back(x);
  there.push_back(d);
  there.push_back("--out");
  there.push_back(tmp + "_dds.csv");
  const nlohmann::json dds = track_summary(there);
  rig.signal(SIGINT);
  ASSERT_EQ(rig.wait_exit(10s), 0) << rig.output();
  ASSERT_FALSE(sim.is_null() || dds.is_null());
  EXPECT_EQ(dds["rig"], "dds:rig1");
  EXPECT_TRUE(dds["load_n"].is_null()) << "a DDS rig's load is its own";
  EXPECT_EQ(dds["ticks"], sim["ticks"]);
  // A sample the loop did not get in time would be a held (safety) tick: then the comparison
  // would be about the host's load, not the transport. (The rig vents once, after `track`
  // has exited: its liveliness is gone.)
  ASSERT_EQ(dds["safety_ticks"], 0) << rig.output();
  const double a = sim["tracking_rmse_mm"], b = dds["tracking_rmse_mm"];
  std::printf(
      "%s tracking RMSE: track on the simulator %.4f mm, on a DDS rig %.4f mm (ratio %.3f)\n",
      kind.c_str(), a, b, b / a);
  EXPECT_NEAR(b, a, 0.10 * a);
  std::remove((tmp + "_sim.csv").c_str());
  std::remove((tmp + "_dds.csv").c_str());
}

}  // namespace

TEST(TrackOverFastDds, PidOnADdsRigTracksAsOnTheSimulatorWithinTenPercent) {
  compare_track_rigs("pid", 113);
}

TEST(TrackOverFastDds, MpcOnADdsRigTracksAsOnTheSimulatorWithinTenPercent) {
  compare_track_rigs("mpc", 114);
}
