// Closed-loop integration tests on the rig simulator (short runs: <= 60 s of plant time).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/error.hpp>
#include <pamctl/loop/closed_loop.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/simulator.hpp>

namespace pamctl {
namespace {

// An estimator that passes the truth through but fails between two times.
class FlakyEstimator final : public Estimator {
 public:
  FlakyEstimator(double fail_from_s, double fail_to_s) : from_(fail_from_s), to_(fail_to_s) {}
  Estimate update(const Sample& s) noexcept override {
    t_ += 0.1;
    if (t_ > from_ && t_ < to_) return {kNotMeasured, Status::kInvalidInput};
    return truth_.update(s);
  }
  void reset() noexcept override {
    truth_.reset();
    t_ = -0.1 * 51;  // the pre-roll (5 s + first sample) comes first
  }
  std::string_view kind() const noexcept override { return "flaky"; }
  std::size_t lookback() const noexcept override { return 1; }
  std::vector<double> predict(const Dataset& d) const override { return truth_.predict(d); }
  void save(const std::string&) const override {}

 private:
  TruthEstimator truth_;
  double from_, to_, t_ = 0.0;
};

LoopSummary run_pid(const char* reference, double load_n, double duration_s,
                    ClosedLoop** keep = nullptr) {
  static RigSimulator sim(SimulatorParams::paper(), 1);
  static TruthEstimator truth;
  static PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  static std::unique_ptr<ReferenceSource> ref;
  static std::unique_ptr<ClosedLoop> loop;
  ref = make_reference(reference);
  ClosedLoopSettings cs;
  cs.duration_s = duration_s;
  loop = std::make_unique<ClosedLoop>(sim, truth, pid, *ref, cs);
  const LoopSummary s = loop->run(1, LoadProfile(load_n));
  if (keep) *keep = loop.get();
  return s;
}

// 30 s of the triangle at 1.7 N on the rig simulator with the truth in the loop, closed by
// `controller`, run seed `seed`, loop at `rate_hz`.
LoopSummary triangle_run(Controller& controller, std::uint64_t seed, double rate_hz = 10.0) {
  RigSimulator sim(SimulatorParams::paper(), 1);
  TruthEstimator truth;
  const std::unique_ptr<ReferenceSource> ref = make_reference("triangle");
  ClosedLoopSettings cs;
  cs.duration_s = 30.0;
  cs.rate_hz = rate_hz;
  ClosedLoop loop(sim, truth, controller, *ref, cs);
  return loop.run(seed, LoadProfile(1.7));
}

// `model` with its hysteresis term removed.
PlantModel without_hysteresis(PlantModel model) {
  model.hysteresis_play_mm.clear();
  model.hysteresis_weights.clear();
  return model;
}

TEST(ClosedLoop, PidTracksATriangleOnTheSimulator) {
  ClosedLoop* loop = nullptr;
  const LoopSummary s = run_pid("triangle", 1.7, 40.0, &loop);
  EXPECT_EQ(s.ticks, 400u);
  EXPECT_LT(s.tracking_rmse_mm, 0.8);
  EXPECT_NEAR(s.estimation_rmse_mm, 0.0, 1e-12);  // truth estimator
  EXPECT_LT(s.max_error_mm, 3.0);
  EXPECT_TRUE(s.steps.empty());
  // The log holds every tick with the listed columns; the time axis is uniform.
  const auto& log = loop->log();
  ASSERT_EQ(log.size(), 400u);
  EXPECT_NEAR(log[399].time_s, 39.9, 1e-9);
  const Dataset d = loop->log_dataset();
  for (const char* c : {"time_s", "reference_mm", "length_mm", "length_est_mm", "command_kpa",
                        "pressure_kpa", "fiber", "load_n", "solve_ms"})
    EXPECT_TRUE(d.has_numeric(c)) << c;
  EXPECT_TRUE(d.has_text("status"));
  const std::string path = ::testing::TempDir() + "loop_log.csv";
  write_rig_log(path, d);
  RigLogReadOptions ro;
  ro.required = {"reference_mm", "length_mm", "command_kpa"};
  EXPECT_EQ(read_rig_log(path, ro).rows(), 400u);
}

// The log's command_kpa is the command each row's sample was reached under (docs/rig-log.md,
// "Command timing"): a fresh simulator stepped with the logged commands, one row at a time,
// gives the logged samples bit for bit, and each tick's own decision is the next row's command.
TEST(ClosedLoop, LoggedCommandIsTheOneEachSampleWasReachedUnder) {
  RigSimulator sim(SimulatorParams::paper(), 1);
  TruthEstimator truth;
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  const auto ref = make_reference("step");
  ClosedLoopSettings cs;
  cs.duration_s = 20.0;
  cs.preroll_s = 0.0;  // the run starts at the plant's reset: nothing unlogged to replay
  cs.preroll_command_kpa = 40.0;
  ClosedLoop loop(sim, truth, pid, *ref, cs);
  (void)loop.run(5, LoadProfile(1.4));
  const Dataset d = loop.log_dataset();
  EXPECT_EQ(d.meta("command_timing"), "ending");
  const auto& u = d.numeric("command_kpa");
  const auto& p = d.numeric("pressure_kpa");
  const auto& l = d.numeric("length_mm");
  ASSERT_EQ(d.rows(), 200u);
  EXPECT_EQ(u[0], 40.0);  // the first sample was reached under the pre-roll's command
  RigSimulator replay(SimulatorParams::paper(), 1);
  replay.set_load_profile(LoadProfile(1.4));
  replay.reset(5);
  double moved_kpa = 0.0;
  for (std::size_t k = 0; k < d.rows(); ++k) {
    const Sample s = replay.step(u[k], 0.1);
    ASSERT_EQ(s.pressure_kpa, p[k]) << k;
    ASSERT_EQ(s.length_mm, l[k]) << k;
    if (k > 0) {
      ASSERT_EQ(u[k], loop.log()[k - 1].command_kpa) << k;
      moved_kpa = std::max(moved_kpa, std::abs(u[k] - u[k - 1]));
    }
  }
  EXPECT_GT(moved_kpa, 10.0);  // the commands move: a row's shift would show
}

TEST(ClosedLoop, StepMetricsAreMeasuredPerStep) {
  const LoopSummary s = run_pid("step", 2.1, 30.0);
  ASSERT_EQ(s.steps.size(), 4u);  // jumps at 6, 12, 18, 24 s
  EXPECT_NEAR(s.steps[0].time_s, 6.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.steps[0].from_mm, 99.0);
  int settled = 0;
  for (const StepMetrics& m : s.steps) {
    EXPECT_GE(m.overshoot_mm, 0.0);
    // NaN = not inside the 2 % band by the next step; otherwise within the 6 s dwell.
    if (std::isfinite(m.settling_s)) {
      ++settled;
      EXPECT_GT(m.settling_s, 0.0);
      EXPECT_LE(m.settling_s, 6.0);
    }
  }
  EXPECT_GE(settled, 2);
}

TEST(ClosedLoop, SaturationTimeCountsTheCommandAtItsLimits) {
  // Steps down to 70 mm, which 300 kPa cannot reach (about 83 mm): the PID sits at its upper
  // limit there. The controller itself keeps the request inside 0-300 kPa, so the safety
  // layer never clamps; the saturation time must still count those ticks.
  RigSimulator sim(SimulatorParams::paper(), 1);
  TruthEstimator truth;
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  ReferenceSettings rs;
  rs.min_mm = 70.0;
  rs.max_mm = 99.0;
  StepReference ref(rs);
  ClosedLoopSettings cs;
  cs.duration_s = 30.0;
  ClosedLoop loop(sim, truth, pid, ref, cs);
  const LoopSummary s = loop.run(1, LoadProfile(1.7));
  int at_limit = 0;
  int clamped = 0;
  for (const TickRecord& r : loop.log()) {
    const bool at = r.command_kpa >= cs.safety.max_kpa - 1e-3 || r.command_kpa <= 1e-3;
    at_limit += at ? 1 : 0;
    EXPECT_EQ(r.saturated, at) << "t = " << r.time_s << " s, command " << r.command_kpa;
    clamped += r.command_kpa > cs.safety.max_kpa ? 1 : 0;
  }
  EXPECT_EQ(clamped, 0);
  EXPECT_GE(at_limit, 30);  // most of the 6 s at 70 mm, at least
  EXPECT_NEAR(s.saturation_s, 0.1 * at_limit, 1e-9);
}

TEST(ClosedLoop, SummaryMetricsOnAHandMadeLog) {
  std::vector<TickRecord> log;
  for (int k = 0; k < 40; ++k) {
    TickRecord r;
    r.time_s = 0.1 * k;
    r.reference_mm = k < 10 ? 90.0 : 95.0;
    // Before the step: 1 mm below; after: a ramp to 96 (1 mm overshoot) and back to 95.
    r.length_mm =
        k < 10 ? 89.0 : (k < 15 ? 90.0 + (k - 9) : (k < 20 ? 95.0 + 0.2 * (20 - k) : 95.0));
    r.length_est_mm = r.length_mm + 0.5;
    r.solve_ms = k % 2 == 0 ? k + 1 : 0.0;  // odd ticks held, as by a multi-rate MPC
    r.saturated = k < 4;
    log.push_back(r);
  }
  const LoopSummary s = summarize(log, {1.0});
  EXPECT_NEAR(s.estimation_rmse_mm, 0.5, 1e-12);
  EXPECT_NEAR(s.saturation_s, 0.4, 1e-12);
  EXPECT_NEAR(s.solve_ms_median, 20.0, 1e-12);  // over the ticks that solved: 1, 3, ..., 39
  EXPECT_NEAR(s.solve_ms_max, 39.0, 1e-12);
  ASSERT_EQ(s.steps.size(), 1u);
  EXPECT_NEAR(s.steps[0].overshoot_mm, 1.0, 1e-9);  // k = 15: 95 + 0.2 * 5 = 96
  // 2 % band of a 5 mm step = 0.1 mm: the last tick outside is k = 19 (95.2), settled from 2.0 s.
  EXPECT_NEAR(s.steps[0].settling_s, 1.0, 1e-9);
  EXPECT_NEAR(s.max_error_mm, 4.0, 1e-12);  // k = 10: 91 vs 95
  // The estimate reads 0.5 mm long: it peaks at 96.5 (1.5 mm over) and never enters the band.
  EXPECT_NEAR(s.steps[0].estimate_overshoot_mm, 1.5, 1e-9);
  EXPECT_TRUE(std::isnan(s.steps[0].estimate_settling_s));
  EXPECT_TRUE(std::isnan(s.max_estimate_settling_s));
  // An estimate 0.05 mm long (inside the 0.1 mm band from k = 20 on) settles with the truth.
  for (TickRecord& r : log) r.length_est_mm = r.length_mm + 0.05;
  const LoopSummary close = summarize(log, {1.0});
  EXPECT_NEAR(close.steps[0].estimate_overshoot_mm, 1.05, 1e-9);
  EXPECT_NEAR(close.steps[0].estimate_settling_s, 1.0, 1e-9);
  EXPECT_NEAR(close.max_estimate_settling_s, 1.0, 1e-9);
  // A log without the true length (a rig without the laser): the estimate's metrics remain.
  for (TickRecord& r : log) r.length_mm = kNotMeasured;
  const LoopSummary blind = summarize(log, {1.0});
  EXPECT_TRUE(std::isnan(blind.steps[0].settling_s));
  EXPECT_NEAR(blind.steps[0].estimate_settling_s, 1.0, 1e-9);
}

// A plateau change written as a steep ramp is measured as a step to the plateau: the step's
// size is the change over the whole ramp, not the first tick's part of it.
TEST(ClosedLoop, SummaryMeasuresASteepRampToItsPlateau) {
  std::vector<TickRecord> log;
  for (int k = 0; k < 40; ++k) {
    TickRecord r;
    r.time_s = 0.1 * k;
    r.reference_mm = k < 10 ? 90.0 : (k < 13 ? 90.0 + 5.0 * (k - 9) / 4.0 : 95.0);
    r.length_mm = k < 20 ? 90.0 : 95.0;
    r.length_est_mm = r.length_mm;
    log.push_back(r);
  }
  const LoopSummary s = summarize(log, {1.0});
  ASSERT_EQ(s.steps.size(), 1u);
  EXPECT_DOUBLE_EQ(s.steps[0].from_mm, 90.0);
  EXPECT_DOUBLE_EQ(s.steps[0].to_mm, 95.0);
  EXPECT_NEAR(s.steps[0].settling_s, 1.0, 1e-9);  // inside the band from k = 20 (2.0 s) on
}

// The same plateau change written as a jump and as a 0.2 s ramp (25 mm/s): both are one step
// of the run's metrics, from and to the same levels.
TEST(ClosedLoop, ACsvReferenceWithShortRampsHasStepMetrics) {
  const auto run = [](std::vector<std::pair<double, double>> pts) {
    RigSimulator sim(SimulatorParams::paper(), 1);
    TruthEstimator truth;
    PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
    const CsvReference ref(std::move(pts), "plateaus");
    ClosedLoopSettings cs;
    cs.duration_s = 20.0;
    ClosedLoop loop(sim, truth, pid, ref, cs);
    return loop.run(1, LoadProfile(1.7));
  };
  const LoopSummary jump = run({{0.0, 95.0}, {10.0, 95.0}, {10.0, 90.0}, {20.0, 90.0}});
  const LoopSummary ramp = run({{0.0, 95.0}, {10.0, 95.0}, {10.2, 90.0}, {20.0, 90.0}});
  ASSERT_EQ(jump.steps.size(), 1u);
  ASSERT_EQ(ramp.steps.size(), 1u);
  EXPECT_DOUBLE_EQ(ramp.steps[0].time_s, 10.0);
  EXPECT_DOUBLE_EQ(ramp.steps[0].from_mm, 95.0);
  EXPECT_DOUBLE_EQ(ramp.steps[0].to_mm, 90.0);
  EXPECT_DOUBLE_EQ(jump.steps[0].to_mm, 90.0);
  ASSERT_TRUE(std::isfinite(jump.steps[0].settling_s));
  ASSERT_TRUE(std::isfinite(ramp.steps[0].settling_s));
  // The ramp's 0.2 s cannot shorten the settling much, nor lengthen it by more than itself.
  EXPECT_GT(ramp.steps[0].settling_s, jump.steps[0].settling_s - 1.0);
  EXPECT_LT(ramp.steps[0].settling_s, jump.steps[0].settling_s + 1.0);
}

TEST(ClosedLoop, LostEstimateHoldsThenVentsThenRecovers) {
  RigSimulator sim(SimulatorParams::paper(), 2);
  FlakyEstimator flaky(10.0, 13.0);
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  TriangleReference ref;
  ClosedLoopSettings cs;
  cs.duration_s = 25.0;
  cs.safety.hold_s = 1.0;
  ClosedLoop loop(sim, flaky, pid, ref, cs);
  const LoopSummary s = loop.run(2, LoadProfile(1.7));
  const auto& log = loop.log();
  EXPECT_EQ(log[105].status, Status::kHolding);
  EXPECT_DOUBLE_EQ(log[105].command_kpa, log[100].command_kpa);
  EXPECT_EQ(log[120].status, Status::kVented);
  EXPECT_DOUBLE_EQ(log[120].command_kpa, 0.0);
  EXPECT_GT(s.safety_ticks, 25u);
  // Recovered: the last 5 s track again.
  double worst = 0.0;
  for (std::size_t k = 200; k < log.size(); ++k)
    worst = std::max(worst, std::abs(log[k].length_mm - log[k].reference_mm));
  EXPECT_LT(worst, 2.0);
}

TEST(ClosedLoop, SettingsValidate) {
  ClosedLoopSettings s;
  s.rate_hz = 5000.0;
  EXPECT_THROW(s.validate(), ConfigError);
  s = ClosedLoopSettings{};
  s.settle_fraction = 0.0;
  EXPECT_THROW(s.validate(), ConfigError);
}

}  // namespace
}  // namespace pamctl

namespace pamctl {
namespace {

// Steps with the true length fed back: the two-degree-of-freedom PID (feedforward through the
// model, feedback on the model's expected response) reaches each new length without the
// multi-millimetre overshoot of a PID that integrates y - r through the step.
TEST(ClosedLoop, PidStepsSettleWithSmallOvershoot) {
  for (double load : {1.2, 2.6}) {
    const LoopSummary s = run_pid("step", load, 30.0);
    ASSERT_EQ(s.steps.size(), 4u);
    int settled = 0;
    for (const StepMetrics& m : s.steps) {
      EXPECT_LT(m.overshoot_mm, 1.0) << load << " N, step at " << m.time_s << " s";
      if (std::isfinite(m.settling_s)) ++settled;
    }
    // The step to 85 mm at 2.6 N ends next to the 300 kPa limit, where only the creep moves
    // the muscle: it may miss the 2 % band within the 6 s dwell.
    EXPECT_GE(settled, 3) << load << " N";
    EXPECT_LT(s.tracking_rmse_mm, 1.2) << load;  // the jumps themselves dominate
  }
}

// The preset inverts 85 % of the model's creep (PidGains::creep_compensation): steps ramped at
// 10 mm/s then stay within 0.5 mm of overshoot, where inverting the creep in full carries the
// muscle past each contraction by more (and the braid friction holds it there).
TEST(ClosedLoop, PidPresetRampedStepsOvershootLessThanFullCreepInversion) {
  RigSimulator sim(SimulatorParams::paper(), 1);
  TruthEstimator truth;
  auto run = [&](double creep_compensation) {
    const std::unique_ptr<ReferenceSource> ref = make_reference("step");
    ClosedLoopSettings cs;
    cs.duration_s = 30.0;
    PidGains g = PidGains::simulated_rig();
    g.reference_rate_mm_per_s = 10.0;
    g.creep_compensation = creep_compensation;
    PidController pid(g, PlantModel::simulated_rig());
    ClosedLoop loop(sim, truth, pid, *ref, cs);
    return loop.run(1, LoadProfile(1.7));
  };
  const LoopSummary preset = run(PidGains::simulated_rig().creep_compensation);
  const LoopSummary full = run(1.0);
  ASSERT_EQ(preset.steps.size(), 4u);
  EXPECT_LT(preset.max_overshoot_mm, 0.5);
  EXPECT_LT(preset.max_overshoot_mm, full.max_overshoot_mm - 0.1)
      << "preset " << preset.max_overshoot_mm << " mm, full " << full.max_overshoot_mm << " mm";
}

// MPC and PID on the same run (truth estimator, same seed, load and reference): the MPC's
// preview and creep-aware prediction track the triangle clearly better.
TEST(ClosedLoop, MpcTracksBetterThanPidOnTheSameRun) {
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  const LoopSummary sp = triangle_run(pid, 2);
  MpcSettings ms = MpcSettings::simulated_rig();
  ms.deadline_ms = 10000.0;  // deterministic on a loaded machine
  MpcController mpc(PlantModel::simulated_rig(), ms);
  const LoopSummary sm = triangle_run(mpc, 2);
  EXPECT_LT(sp.tracking_rmse_mm, 0.5);
  EXPECT_LT(sm.tracking_rmse_mm, 0.8 * sp.tracking_rmse_mm)
      << "MPC " << sm.tracking_rmse_mm << " mm, PID " << sp.tracking_rmse_mm << " mm";
  EXPECT_EQ(sm.fallback_ticks, 0u);
}

// The step reference jumps at 6, 12, ..., 30 s, so a 30 s run ends just before a jump. The
// preview holds the last value of the run past its end: neither controller moves towards the
// jump it never reaches (both used to vent in the last 0.3 s, the PID's feedforward and the
// MPC's plan heading for the next, longer level).
TEST(ClosedLoop, AJumpAfterTheEndOfTheRunIsNotPreviewed) {
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  MpcSettings ms = MpcSettings::simulated_rig();
  ms.deadline_ms = 10000.0;  // deterministic on a loaded machine
  MpcController mpc(PlantModel::simulated_rig(), ms);
  for (Controller* controller : {static_cast<Controller*>(&pid), static_cast<Controller*>(&mpc)}) {
    RigSimulator sim(SimulatorParams::paper(), 1);
    TruthEstimator truth;
    const std::unique_ptr<ReferenceSource> ref = make_reference("step");
    ASSERT_TRUE(ref->jumps_between(29.95, 30.05));
    ClosedLoopSettings cs;
    cs.duration_s = 30.0;
    ClosedLoop loop(sim, truth, *controller, *ref, cs);
    (void)loop.run(1, LoadProfile(1.7));
    const auto& log = loop.log();
    ASSERT_EQ(log.size(), 300u);
    const std::size_t first = log.size() - 6;  // 29.4 s: the last 0.5 s follows it
    for (std::size_t k = first + 1; k < log.size(); ++k) {
      EXPECT_NE(log[k].status, Status::kVented) << controller->kind() << " at " << log[k].time_s;
      EXPECT_GT(log[k].command_kpa, log[first].command_kpa - 2.0)
          << controller->kind() << " at " << log[k].time_s << " s: " << log[k].command_kpa
          << " kPa after " << log[first].command_kpa << " kPa at " << log[first].time_s << " s";
    }
  }
}

// A 100 Hz loop (estimator, safety layer, log at 100 Hz) around the MPC on its 0.1 s grid,
// one solve per grid step and the preview at the loop's period over the whole 2 s horizon (200
// ticks: the loop asks the controller, whatever ClosedLoopSettings::preview_ticks says),
// tracks the triangle as the 10 Hz loop does. (The same N = 20 on a 0.01 s grid sees only
// 0.2 s ahead, less than the regulator's dead time and lags: 0.31 mm against 0.09 mm at
// 1.9 N, `pamctl track --rate-hz 100 --mpc-dt-s 0.01`.)
TEST(ClosedLoop, MpcOnItsGridInAFasterLoopTracksAsAtTheGridRate) {
  MpcSettings ms = MpcSettings::simulated_rig();
  ms.deadline_ms = 10000.0;  // deterministic on a loaded machine
  MpcController mpc(PlantModel::simulated_rig(), ms);
  const LoopSummary slow = triangle_run(mpc, 2);
  const LoopSummary fast = triangle_run(mpc, 2, 100.0);
  EXPECT_EQ(fast.ticks, 3000u);
  EXPECT_EQ(MpcController(PlantModel::simulated_rig()).preview_ticks(0.01), 200u);
  // The PID preset looks 0.35 s ahead: 36 entries at 100 Hz, more than the default 20.
  EXPECT_EQ(
      PidController(PidGains::simulated_rig(), PlantModel::simulated_rig()).preview_ticks(0.01),
      37u);
  EXPECT_EQ(fast.fallback_ticks, 0u);
  EXPECT_LT(slow.tracking_rmse_mm, 0.2);
  EXPECT_LT(fast.tracking_rmse_mm, 1.25 * slow.tracking_rmse_mm)
      << "100 Hz " << fast.tracking_rmse_mm << " mm, 10 Hz " << slow.tracking_rmse_mm << " mm";
  EXPECT_GT(fast.solve_ms_median, 0.0);  // over the ticks that solved, not the held ones
}

// The MPC at the loop rate: a 100 Hz loop solving every tick on a 10 ms grid, with the 2 s
// horizon of the 10 Hz preset (N = 200) in ten blocked moves and the preset's weights (the
// move weight per unit of command rate, as on any grid), tracks the triangle as well as the
// 10 Hz MPC, to 2 % (the same grid with N = 20 sees 0.2 s ahead: 0.31 mm against 0.09 mm).
TEST(ClosedLoop, MpcAtTheLoopRateWithALongBlockedHorizonTracksAsTheTenHertzMpc) {
  MpcSettings slow_settings = MpcSettings::simulated_rig();
  slow_settings.deadline_ms = 10000.0;  // deterministic on a loaded machine
  MpcSettings fast_settings = slow_settings;
  fast_settings.dt_s = 0.01;
  fast_settings.horizon = 200;
  fast_settings.move_blocks = 10;
  MpcController slow_mpc(PlantModel::simulated_rig(), slow_settings);
  MpcController fast_mpc(PlantModel::simulated_rig(), fast_settings);
  const LoopSummary slow = triangle_run(slow_mpc, 2);
  const LoopSummary fast = triangle_run(fast_mpc, 2, 100.0);
  EXPECT_EQ(fast.ticks, 3000u);
  EXPECT_EQ(fast.fallback_ticks, 0u);
  EXPECT_LT(slow.tracking_rmse_mm, 0.2);
  EXPECT_LE(fast.tracking_rmse_mm, 1.02 * slow.tracking_rmse_mm)
      << "100 Hz " << fast.tracking_rmse_mm << " mm, 10 Hz " << slow.tracking_rmse_mm << " mm";
}

// The condensed program (the default) and the full one have the same minimisers: the same
// closed loop, tick for tick, to the solver's tolerance.
TEST(ClosedLoop, CondensedAndFullMpcProgramsTrackAlike) {
  MpcSettings condensed = MpcSettings::simulated_rig();
  condensed.deadline_ms = 10000.0;
  MpcSettings full = condensed;
  full.condensed = false;
  MpcController a(PlantModel::simulated_rig(), condensed);
  MpcController b(PlantModel::simulated_rig(), full);
  const LoopSummary sa = triangle_run(a, 3);
  const LoopSummary sb = triangle_run(b, 3);
  EXPECT_NEAR(sa.tracking_rmse_mm, sb.tracking_rmse_mm, 0.01 * sb.tracking_rmse_mm);
  EXPECT_EQ(sa.fallback_ticks, 0u);
  EXPECT_EQ(sb.fallback_ticks, 0u);
}

// The PID preset at 100 Hz: its feedforward looks 0.35 s ahead, 36 ticks, and the loop hands
// it that much preview (the default 20 would hold the reference after 0.2 s and lag every
// reversal); it tracks the triangle at least as well as at 10 Hz.
TEST(ClosedLoop, PidPresetInAFasterLoopSeesItsWholeLookAhead) {
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  const LoopSummary slow = triangle_run(pid, 2);
  const LoopSummary fast = triangle_run(pid, 2, 100.0);
  EXPECT_LT(fast.tracking_rmse_mm, 1.05 * slow.tracking_rmse_mm)
      << "100 Hz " << fast.tracking_rmse_mm << " mm, 10 Hz " << slow.tracking_rmse_mm << " mm";
}

// The MPC's reference rate limit: venting or filling flat out into a step drives the length
// past the new level (the prediction model has no braid hysteresis); tracking a 10 mm/s ramp
// instead keeps the overshoot small. A triangle's slope (1.4 mm/s) is below the limit, so it
// passes unchanged and the run is the same as without the limit.
TEST(ClosedLoop, MpcReferenceRateLimitTamesStepsAndLeavesSlowReferencesAlone) {
  RigSimulator sim(SimulatorParams::paper(), 1);
  TruthEstimator truth;
  auto run = [&](const char* reference, double rate_mm_per_s, double duration_s) {
    const std::unique_ptr<ReferenceSource> ref = make_reference(reference);
    ClosedLoopSettings cs;
    cs.duration_s = duration_s;
    MpcSettings ms = MpcSettings::simulated_rig();
    ms.deadline_ms = 10000.0;  // deterministic on a loaded machine
    ms.reference_rate_mm_per_s = rate_mm_per_s;
    MpcController mpc(PlantModel::simulated_rig(), ms);
    ClosedLoop loop(sim, truth, mpc, *ref, cs);
    return loop.run(1, LoadProfile(1.7));
  };
  const double inf = std::numeric_limits<double>::infinity();
  const LoopSummary steps = run("step", inf, 30.0);
  const LoopSummary ramps = run("step", 10.0, 30.0);
  ASSERT_EQ(ramps.steps.size(), 4u);
  EXPECT_LT(ramps.max_overshoot_mm, 0.5);
  EXPECT_LT(ramps.max_overshoot_mm, steps.max_overshoot_mm);
  EXPECT_DOUBLE_EQ(run("triangle", 10.0, 20.0).tracking_rmse_mm,
                   run("triangle", inf, 20.0).tracking_rmse_mm);
  MpcSettings bad;
  bad.reference_rate_mm_per_s = 0.0;
  EXPECT_THROW(bad.validate(), ConfigError);
}

// The prediction model's hysteresis term: the same MPC with the term removed tracks the
// triangle worse on the simulator (its braid friction holds the length at each reversal, which
// the term predicts and the hysteresis-free model leaves to the disturbance estimate).
TEST(ClosedLoop, MpcWithTheHysteresisTermTracksCloser) {
  MpcSettings ms = MpcSettings::simulated_rig();
  ms.deadline_ms = 10000.0;  // deterministic on a loaded machine
  ASSERT_FALSE(PlantModel::simulated_rig().hysteresis_play_mm.empty());
  MpcController with_term(PlantModel::simulated_rig(), ms);
  MpcController no_term(without_hysteresis(PlantModel::simulated_rig()), ms);
  const LoopSummary sa = triangle_run(with_term, 1);
  const LoopSummary sb = triangle_run(no_term, 1);
  EXPECT_LT(sa.tracking_rmse_mm, 0.85 * sb.tracking_rmse_mm)
      << "with " << sa.tracking_rmse_mm << " mm, without " << sb.tracking_rmse_mm << " mm";
  EXPECT_EQ(sa.fallback_ticks, 0u);
}

// A per-tick budget below a cold solve (iterations here, so the test does not depend on the
// machine's speed; a deadline behaves the same): the first solves run out of budget, the
// loop holds and may vent, but the MPC continues its solve over the next ticks unreset and
// then tracks. (Before, the safety wrapper reset it every tick once it vented, every solve
// restarted cold, and the run vented to the end.)
TEST(ClosedLoop, MpcWithABudgetBelowAColdSolveStillTakesOver) {
  MpcSettings ms = MpcSettings::simulated_rig();
  ms.deadline_ms = 10000.0;
  ms.max_iter = 4;
  MpcController mpc(PlantModel::simulated_rig(), ms);
  const LoopSummary s = triangle_run(mpc, 2);
  EXPECT_GT(s.fallback_ticks, 0u);  // the budget did bite
  EXPECT_LT(s.safety_ticks, s.ticks / 10) << s.safety_ticks << " of " << s.ticks;
  EXPECT_LT(s.tracking_rmse_mm, 0.5);
}

}  // namespace
}  // namespace pamctl

namespace pamctl {
namespace {

// On a model-exact plant the two-degree-of-freedom PID's feedforward (creep inversion, lead
// from the preview) does most of each step: the feedback has little to correct, so there is
// little overshoot and no slow creep tail; the same gains without the reference model
// integrate y - r through every step and overshoot.
TEST(ClosedLoop, TwoDofPidStepsCleanlyOnAModelExactPlant) {
  // The PID's reference model has no hysteresis term, so the exact plant is the model without
  // it.
  const PlantModel exact = without_hysteresis(PlantModel::simulated_rig());
  ModelPlant plant(exact);
  TruthEstimator truth;
  const std::unique_ptr<ReferenceSource> ref = make_reference("step");
  ClosedLoopSettings cs;
  cs.duration_s = 30.0;
  PidController two_dof(PidGains::simulated_rig(), exact);
  ClosedLoop loop(plant, truth, two_dof, *ref, cs);
  const LoopSummary s = loop.run(1, LoadProfile(1.7));
  ASSERT_EQ(s.steps.size(), 4u);
  for (const StepMetrics& m : s.steps) {
    EXPECT_LT(m.overshoot_mm, 0.6) << "step at " << m.time_s << " s";
    // Within the 6 s dwell; the step to 85 mm (18 s) saturates the feedforward at 300 kPa and
    // the creep then sets the pace, and the model discretisation (l_ss at the end of each
    // tick) leaves the feedback a little to do, so not all settle within 3 s.
    EXPECT_TRUE(std::isfinite(m.settling_s)) << "step at " << m.time_s << " s";
  }
  PidGains g = PidGains::simulated_rig();
  g.reference_model = false;
  g.feedforward_lead_s = 0.0;
  PidController one_dof(g, exact);
  ClosedLoop loop1(plant, truth, one_dof, *ref, cs);
  const LoopSummary s1 = loop1.run(1, LoadProfile(1.7));
  EXPECT_GT(s1.max_overshoot_mm, 2.0 * s.max_overshoot_mm + 0.2);
}

}  // namespace
}  // namespace pamctl
