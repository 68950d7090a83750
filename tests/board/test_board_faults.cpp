// Hardware faults of a serial rig, mapped to health and to the rig node's state: a pulled cable
// (the board silent), a device that vanishes and comes back, a CRC storm, a board reset
// mid-run. Each fault vents and is reported; the rig resumes when the board is back. The
// firmware runs in simavr behind a pty (tests/board/board_sim.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <pamctl/board/board_plant.hpp>
#include <pamctl/transport/in_process.hpp>
#include <pamctl/transport/nodes.hpp>
#include <pamctl/transport/transport.hpp>

#include "board_sim.hpp"

namespace pamctl::test {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// A board with constant sensor voltages (the faults, not the physics, are under test).
void still_rig(BoardSim& b, double) {
  b.set_adc_mv(0, 1500);
  b.set_adc_mv(1, 1800);
  b.set_adc_mv(2, 1500);
}

// Steps until the plant's health is `ok` (or 2 s pass); returns the last health.
PlantHealth step_until(board::BoardPlant& plant, bool ok) {
  PlantHealth h = plant.health();
  for (int k = 0; k < 200 && h.ok != ok; ++k) {
    (void)plant.step(50.0, 0.01);
    h = plant.health();
  }
  return h;
}

TEST(BoardFaults, APulledCableIsSilenceAndThePlugBackResumes) {
  PtyBoard board(PAMCTL_FIRMWARE_ELF, still_rig);
  board::BoardPlant plant(board.device(), board::RigConfig{});
  EXPECT_TRUE(step_until(plant, true).ok);
  board.set_unplugged(true);
  const PlantHealth h = step_until(plant, false);
  EXPECT_FALSE(h.ok);
  EXPECT_STREQ(h.reason, "no sample from the board (silent or unplugged)");
  EXPECT_EQ(h.faults, 1u);
  board.set_unplugged(false);
  EXPECT_TRUE(step_until(plant, true).ok);
}

TEST(BoardFaults, ACrcStormIsReportedAndEndsWithIt) {
  PtyBoard board(PAMCTL_FIRMWARE_ELF, still_rig);
  board::BoardPlant plant(board.device(), board::RigConfig{});
  EXPECT_TRUE(step_until(plant, true).ok);
  board.set_corruption(3);  // a bit of every third byte: nearly every frame fails its CRC
  // The first corrupted steps can end without a sample before 8 bad frames have come (the
  // storm's threshold): silence is reported first, then the storm, within 2 s.
  PlantHealth h = step_until(plant, false);
  for (int k = 0; k < 200 && !h.ok && std::string(h.reason).find("CRC storm") == std::string::npos;
       ++k) {
    EXPECT_STREQ(h.reason, "no sample from the board (silent or unplugged)");
    (void)plant.step(50.0, 0.01);
    h = plant.health();
  }
  EXPECT_FALSE(h.ok);
  EXPECT_NE(std::string(h.reason).find("CRC storm"), std::string::npos) << h.reason;
  // Frames failing the frame checks (a flipped version byte is read as another version, which
  // decides the CRC, so it counts there).
  const board::LinkStats& l = plant.status().link;
  EXPECT_GE(l.bad_crc + l.bad_cobs + l.bad_version + l.bad_length + l.too_short + l.bad_type, 8u);
  board.set_corruption(0);
  EXPECT_TRUE(step_until(plant, true).ok);
}

TEST(BoardFaults, ABoardResetMidRunIsReportedAndTheBoardIsConfiguredAgain) {
  PtyBoard board(PAMCTL_FIRMWARE_ELF, still_rig);
  board::RigConfig config;
  config.rate_hz = 50;  // not the firmware's default: a reset board must be told again
  board::BoardPlant plant(board.device(), config);
  EXPECT_TRUE(step_until(plant, true).ok);
  // Running first: samples after its boot sample (a board reset before it ever ran is just its
  // power-up, and the plant does not call it a restart).
  for (int k = 0; k < 100 && plant.status().samples < 5; ++k) (void)plant.step(50.0, 0.02);
  ASSERT_GE(plant.status().samples, 5u);
  board.with_board([](BoardSim& b) { b.reset(); });
  bool reported = false;
  for (int k = 0; k < 100 && !reported; ++k) {
    (void)plant.step(50.0, 0.02);
    reported = !plant.health().ok &&
               std::string(plant.health().reason).find("restarted") != std::string::npos;
  }
  EXPECT_TRUE(reported);
  EXPECT_EQ(plant.status().resets, 1u);
  EXPECT_TRUE(step_until(plant, true).ok);
  for (int k = 0; k < 20; ++k) (void)plant.step(50.0, 0.02);
  EXPECT_EQ(plant.status().hello.rate_hz, 50) << "the reset board was not configured again";
  EXPECT_TRUE(plant.health().ok);
}

TEST(BoardFaults, AVanishedDeviceIsReopenedWhenItComesBack) {
  // The device path a user gives is a link (as udev's /dev/serial/by-id/... are): unplugging
  // removes the device behind it, plugging in makes a new one under the same name.
  const std::string link =
      ::testing::TempDir() + "pamctl_board_" + std::to_string(::getpid()) + "_tty";
  fs::remove(link);
  auto board = std::make_unique<PtyBoard>(PAMCTL_FIRMWARE_ELF, still_rig);
  fs::create_symlink(board->device(), link);
  board::BoardPlant plant(link, board::RigConfig{});
  EXPECT_TRUE(step_until(plant, true).ok);
  board.reset();  // the device is gone
  fs::remove(link);
  const PlantHealth gone = step_until(plant, false);
  EXPECT_FALSE(gone.ok);
  for (int k = 0; k < 20; ++k) (void)plant.step(0.0, 0.01);
  EXPECT_NE(std::string(plant.health().reason).find("gone"), std::string::npos)
      << plant.health().reason;
  board = std::make_unique<PtyBoard>(PAMCTL_FIRMWARE_ELF, still_rig);
  fs::create_symlink(board->device(), link);
  EXPECT_TRUE(step_until(plant, true).ok);
  const Sample s = plant.step(0.0, 0.01);
  EXPECT_NEAR(s.fiber, 1.8, 0.01);
  fs::remove(link);
}

// The rig node maps the plant's faults to its state: rig_fault (vented, with the reason),
// then rig_waiting when the board is back.
TEST(BoardFaults, TheRigNodeVentsAndReportsAFaultAndResumes) {
  PtyBoard board(PAMCTL_FIRMWARE_ELF, still_rig);
  board::BoardPlant plant(board.device(), board::RigConfig{});
  auto bus = transport::InProcessBus::create();
  transport::TransportOptions options;
  options.rate_hz = 100;
  transport::InProcessTransport t(bus, options);
  transport::RigNode node(t, plant);
  const auto now = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  for (int k = 0; k < 20; ++k) (void)node.tick(now());
  EXPECT_EQ(node.state(), transport::NodeState::kRigWaiting);
  board.set_unplugged(true);
  for (int k = 0; k < 50 && node.state() != transport::NodeState::kRigFault; ++k)
    (void)node.tick(now());
  ASSERT_EQ(node.state(), transport::NodeState::kRigFault);
  EXPECT_NE(std::string(node.status().message()).find("no sample from the board"),
            std::string::npos)
      << node.status().message();
  EXPECT_EQ(node.applied_command_kpa(), 0.0);
  EXPECT_EQ(node.stats().fault_events, 1u);
  board.set_unplugged(false);
  for (int k = 0; k < 100 && node.state() == transport::NodeState::kRigFault; ++k)
    (void)node.tick(now());
  EXPECT_EQ(node.state(), transport::NodeState::kRigWaiting);
  EXPECT_NE(std::string(node.status().message()).find("hardware back"), std::string::npos);
  node.stop(now());
}

}  // namespace
}  // namespace pamctl::test
