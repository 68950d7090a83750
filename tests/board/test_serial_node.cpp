// The whole chain as real processes: `pamctl node control` (a linear estimator and the PID)
// -> Fast DDS over loopback -> `pamctl node rig --driver serial:PTY` -> the wire protocol -> the
// reference firmware in simavr -> the simulated muscle wired to its pins. The loop holds a
// length reference on the estimate; a pulled cable puts the rig node in rig_fault (vented) and
// plugging it back resumes the loop.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>

#include "../tool/tool_runner.hpp"
#include "../transport/child_process.hpp"
#include "board_sim.hpp"
#include "wired_rig.hpp"

namespace pamctl::test {
namespace {

using namespace std::chrono_literals;

class SerialNode : public ToolTest {};

TEST_F(SerialNode, ControlNodeDdsRigNodeSerialFirmwareAndMuscleCloseTheLoop) {
  // A linear estimator trained on the simulator's manual-regulator set (pressure, fiber).
  ASSERT_EQ(run("simulate --protocol train --out " + p("train.csv")).code, 0);
  ASSERT_EQ(run("train --model linear --data " + p("train.csv") + " --out " + p("lin.json")).code,
            0);
  WiredRig rig;
  PtyBoard board(PAMCTL_FIRMWARE_ELF, [&rig](BoardSim& b, double dt) { rig(b, dt); });
  const std::string domain = "83";
  ChildProcess rig_node({PAMCTL_TOOL_PATH, "node", "rig", "--driver", "serial:" + board.device(),
                         "--rate-hz", "10", "--transport", "loopback", "--domain", domain});
  ASSERT_TRUE(rig_node.wait_line("rig: board firmware 2.0.0", 20s)) << rig_node.output();
  ChildProcess control({PAMCTL_TOOL_PATH, "node", "control", "--estimator", p("lin.json"),
                        "--controller", "pid", "--reference-mm", "93", "--rate-hz", "10",
                        "--transport", "loopback", "--domain", domain});
  ASSERT_TRUE(rig_node.wait_line("rig: rig_running", 30s)) << rig_node.output();
  std::this_thread::sleep_for(10s);  // settle on the reference
  const double held = rig.truth().length_mm;
  // The linear fit's own error at 1.5 N is about 1 mm (docs/estimators.md); the loop holds the
  // estimate, so the true length is within a few mm of the reference.
  EXPECT_NEAR(held, 93.0, 3.0) << rig_node.output() << control.output();
  std::uint16_t pwm = 0;
  board.with_board([&](BoardSim& b) { pwm = b.pwm_counts(); });
  EXPECT_GT(pwm, 20) << "no pressure commanded";

  board.set_unplugged(true);
  const auto fault = rig_node.wait_line("rig: rig_fault", 10s);
  ASSERT_TRUE(fault) << rig_node.output();
  EXPECT_NE(fault->text.find("no sample from the board"), std::string::npos) << fault->text;
  std::this_thread::sleep_for(1s);
  board.with_board([&](BoardSim& b) { pwm = b.pwm_counts(); });
  EXPECT_EQ(pwm, 0) << "the board did not vent when its PC went silent";
  board.set_unplugged(false);
  ASSERT_TRUE(rig_node.wait_line("hardware back", 10s)) << rig_node.output();
  // Running again: the last state line is rig_running (directly, or after rig_waiting).
  const auto running = [&] {
    const std::string out = rig_node.output();
    const auto last = out.rfind("rig: rig_");
    return last != std::string::npos && out.compare(last, 16, "rig: rig_running") == 0;
  };
  for (int k = 0; k < 100 && !running(); ++k) std::this_thread::sleep_for(100ms);
  EXPECT_TRUE(running()) << rig_node.output();
  control.signal(SIGINT);
  rig_node.signal(SIGINT);
  EXPECT_EQ(control.wait_exit(20s), 0) << control.output();
  EXPECT_EQ(rig_node.wait_exit(20s), 0) << rig_node.output();
  // The exit lines: the loop's latency was measured, and the line's counters follow.
  ASSERT_TRUE(rig_node.wait_eof(5s));
  const std::string out = rig_node.output();
  EXPECT_NE(out.find("latency_p50_us="), std::string::npos) << out;
  EXPECT_EQ(out.find("latency_count=0 "), std::string::npos) << out;
  EXPECT_NE(out.find("rig: board: samples="), std::string::npos) << out;
}

}  // namespace
}  // namespace pamctl::test
