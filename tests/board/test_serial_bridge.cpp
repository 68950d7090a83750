// The serial bridge end to end: BoardPlant (the PC side, a pamctl::Plant) opens a pty as it
// would open /dev/ttyACM0; behind it the reference firmware runs in simavr in real time, its
// ADC pins fed by the rig simulator through the sensors' transfer curves and its PWM read back
// as the regulator command (docs/board-protocol.md, "Rig config").
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <mutex>
#include <thread>
#include <utility>

#include <pamctl/board/board_plant.hpp>
#include <pamctl/error.hpp>
#include <pamctl/sim/simulator.hpp>

#include "board_sim.hpp"
#include "wired_rig.hpp"

namespace pamctl::test {
namespace {

using namespace std::chrono_literals;

class SerialBridge : public ::testing::Test {
 protected:
  WiredRig rig;
  PtyBoard board{PAMCTL_FIRMWARE_ELF, [this](BoardSim& b, double dt) { rig(b, dt); }};
};

TEST_F(SerialBridge, HandshakeConfiguresTheBoard) {
  board::RigConfig c;
  c.rate_hz = 50;
  c.watchdog_ms = 300;
  board::BoardPlant plant(board.device(), c);
  EXPECT_EQ(plant.status().hello.rate_hz, 50);
  EXPECT_EQ(plant.status().hello.watchdog_ms, 300);
  EXPECT_EQ(plant.status().hello.channel_count, 3);
  EXPECT_EQ(plant.status().resets, 0u);
}

TEST_F(SerialBridge, CommandsReachTheRegulatorAndTheSensorsComeBackInTheirUnits) {
  board::BoardPlant plant(board.device(), board::RigConfig{});
  Sample s;
  for (int k = 0; k < 200; ++k) s = plant.step(150.0, 0.01);  // 2 s at 100 Hz
  std::uint16_t pwm = 0;
  board.with_board([&](BoardSim& b) { pwm = b.pwm_counts(); });
  EXPECT_EQ(pwm, std::lround(150.0 / (500.0 / 1023.0)));
  const Sample truth = rig.truth();
  // One count of the 10-bit ADC: 0.61 kPa, 4.9 mV, 4.9 mN; the truth moves between samples.
  EXPECT_NEAR(s.pressure_kpa, truth.pressure_kpa, 2.0);
  EXPECT_NEAR(s.pressure_kpa, 150.0, 8.0);
  EXPECT_NEAR(s.fiber, truth.fiber, 0.02);
  EXPECT_NEAR(s.load_n, 1.5, 0.05);
  EXPECT_NEAR(s.command_kpa, 150.0, 0.5);
  EXPECT_GT(s.time_s, 1.8);
  EXPECT_EQ(plant.status().timeouts, 0u);
  EXPECT_EQ(plant.status().link.dropped(), 0u);
  EXPECT_FALSE(plant.status().last_flags & PAMCTL_WIRE_FLAG_VENTED);
}

// The reference firmware speaks wire protocol 2 (CRC-32C); a board with the old firmware
// (version 1, CRC-16) still works: the PC hears its version and answers in it.
TEST_F(SerialBridge, TheBoardSpeaksVersionTwoAndTheHelloSaysSo) {
  board::BoardPlant plant(board.device(), board::RigConfig{});
  EXPECT_EQ(plant.status().wire_version, PAMCTL_WIRE_V2);
  EXPECT_EQ(plant.status().hello.firmware_major, 2);
  for (int k = 0; k < 50; ++k) (void)plant.step(100.0, 0.01);
  EXPECT_TRUE(plant.last_frame().flags & PAMCTL_WIRE_FLAG_APPLIED);
  EXPECT_EQ(plant.status().link.dropped(), 0u);
}

// A step is paced by the board (docs/board-protocol.md, "A step is paced by the board"): it
// returns the first sample taken after its own setpoint was applied, so the applied setpoint's
// sequence number moves on by exactly one per step, whatever was on the line before (here a
// step taken late, with samples of older setpoints waiting). A step whose setpoint reached the
// board only after its next sample (the host stalled for a board period) must say so.
TEST_F(SerialBridge, EachStepReturnsTheFirstSampleTakenAfterItsSetpoint) {
  board::BoardPlant plant(board.device(), board::RigConfig{});
  (void)plant.step(50.0, 0.01);
  ASSERT_TRUE(plant.last_frame().flags & PAMCTL_WIRE_FLAG_APPLIED);
  // One SETPOINT per step: step k's has the first one's number + k + 1.
  const std::uint16_t first = plant.last_frame().applied_seq;
  for (int k = 0; k < 40; ++k) {
    if (k % 10 == 5) std::this_thread::sleep_for(35ms);  // late: 3 samples wait on the line
    const std::uint64_t late = plant.status().late;
    (void)plant.step(50.0 + k, 0.01);
    ASSERT_TRUE(plant.last_frame().flags & PAMCTL_WIRE_FLAG_APPLIED);
    if (plant.status().late == late) {
      EXPECT_EQ(static_cast<std::uint16_t>(plant.last_frame().applied_seq - first), k + 1)
          << "step " << k << ": its sample does not show its setpoint";
    }
  }
  EXPECT_LT(plant.status().late, 20u) << "at 100 Hz the line's round trip is under a period";
  EXPECT_EQ(plant.status().timeouts, 0u);
  EXPECT_TRUE(plant.paced_by_hardware());
}

TEST(SerialBridgeOldFirmware, ABoardSpeakingVersionOneIsStillDriven) {
  WiredRig rig;
  PtyBoard board{PAMCTL_FIRMWARE_WIRE1_ELF, [&rig](BoardSim& b, double dt) { rig(b, dt); }};
  board::RigConfig c;
  c.rate_hz = 50;
  board::BoardPlant plant(board.device(), c);
  EXPECT_EQ(plant.status().wire_version, PAMCTL_WIRE_V1);
  EXPECT_EQ(plant.status().hello.firmware_major, 1);
  EXPECT_EQ(plant.status().hello.rate_hz, 50);
  Sample s;
  for (int k = 0; k < 100; ++k) s = plant.step(150.0, 0.02);  // 2 s at 50 Hz
  std::uint16_t pwm = 0;
  board.with_board([&](BoardSim& b) { pwm = b.pwm_counts(); });
  EXPECT_EQ(pwm, std::lround(150.0 / (500.0 / 1023.0)));  // its setpoints, in version 1, act
  EXPECT_NEAR(s.pressure_kpa, 150.0, 8.0);
  EXPECT_FALSE(plant.last_frame().flags & PAMCTL_WIRE_FLAG_APPLIED);  // not in version 1
  EXPECT_EQ(plant.status().timeouts, 0u);
  EXPECT_EQ(plant.status().link.dropped(), 0u);
  EXPECT_FALSE(plant.status().last_flags & PAMCTL_WIRE_FLAG_VENTED);
}

// BoardStatus::sample_read_ns, where bench_bridge's latency starts: set when the sample's bytes
// were read, so within the step that returned it.
TEST_F(SerialBridge, TheSampleReadTimeFallsInsideTheStepThatReturnedIt) {
  board::BoardPlant plant(board.device(), board::RigConfig{});
  const auto ns = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  for (int k = 0; k < 20; ++k) {
    const std::int64_t before = ns();
    const std::uint64_t samples = plant.status().samples;
    (void)plant.step(100.0, 0.01);
    const std::int64_t after = ns();
    ASSERT_GT(plant.status().samples, samples);
    EXPECT_GE(plant.status().sample_read_ns, before);
    EXPECT_LE(plant.status().sample_read_ns, after);
  }
}

TEST_F(SerialBridge, ThePcGoingSilentIsVentedByTheBoard) {
  board::BoardPlant plant(board.device(), board::RigConfig{});
  for (int k = 0; k < 50; ++k) (void)plant.step(200.0, 0.01);
  std::this_thread::sleep_for(500ms);  // no setpoint for twice the watchdog
  std::uint16_t pwm = 1;
  board.with_board([&](BoardSim& b) { pwm = b.pwm_counts(); });
  EXPECT_EQ(pwm, 0) << "the board did not vent";
}

TEST_F(SerialBridge, APulledCableGivesNaNsAndTheBoardComesBack) {
  board::BoardPlant plant(board.device(), board::RigConfig{});
  for (int k = 0; k < 20; ++k) (void)plant.step(100.0, 0.01);
  board.set_unplugged(true);
  const Sample lost = plant.step(100.0, 0.01);
  EXPECT_TRUE(std::isnan(lost.pressure_kpa));
  EXPECT_TRUE(std::isnan(lost.fiber));
  EXPECT_GE(plant.status().timeouts, 1u);
  std::this_thread::sleep_for(400ms);  // meanwhile the board vents by itself
  board.set_unplugged(false);
  Sample back;
  for (int k = 0; k < 30; ++k) back = plant.step(100.0, 0.01);
  EXPECT_TRUE(std::isfinite(back.pressure_kpa));
  EXPECT_FALSE(plant.status().last_flags & PAMCTL_WIRE_FLAG_VENTED) << "commands resumed";
}

TEST(RigConfigFile, LoadsAndNamesTheBadField) {
  const std::string path = ::testing::TempDir() + "pamctl_rig_config.json";
  std::ofstream(path) << R"({"format": "pamctl-rig", "rate_hz": 200, "watchdog_ms": 100,
    "channels": {"pressure_kpa": {"channel": 1, "scale": 0.5, "offset": -10},
                 "length_mm": {"channel": 4, "scale": 0.1, "offset": 50}},
    "regulator": {"kpa_per_count": 0.25, "max_kpa": 250}})";
  const board::RigConfig c = board::load_rig_config(path);
  EXPECT_EQ(c.rate_hz, 200);
  EXPECT_EQ(c.watchdog_ms, 100);
  EXPECT_EQ(c.pressure_kpa(100), 40.0);
  EXPECT_EQ(c.length_mm.channel, PAMCTL_WIRE_CH_LASER);
  EXPECT_EQ(c.regulator_kpa_per_count, 0.25);
  EXPECT_EQ(c.max_kpa, 250);
  std::ofstream(path) << R"({"format": "pamctl-rig", "channels": {"fibre": {"channel": 2}}})";
  try {
    (void)board::load_rig_config(path);
    ADD_FAILURE() << "a typo was accepted";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "channels.fibre");
    EXPECT_NE(std::string(e.what()).find("expected pressure_kpa, fiber"), std::string::npos);
  }
  std::ofstream(path) << R"({"format": "pamctl-rig", "regulator": {"max_kpa": 900}})";
  EXPECT_THROW((void)board::load_rig_config(path), ModelError);

  // A misspelt or mistyped field is refused naming it, never ignored or wrapped around.
  const std::pair<const char*, const char*> bad[] = {
      {R"({"format": "pamctl-rig", "rate_hzz": 200})", "rate_hzz"},
      {R"({"format": "pamctl-rig", "channels": {"fiber": {"channel": 2, "sclae": 1}}})",
       "channels.fiber.sclae"},
      {R"({"format": "pamctl-rig", "regulator": 0.5})", "regulator"},
      {R"({"format": "pamctl-rig", "regulator": {"kpa_per_cnt": 0.5}})", "regulator.kpa_per_cnt"},
      {R"({"format": "pamctl-rig", "channels": {"pressure_kpa": {"channel": 257}}})",
       "channels.pressure_kpa.channel"},
      {R"({"format": "pamctl-rig", "channels": {"pressure_kpa": {"channel": 1.5}}})",
       "channels.pressure_kpa.channel"},
      {R"({"format": "pamctl-rig", "watchdog_ms": 250.5})", "watchdog_ms"},
      {R"({"format": "pamctl-rig", "baud": 1e30})", "baud"},
  };
  for (const auto& [text, field] : bad) {
    std::ofstream(path) << text;
    try {
      (void)board::load_rig_config(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ModelError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  }
  // The record `pamctl rig calibrate` writes beside the fields is part of the format.
  std::ofstream(path) << R"({"format": "pamctl-rig", "calibration": {"channels": []}})";
  EXPECT_NO_THROW((void)board::load_rig_config(path));
}

TEST(BoardPlantErrors, AMissingDeviceOrASilentLineIsAnIoErrorNamingIt) {
  try {
    board::BoardPlant plant("/nonexistent/ttyACM9", board::RigConfig{});
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyACM9"), std::string::npos);
  }
}

}  // namespace
}  // namespace pamctl::test
