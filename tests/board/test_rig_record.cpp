// The calibration of a rig end to end, as a lab does it: the reference firmware in simavr
// behind a pty, wired to the simulated muscle through known transfer curves (pressure sensor
// 0.5-4.5 V for 0-500 kPa, load cell 1 V/N, photo-IC volts, 10-bit ADC on 5 V:
// tests/board/wired_rig.hpp) -> `pamctl rig record` (the real binary) -> the recording plus
// reference columns taken from the simulated rig's truth (a reference gauge, hung weights) ->
// `pamctl rig calibrate` -> the fitted lines match the analytic transfer curves within the ADC
// quantisation (of simavr's ADC, see kLsbV), and the regulator's kPa per count the E/P
// regulator's 0-5 V for 0-500 kPa.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <pamctl/board/board_plant.hpp>
#include <pamctl/board/calibration.hpp>
#include <pamctl/rig_log.hpp>

#include "../tool/tool_runner.hpp"
#include "../transport/child_process.hpp"
#include "board_sim.hpp"
#include "wired_rig.hpp"

namespace pamctl::test {
namespace {

// The ADC of the simulated board: simavr converts millivolts as mV * 1023 / 5000, truncated
// (avr_adc.c), where the ATmega328P's datasheet has 1024 (the reference wiring's 5/1024 scales
// are for a real board). One count is 5/1023 V, and a count c holds the volts
// [c, c + 1) * 5/1023: the best line through the counts goes through the middle of each cell.
constexpr double kLsbV = 5.0 / 1023.0;
constexpr double kCellV = 0.5 * kLsbV;                        // the middle of a count's cell [V]
constexpr double kPressureScale = 125 * kLsbV;                // (V - 0.5) * 125 kPa/V
constexpr double kPressureOffset = 125 * (kCellV - 0.5);      // [kPa]
constexpr double kLoadScale = kLsbV, kLoadOffset = kCellV;    // 1 V per N
constexpr double kFiberScale = kLsbV, kFiberOffset = kCellV;  // the photo-IC's volts
constexpr double kRegulatorKpaPerCount = 500.0 / 1023.0;      // 0-5 V for 0-500 kPa, 10-bit PWM

// Hung weights: 0.5, 1.0, ... 2.5 N, another every 1.3 s of the board's time.
double hung_load_n(double t_s) { return 0.5 + 0.5 * (static_cast<int>(t_s / 1.3) % 5); }

class RigRecord : public ToolTest {};

// The truth of the millisecond whose pin voltages the board sampled at `board_time_us`, with
// the board's clock `lag_ms` off the simulation's (found below).
const Sample* truth_at(const std::vector<Sample>& history, double board_time_us, int lag_ms) {
  const long i = std::lround(board_time_us / 1000.0) + lag_ms;
  if (i < 0 || i >= static_cast<long>(history.size())) return nullptr;
  return &history[static_cast<std::size_t>(i)];
}

// The fitted line stays within half a count (`lsb` is one count in the channel's unit) of the
// analytic one over the counts the recording covers.
void expect_within_one_count(const char* what, double scale, double offset, double a_scale,
                             double a_offset, double lo, double hi, double lsb) {
  for (const double c : {lo, 0.5 * (lo + hi), hi})
    EXPECT_LE(std::abs(scale * c + offset - (a_scale * c + a_offset)), 0.5 * lsb)
        << what << " at " << c << " counts: fitted " << scale << " * c + " << offset
        << ", analytic " << a_scale << " * c + " << a_offset;
}

TEST_F(RigRecord, RecordedOnTheFirmwareAndCalibratedItFitsTheWiredTransferCurves) {
  WiredRig rig;
  rig.keep_history();
  PtyBoard board(PAMCTL_FIRMWARE_ELF, [&rig](BoardSim& b, double dt) {
    rig.set_load(hung_load_n(b.time_s()));
    rig(b, dt);
  });
  const ToolResult rec = run("rig record --driver serial:" + board.device() +
                             " --levels-kpa 0,50,100,150,200,250 --hold-s 2 --out " + p("rec.csv"));
  ASSERT_EQ(rec.code, 0) << rec.out << rec.err;
  std::printf("%s", rec.out.c_str());
  Dataset d = read_rig_log(p("rec.csv"), RigLogReadOptions::requiring(
                                             {"board_time_us", "setpoint_counts", "flags",
                                              "pressure_counts", "fiber_counts", "load_counts"}));
  ASSERT_GE(d.rows(), 6u * 190u) << "100 Hz for 6 x 2 s";
  EXPECT_EQ(d.meta("firmware"), "2.0.0");
  EXPECT_EQ(d.numeric("setpoint_counts").back(), std::round(250.0 / kRegulatorKpaPerCount));

  // The reference instruments: the truth of the sampled millisecond. The board's clock and the
  // simulation's differ by its boot time: take the lag that explains the counts best.
  const std::vector<Sample> history = rig.history();
  const auto& t_us = d.numeric("board_time_us");
  const auto& pc = d.numeric("pressure_counts");
  int best_lag = 0;
  double best_rms = 1e300;
  for (int lag = -3; lag <= 3; ++lag) {
    std::vector<double> x, y;
    for (std::size_t i = 0; i < d.rows(); ++i)
      if (const Sample* s = truth_at(history, t_us[i], lag)) {
        x.push_back(pc[i]);
        y.push_back(s->pressure_kpa);
      }
    const double rms = board::fit_line(x, y).rms;
    if (x.size() == d.rows() && rms < best_rms) best_rms = rms, best_lag = lag;
  }
  std::vector<double> ref_kpa, ref_n, ref_v;
  for (std::size_t i = 0; i < d.rows(); ++i) {
    const Sample* s = truth_at(history, t_us[i], best_lag);
    ASSERT_NE(s, nullptr);
    ref_kpa.push_back(s->pressure_kpa);
    ref_n.push_back(s->load_n);
    ref_v.push_back(s->fiber);
  }
  d.set_numeric("ref_kpa", ref_kpa);
  d.set_numeric("ref_n", ref_n);
  d.set_numeric("ref_v", ref_v);
  write_rig_log(p("rec_ref.csv"), d);

  const ToolResult cal = run("rig calibrate " + p("rec_ref.csv") +
                             " --known pressure_kpa=ref_kpa --known load_n=ref_n "
                             "--known fiber=ref_v --fit-regulator --settle-s 1.5 --out " +
                             p("rig.json"));
  ASSERT_EQ(cal.code, 0) << cal.err;
  std::printf("lag %d ms\n%s", best_lag, cal.out.c_str());
  const board::RigConfig c = board::load_rig_config(p("rig.json"));
  const auto range = [&](const char* column) {
    const auto& v = d.numeric(column);
    return std::make_pair(*std::min_element(v.begin(), v.end()),
                          *std::max_element(v.begin(), v.end()));
  };
  const auto [p_lo, p_hi] = range("pressure_counts");
  const auto [l_lo, l_hi] = range("load_counts");
  const auto [f_lo, f_hi] = range("fiber_counts");
  EXPECT_GE(p_hi - p_lo, 300) << "the staircase spans 0 ... 250 kPa";
  EXPECT_GE(l_hi - l_lo, 400) << "the weights span 0.5 ... 2.5 N";
  expect_within_one_count("pressure", c.pressure_kpa.scale, c.pressure_kpa.offset, kPressureScale,
                          kPressureOffset, p_lo, p_hi, kPressureScale);
  expect_within_one_count("load", c.load_n.scale, c.load_n.offset, kLoadScale, kLoadOffset, l_lo,
                          l_hi, kLoadScale);
  expect_within_one_count("fiber", c.fiber.scale, c.fiber.offset, kFiberScale, kFiberOffset, f_lo,
                          f_hi, kFiberScale);
  EXPECT_NEAR(c.pressure_kpa.scale, kPressureScale, 0.001 * kPressureScale);
  EXPECT_NEAR(c.load_n.scale, kLoadScale, 0.001 * kLoadScale);
  // The regulator's pressure settles with a 0.3 s lag (SimulatorParams): 1.5 s into each
  // 2 s step it is within 0.5 % of the command.
  EXPECT_NEAR(c.regulator_kpa_per_count, kRegulatorKpaPerCount, 0.005 * kRegulatorKpaPerCount);
}

// Constant sensor voltages: the faults, not the physics, are under test.
void still_rig(BoardSim& b, double) {
  b.set_adc_mv(0, 1500);
  b.set_adc_mv(1, 1800);
  b.set_adc_mv(2, 1500);
}

TEST_F(RigRecord, ABoardFaultDuringTheRecordingIsRefusedAndNothingIsWritten) {
  using namespace std::chrono_literals;
  PtyBoard board(PAMCTL_FIRMWARE_ELF, still_rig);
  ChildProcess rec({PAMCTL_TOOL_PATH, "rig", "record", "--driver", "serial:" + board.device(),
                    "--levels-kpa", "0,50,100", "--hold-s", "3", "--out", p("rec.csv")});
  ASSERT_TRUE(rec.wait_line("rig record: 3 levels", 20s)) << rec.output();
  std::this_thread::sleep_for(1s);
  board.set_unplugged(true);  // the cable pulled mid-recording
  EXPECT_EQ(rec.wait_exit(20s), 2) << rec.output();
  const std::string out = rec.output();
  EXPECT_NE(out.find("pamctl: rig record: " + board.device() +
                     ": the board faulted during the recording at "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("no sample from the board (silent or unplugged); nothing was recorded"),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(p("rec.csv")));
}

TEST_F(RigRecord, SigintVentsAndWritesNothing) {
  using namespace std::chrono_literals;
  PtyBoard board(PAMCTL_FIRMWARE_ELF, still_rig);
  write_text(p("old.csv"), "an earlier recording\n");
  ChildProcess rec({PAMCTL_TOOL_PATH, "rig", "record", "--driver", "serial:" + board.device(),
                    "--levels-kpa", "100,200", "--hold-s", "5", "--force", "--out", p("old.csv")});
  ASSERT_TRUE(rec.wait_line("rig record: 2 levels", 20s)) << rec.output();
  std::this_thread::sleep_for(1s);
  std::uint16_t pwm = 0;
  board.with_board([&](BoardSim& b) { pwm = b.pwm_counts(); });
  EXPECT_GT(pwm, 150) << "the first level is not applied";
  rec.signal(SIGINT);
  EXPECT_EQ(rec.wait_exit(10s), 128 + SIGINT) << rec.output();
  EXPECT_NE(rec.output().find("rig record: stopped by SIGINT after"), std::string::npos)
      << rec.output();
  board.with_board([&](BoardSim& b) { pwm = b.pwm_counts(); });
  EXPECT_EQ(pwm, 0) << "not vented when stopped";
  EXPECT_EQ(slurp(p("old.csv")), "an earlier recording\n");
}

}  // namespace
}  // namespace pamctl::test
