// Issue 19's last figure: `pamctl track --rig dds:rig1` over the whole chain (Fast DDS ->
// `pamctl node rig --driver serial:PTY` -> the wire protocol -> the reference firmware with the
// laser channel in simavr -> the simulated muscle wired to its pins) tracks as `pamctl track`
// on the simulator with the same seed and load: within 10 % in tracking RMSE for the PID, 15 %
// for the MPC, whose RMSE the chain's 10-bit laser and pressure counts alone raise by about 5 %
// and whose runs spread by about +-3 % (docs/board-protocol.md, "A step is paced by the
// board"); the one tick of measurement delay this test was written against made them 1.2x
// and 3x.
// The loop runs on the true length (--estimator truth): the laser on ADC3, 10-bit. The chain
// matches because BoardPlant::step returns the first sample taken after its setpoint was
// applied (wire protocol 2's applied_seq) and the rig node, paced by the board, steps as soon
// as the command for the last sample arrives (docs/board-protocol.md, "A step is paced by the
// board"). What remains is the chain's own, mostly the 10-bit laser and pressure counts (MPC
// about +5 %, PID under 1 %), and the command acting a sensor -> command latency later in the
// period than in the simulator (median 3.4 ms of 100 ms).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../tool/tool_runner.hpp"
#include "../transport/child_process.hpp"
#include "../transport/track_summary.hpp"
#include "board_sim.hpp"
#include "wired_rig.hpp"

namespace pamctl::test {
namespace {

using namespace std::chrono_literals;

constexpr std::uint64_t kSeed = 3;
constexpr double kLoadN = 1.5;

class TrackOverSerialChain : public ToolTest {
 protected:
  /// The reference wiring's pressure, fiber and load maps and the laser of WiredRig on
  /// channel 4: length_mm = kLaserMinMm + kLaserMmPerCount * (counts + 0.5).
  std::string write_rig_config() {
    const std::string path = p("rig.json");
    nlohmann::json j = {{"format", "pamctl-rig"}};
    j["channels"]["length_mm"] = {
        {"channel", 4},
        {"scale", WiredRig::kLaserMmPerCount},
        {"offset", WiredRig::kLaserMinMm + 0.5 * WiredRig::kLaserMmPerCount}};
    std::ofstream(path) << j.dump(2) << "\n";
    return path;
  }

  void compare(const std::string& kind, int domain, double bound) {
    const std::string seed = std::to_string(kSeed), d = std::to_string(domain);
    const std::vector<std::string> common = {
        PAMCTL_TOOL_PATH, "track",    "--controller", kind,   "--estimator",  "truth",
        "--reference",    "triangle", "--rate-hz",    "10",   "--duration-s", "20",
        "--seed",         seed,       "--format",     "json", "--out"};
    std::vector<std::string> here = common;
    for (const std::string& x : {p("sim.csv"), std::string("--load-n"), std::to_string(kLoadN)})
      here.push_back(x);
    const nlohmann::json sim = track_summary(here);

    WiredRig rig(kSeed, kLoadN, WiredRig::Laser::kWired);
    PtyBoard board(PAMCTL_FIRMWARE_LASER_ELF, [&rig](BoardSim& b, double dt) { rig(b, dt); });
    ChildProcess rig_node({PAMCTL_TOOL_PATH, "node", "rig", "--driver", "serial:" + board.device(),
                           "--rig-config", write_rig_config(), "--rate-hz", "10", "--transport",
                           "loopback", "--domain", d});
    ASSERT_TRUE(rig_node.wait_line("rig: board firmware 2.0.0", 20s)) << rig_node.output();
    ASSERT_NE(rig_node.output().find("4 channels"), std::string::npos) << rig_node.output();
    ASSERT_TRUE(rig_node.wait_line("rig: rig_waiting", 15s)) << rig_node.output();
    std::vector<std::string> there = common;
    for (const std::string& x :
         {p("chain.csv"), std::string("--rig"), std::string("dds:rig1"), std::string("--transport"),
          std::string("loopback"), std::string("--domain"), d})
      there.push_back(x);
    const nlohmann::json chain = track_summary(there);
    rig_node.signal(SIGINT);
    ASSERT_EQ(rig_node.wait_exit(20s), 0) << rig_node.output();
    ASSERT_FALSE(sim.is_null() || chain.is_null());
    EXPECT_EQ(chain["ticks"], sim["ticks"]);
    // A held (safety) tick would make the comparison about the host's load, not the chain.
    ASSERT_EQ(chain["safety_ticks"], 0) << rig_node.output();
    const double a = sim["tracking_rmse_mm"], b = chain["tracking_rmse_mm"];
    std::printf(
        "%s tracking RMSE: track on the simulator %.4f mm, over the firmware chain %.4f mm "
        "(ratio %.3f)\n",
        kind.c_str(), a, b, b / a);
    EXPECT_NEAR(b, a, bound * a);
  }
};

TEST_F(TrackOverSerialChain, PidOnTheFirmwareTracksAsOnTheSimulatorWithinTenPercent) {
  compare("pid", 132, 0.10);
}

TEST_F(TrackOverSerialChain, MpcOnTheFirmwareTracksAsOnTheSimulatorWithinFifteenPercent) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // The chain runs in real time: under a sanitizer's slowdown the MPC's solves and the
  // firmware's simulation miss the period, and the comparison measures the build, not the
  // chain (2.5x under ASan+UBSan on 2 cores). The PID, a few microseconds a tick, still runs.
  GTEST_SKIP() << "a real-time comparison; the sanitizer build is too slow for the MPC's period";
#endif
  compare("mpc", 133, 0.15);
}

}  // namespace
}  // namespace pamctl::test
