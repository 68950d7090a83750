// The reference firmware (examples/firmware/pamctl_board.c), the same .elf a user flashes, run
// in simavr: it says HELLO, samples its ADC pins at the configured rate, drives the regulator
// PWM from valid setpoints only, and vents by itself when the PC goes silent.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <pamctl/board/protocol.hpp>

#include "board_sim.hpp"

namespace pamctl::test {
namespace {

using board::Frame;

// What the board sent, decoded.
struct Received {
  std::vector<Frame> hellos, samples;
};

class FirmwareSim : public ::testing::Test {
 protected:
  BoardSim sim{PAMCTL_FIRMWARE_ELF};
  board::FrameDecoder decoder;
  std::uint16_t pc_seq = 0;

  Received run(double seconds) {
    sim.run_for(seconds);
    const auto bytes = sim.take_output();
    std::vector<Frame> frames(bytes.size() / 8 + 4);
    frames.resize(decoder.feed(bytes.data(), bytes.size(), frames.data(), frames.size()));
    Received r;
    for (const auto& f : frames)
      (f.kind == Frame::Kind::kHello ? r.hellos : r.samples).push_back(f);
    return r;
  }
  void setpoint(std::uint16_t counts) {
    std::uint8_t f[board::kMaxFrameBytes];
    sim.send(f, board::encode_setpoint(pc_seq++, counts, f));
  }
  void config(std::uint16_t rate_hz, std::uint16_t watchdog_ms) {
    std::uint8_t f[board::kMaxFrameBytes];
    sim.send(f, board::encode_config(pc_seq++, {rate_hz, watchdog_ms}, f));
  }
};

TEST_F(FirmwareSim, SaysHelloThenSamplesItsPinsAtTheDefaultRate) {
  sim.set_adc_mv(0, 1000);  // pressure
  sim.set_adc_mv(1, 2500);  // fiber
  sim.set_adc_mv(2, 4000);  // load
  const Received r = run(0.5);
  ASSERT_EQ(r.hellos.size(), 1u);
  const board::Hello& h = r.hellos[0].hello;
  EXPECT_EQ(h.firmware_major, 2);
  EXPECT_EQ(r.hellos[0].version, PAMCTL_WIRE_V2);
  EXPECT_EQ(h.rate_hz, 100);
  EXPECT_EQ(h.watchdog_ms, 250);
  EXPECT_EQ(h.setpoint_max, 1023);
  ASSERT_EQ(h.channel_count, 3);
  EXPECT_EQ(h.channels[0], PAMCTL_WIRE_CH_PRESSURE);
  EXPECT_EQ(h.channels[1], PAMCTL_WIRE_CH_FIBER);
  EXPECT_EQ(h.channels[2], PAMCTL_WIRE_CH_LOAD);
  // 0.5 s at 100 Hz, every 10 ms of board time, counts of a 10-bit ADC on 5 V.
  ASSERT_GE(r.samples.size(), 48u);
  ASSERT_LE(r.samples.size(), 50u);
  for (std::size_t k = 1; k < r.samples.size(); ++k)
    EXPECT_EQ(r.samples[k].sample.board_time_us - r.samples[k - 1].sample.board_time_us, 10000u);
  const auto& s = r.samples.back().sample;
  EXPECT_NEAR(s.counts[0], 1000.0 * 1024 / 5000, 2);
  EXPECT_NEAR(s.counts[1], 2500.0 * 1024 / 5000, 2);
  EXPECT_NEAR(s.counts[2], 4000.0 * 1024 / 5000, 2);
  EXPECT_TRUE(r.samples.front().sample.flags & PAMCTL_WIRE_FLAG_FRESH_BOOT);
  EXPECT_FALSE(r.samples.back().sample.flags & PAMCTL_WIRE_FLAG_FRESH_BOOT);
  EXPECT_TRUE(s.flags & PAMCTL_WIRE_FLAG_VENTED) << "no setpoint yet: vented";
  EXPECT_FALSE(s.flags & PAMCTL_WIRE_FLAG_APPLIED) << "no setpoint yet: none applied";
  for (const auto& f : r.samples) EXPECT_EQ(f.version, PAMCTL_WIRE_V2);
  EXPECT_EQ(decoder.stats().dropped() + decoder.stats().lost, 0u);
}

// Wire protocol 2: each sample names the last setpoint applied before it was taken. The
// samples before a setpoint's arrival carry the previous one, every sample after it this one;
// a dropped setpoint (here: version 1, which the firmware does not accept) changes nothing.
TEST_F(FirmwareSim, EachSampleCarriesTheSequenceOfTheLastAppliedSetpoint) {
  (void)run(0.05);
  setpoint(300);
  const std::uint16_t first = static_cast<std::uint16_t>(pc_seq - 1);
  Received r = run(0.03);
  ASSERT_GE(r.samples.size(), 2u);
  // A sample taken while the frame was still on the line (0.2 ms at 500 kBd) has none yet.
  std::size_t k = 0;
  while (k < r.samples.size() && !(r.samples[k].sample.flags & PAMCTL_WIRE_FLAG_APPLIED)) ++k;
  EXPECT_LE(k, 1u);
  for (; k < r.samples.size(); ++k) {
    EXPECT_TRUE(r.samples[k].sample.flags & PAMCTL_WIRE_FLAG_APPLIED);
    EXPECT_EQ(r.samples[k].sample.applied_seq, first);
  }
  setpoint(400);
  const std::uint16_t second = static_cast<std::uint16_t>(pc_seq - 1);
  r = run(0.03);
  ASSERT_FALSE(r.samples.empty());
  EXPECT_EQ(r.samples.back().sample.applied_seq, second);
  EXPECT_EQ(sim.pwm_counts(), 400);
  std::uint8_t f[board::kMaxFrameBytes];
  sim.send(f, board::encode_setpoint(pc_seq++, 700, f, PAMCTL_WIRE_V1));
  r = run(0.03);
  EXPECT_EQ(sim.pwm_counts(), 400) << "a version 1 setpoint was acted on";
  ASSERT_FALSE(r.samples.empty());
  EXPECT_EQ(r.samples.back().sample.applied_seq, second);
  // A CONFIG starts the PC's count again: no setpoint applied since.
  config(100, 250);
  r = run(0.05);
  ASSERT_FALSE(r.samples.empty());
  EXPECT_FALSE(r.samples.back().sample.flags & PAMCTL_WIRE_FLAG_APPLIED);
}

TEST_F(FirmwareSim, ValidSetpointsDriveThePwmAndSilenceVentsWithinTheWatchdog) {
  (void)run(0.05);
  setpoint(512);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 512);
  // Keep commanding for 0.3 s: no vent.
  for (int k = 0; k < 15; ++k) {
    setpoint(600);
    const Received r = run(0.02);
    for (const auto& f : r.samples) {
      if (k > 0) {
        EXPECT_FALSE(f.sample.flags & PAMCTL_WIRE_FLAG_VENTED);
      }
    }
  }
  EXPECT_EQ(sim.pwm_counts(), 600);
  // Silence: vented within the 250 ms watchdog (plus a sample period), not before.
  (void)run(0.2);
  EXPECT_EQ(sim.pwm_counts(), 600) << "vented before the watchdog time";
  const Received r = run(0.07);
  EXPECT_EQ(sim.pwm_counts(), 0) << "not vented after the watchdog time";
  ASSERT_FALSE(r.samples.empty());
  EXPECT_TRUE(r.samples.back().sample.flags & PAMCTL_WIRE_FLAG_VENTED);
}

TEST_F(FirmwareSim, BadRepeatedAndOutOfRangeSetpointsAreNeverActedOn) {
  (void)run(0.05);
  setpoint(300);
  (void)run(0.02);
  ASSERT_EQ(sim.pwm_counts(), 300);
  // A corrupted frame (one bit of the payload flipped).
  std::uint8_t f[board::kMaxFrameBytes];
  std::size_t n = board::encode_setpoint(pc_seq++, 700, f);
  f[3] ^= 0x04;
  sim.send(f, n);
  Received r = run(0.03);
  EXPECT_EQ(sim.pwm_counts(), 300);
  // One sample after the frame arrived says a bad frame was dropped; the later ones do not.
  int flagged = 0;
  for (const auto& x : r.samples) flagged += (x.sample.flags & PAMCTL_WIRE_FLAG_RX_ERRORS) != 0;
  EXPECT_EQ(flagged, 1);
  ASSERT_FALSE(r.samples.empty());
  EXPECT_FALSE(r.samples.back().sample.flags & PAMCTL_WIRE_FLAG_RX_ERRORS);
  // A replayed frame (the sequence of the last accepted one) and an older one.
  n = board::encode_setpoint(static_cast<std::uint16_t>(pc_seq - 2), 800, f);
  sim.send(f, n);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 300);
  // Above the full scale.
  setpoint(2000);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 300);
  // Truncated: half a frame, then a delimiter.
  n = board::encode_setpoint(pc_seq++, 900, f);
  std::vector<std::uint8_t> cut(f, f + n / 2);
  cut.push_back(0);
  sim.send(cut);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 300);
  // And a good one still works.
  setpoint(400);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 400);
}

// The PC's sequence numbers on the board (docs/board-protocol.md, "What a receiver drops"): a
// setpoint far ahead (a corrupted sequence number whose CRC still matched) is not acted on and
// the setpoints that follow it in sequence are; a PC that restarts without a CONFIG (a fresh
// count) loses one setpoint, then drives the board again.
TEST_F(FirmwareSim, AFarAheadSetpointIsNotActedOnAndAFreshCountResyncsAfterOne) {
  (void)run(0.05);
  setpoint(300);
  (void)run(0.02);
  ASSERT_EQ(sim.pwm_counts(), 300);
  std::uint8_t f[board::kMaxFrameBytes];
  sim.send(f, board::encode_setpoint(static_cast<std::uint16_t>(pc_seq + 20000), 900, f));
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 300) << "a setpoint 20000 ahead was acted on";
  for (const std::uint16_t counts : {310, 320, 330}) {
    setpoint(counts);
    (void)run(0.02);
    EXPECT_EQ(sim.pwm_counts(), counts) << "an in-sequence setpoint after it was dropped";
  }
  // The PC restarts and counts from 0 without a CONFIG: the first setpoint is behind, the
  // second continues it.
  pc_seq = 0;
  setpoint(500);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 330);
  setpoint(510);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 510) << "not resynchronised after one setpoint";
  setpoint(520);
  (void)run(0.02);
  EXPECT_EQ(sim.pwm_counts(), 520);
}

TEST_F(FirmwareSim, ConfigSetsTheRateAndWatchdogAndIsAnsweredWithHello) {
  (void)run(0.05);
  config(1000, 50);
  const Received r = run(0.2);
  ASSERT_EQ(r.hellos.size(), 1u);
  EXPECT_EQ(r.hellos[0].hello.rate_hz, 1000);
  EXPECT_EQ(r.hellos[0].hello.watchdog_ms, 50);
  ASSERT_GE(r.samples.size(), 150u);
  const auto& last = r.samples.back().sample;
  const auto& before = r.samples[r.samples.size() - 2].sample;
  EXPECT_EQ(last.board_time_us - before.board_time_us, 1000u);
  EXPECT_EQ(decoder.stats().lost, 0u) << "frames lost at 1 kHz on the 500 kBd line";
  // A PC that restarts counts from 0 again: its CONFIG restarts the board's sequence check.
  pc_seq = 0;
  config(100, 250);
  setpoint(123);
  (void)run(0.05);
  EXPECT_EQ(sim.pwm_counts(), 123);
}

}  // namespace
}  // namespace pamctl::test
