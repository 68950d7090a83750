// Faults at run time (docs/errors.md, "Faults at run time"): bad sensor values in the stream
// reach a real estimator (the paper's linear fit, trained here on the simulator) inside the
// closed loop; the estimator reports them, the loop follows the safe-command policy (hold the
// last command, then vent to 0 kPa), the log records every such tick, and the loop recovers
// when the sensors do. A failing controller (MPC out of iterations) falls back and is logged.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

namespace pamctl {
namespace {

enum class Fault { kNan, kInf, kBoth, kOutOfRange, kFrozen };

// A pressure no healthy sensor of the rig reads (its regulator stops at 300 kPa).
constexpr double kImplausibleKpa = 2000.0;

// The simulated rig with a sensor fault between two plant times.
class FaultyRig final : public Plant {
 public:
  FaultyRig(Fault fault, double from_s, double to_s)
      : sim_(SimulatorParams::paper(), 1), fault_(fault), from_(from_s), to_(to_s) {}
  void reset(std::uint64_t seed) override { sim_.reset(seed); }
  Sample step(double command_kpa, double dt_s) noexcept override {
    Sample s = sim_.step(command_kpa, dt_s);
    if (s.time_s >= from_ && s.time_s < to_) {
      ++faulty_;
      if (fault_ == Fault::kNan || fault_ == Fault::kBoth)
        s.pressure_kpa = std::numeric_limits<double>::quiet_NaN();
      if (fault_ == Fault::kInf || fault_ == Fault::kBoth)
        s.fiber = std::numeric_limits<double>::infinity();
      if (fault_ == Fault::kOutOfRange) s.pressure_kpa = kImplausibleKpa;
      // A stalled acquisition: the fiber repeats the last value it read before the fault.
      if (fault_ == Fault::kFrozen) s.fiber = stuck_fiber_;
    } else {
      stuck_fiber_ = s.fiber;
    }
    return s;
  }
  void set_load(double load_n) override { sim_.set_load(load_n); }
  void set_load_profile(const LoadProfile& p) override { sim_.set_load_profile(p); }
  double time_s() const noexcept override { return sim_.time_s(); }
  int faulty_samples() const { return faulty_; }

 private:
  RigSimulator sim_;
  Fault fault_;
  double from_, to_;
  int faulty_ = 0;
  double stuck_fiber_ = 0.0;
};

// Passes an estimator through and counts the statuses it reports (the loop's own log keeps
// the safety policy's status; `pamctl track` adds the estimator's as estimate_status).
class CountingEstimator final : public Estimator {
 public:
  explicit CountingEstimator(std::unique_ptr<Estimator> inner) : inner_(std::move(inner)) {}
  Estimate update(const Sample& s) noexcept override {
    const Estimate e = inner_->update(s);
    ++counts_[static_cast<std::size_t>(e.status)];
    return e;
  }
  void reset() noexcept override {
    inner_->reset();
    counts_.fill(0);
  }
  std::string_view kind() const noexcept override { return inner_->kind(); }
  std::size_t lookback() const noexcept override { return inner_->lookback(); }
  std::vector<double> predict(const Dataset& d) const override { return inner_->predict(d); }
  void save(const std::string& path) const override { inner_->save(path); }
  std::size_t count(Status s) const { return counts_[static_cast<std::size_t>(s)]; }
  Estimator& inner() { return *inner_; }

 private:
  std::unique_ptr<Estimator> inner_;
  std::array<std::size_t, 256> counts_{};
};

// The paper's linear fit (Eq. 2), trained once per process on the simulated training set and
// kept as a model file, so that every loop gets a fresh estimator from it.
std::unique_ptr<Estimator> fresh_linear_model() {
  static const std::string path = [] {
    const Dataset train = simulate_set(ProtocolSet::kTrain, SimulateOptions{});
    const std::string file =
        ::testing::TempDir() + "pamctl_faults_linear_" + std::to_string(::getpid()) + ".json";
    train_estimator(EstimatorKind::kLinear, train, TrainSettings{})->save(file);
    return file;
  }();
  return load_estimator(path);
}

// Worst |length - reference| over loop ticks [from, end).
double worst_error_mm(const std::vector<TickRecord>& log, std::size_t from) {
  double worst = 0.0;
  for (std::size_t k = from; k < log.size(); ++k)
    worst = std::max(worst, std::abs(log[k].length_mm - log[k].reference_mm));
  return worst;
}

// The loop's log, formatted as a rig log and read back, has the status of every tick.
void expect_log_records(const ClosedLoop& loop, std::size_t safety_ticks,
                        std::size_t holding_tick = 105, std::size_t vented_tick = 125) {
  // (Read with only time_s required: the faulty rows have empty, i.e. not measured, sensors.)
  const Dataset d = parse_rig_log(format_rig_log(loop.log_dataset(), "loop.csv"), "loop.csv",
                                  RigLogReadOptions{{"time_s"}});
  const auto& st = d.text("status");
  ASSERT_EQ(st.size(), loop.log().size());
  EXPECT_EQ(st[holding_tick], "holding");
  EXPECT_EQ(st[vented_tick], "vented");
  EXPECT_EQ(
      std::count(st.begin(), st.end(), "holding") + std::count(st.begin(), st.end(), "vented"),
      static_cast<std::ptrdiff_t>(safety_ticks));
}

struct FaultCase {
  const char* name;
  Fault fault;
};

class SensorFaults : public ::testing::TestWithParam<FaultCase> {};

TEST_P(SensorFaults, EstimatorFlagsTheLoopHoldsThenVentsLogsItAndRecovers) {
  // Plant time includes the 5 s pre-roll: the fault covers loop time 10 ... 13 s.
  FaultyRig rig(GetParam().fault, 15.0, 18.0);
  std::unique_ptr<Estimator> est = fresh_linear_model();
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  TriangleReference ref;
  ClosedLoopSettings cs;
  cs.duration_s = 25.0;
  cs.safety.hold_s = 1.0;
  ClosedLoop loop(rig, *est, pid, ref, cs);
  const LoopSummary s = loop.run(1, LoadProfile(1.7));
  ASSERT_GT(rig.faulty_samples(), 25);

  // The estimator itself reports the bad samples.
  {
    std::unique_ptr<Estimator> probe = fresh_linear_model();
    Sample ok{0.0, 120.0, 0.6, 1.7, kNotMeasured, 120.0};
    (void)probe->update(ok);
    Sample bad = ok;
    bad.time_s = 0.1;
    if (GetParam().fault == Fault::kOutOfRange) {
      bad.pressure_kpa = kImplausibleKpa;
      EXPECT_EQ(probe->update(bad).status, Status::kOutOfRange);
    } else {
      if (GetParam().fault != Fault::kInf) bad.pressure_kpa = std::nan("");
      if (GetParam().fault != Fault::kNan) bad.fiber = std::numeric_limits<double>::infinity();
      EXPECT_EQ(probe->update(bad).status, Status::kInvalidInput);
    }
  }

  const auto& log = loop.log();
  ASSERT_EQ(log.size(), 250u);
  // Before the fault: normal control. During it: held for hold_s, then vented to 0 kPa.
  EXPECT_TRUE(is_usable(log[95].status)) << to_string(log[95].status);
  EXPECT_EQ(log[101].status, Status::kHolding) << to_string(log[101].status);
  EXPECT_DOUBLE_EQ(log[101].command_kpa, log[100].command_kpa);
  EXPECT_EQ(log[105].status, Status::kHolding);
  EXPECT_EQ(log[125].status, Status::kVented);
  EXPECT_DOUBLE_EQ(log[125].command_kpa, 0.0);
  for (std::size_t k = 101; k < 130; ++k) {
    EXPECT_TRUE(std::isfinite(log[k].command_kpa)) << k;
    EXPECT_TRUE(log[k].status == Status::kHolding || log[k].status == Status::kVented)
        << k << ": " << to_string(log[k].status);
  }
  EXPECT_GE(s.safety_ticks, 29u);
  // After it: control again, and in the last 5 s tracking as good as in a run without fault
  // (within 0.5 mm of its worst error).
  EXPECT_TRUE(is_usable(log[140].status)) << to_string(log[140].status);
  FaultyRig clean(GetParam().fault, 1e9, 1e9);
  std::unique_ptr<Estimator> est2 = fresh_linear_model();
  ClosedLoop reference_loop(clean, *est2, pid, ref, cs);
  (void)reference_loop.run(1, LoadProfile(1.7));
  EXPECT_LT(worst_error_mm(log, 200), worst_error_mm(reference_loop.log(), 200) + 0.5);

  // The written log records it (an infinite value cannot be written yet: see below).
  if (GetParam().fault != Fault::kInf && GetParam().fault != Fault::kBoth)
    expect_log_records(loop, s.safety_ticks);
}

INSTANTIATE_TEST_SUITE_P(Kinds, SensorFaults,
                         ::testing::Values(FaultCase{"NanPressure", Fault::kNan},
                                           FaultCase{"InfiniteFiber", Fault::kInf},
                                           FaultCase{"Both", Fault::kBoth},
                                           FaultCase{"OutOfRangePressure", Fault::kOutOfRange}),
                         [](const auto& info) { return std::string(info.param.name); });

// A fiber that stops updating (repeats its last value) for 5 s, with the frozen check set to
// 1 s: the estimator keeps estimating for that second (a stuck value looks like a still muscle),
// then reports sensor_frozen; the loop holds for hold_s, vents, and recovers when the fiber moves
// again.
TEST(SensorFaultFrozen, FrozenFiberIsFlaggedAfterTheLimitThenTheLoopHoldsVentsAndRecovers) {
  FaultyRig rig(Fault::kFrozen, 15.0, 20.0);  // loop time 10 ... 15 s (5 s pre-roll)
  CountingEstimator est(fresh_linear_model());
  SensorCheckSettings checks;
  checks.frozen_after_s = 1.0;
  dynamic_cast<ModelEstimator&>(est.inner()).set_sensor_checks(checks);
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  TriangleReference ref;
  ClosedLoopSettings cs;
  cs.duration_s = 25.0;
  cs.safety.hold_s = 1.0;
  ClosedLoop loop(rig, est, pid, ref, cs);
  const LoopSummary s = loop.run(1, LoadProfile(1.7));
  const auto& log = loop.log();
  ASSERT_EQ(log.size(), 250u);
  // The fiber repeats from the sample at 10.0 s (its last fresh value is from 9.9 s).
  EXPECT_TRUE(is_usable(log[105].status)) << to_string(log[105].status);
  EXPECT_EQ(log[112].status, Status::kHolding) << to_string(log[112].status);
  EXPECT_EQ(log[125].status, Status::kVented) << to_string(log[125].status);
  EXPECT_DOUBLE_EQ(log[125].command_kpa, 0.0);
  EXPECT_TRUE(is_usable(log[160].status)) << to_string(log[160].status);
  // About 4 s of the 5 s were flagged (pre-roll and run), none before the fault.
  EXPECT_NEAR(static_cast<double>(est.count(Status::kSensorFrozen)), 40.0, 2.0);
  EXPECT_EQ(est.count(Status::kOutOfRange), 0u);
  EXPECT_GE(s.safety_ticks, 38u);
  expect_log_records(loop, s.safety_ticks, 112, 125);
}

// The checks must not reject normal operation: a model trained on the simulator's protocols,
// in closed loop on every kind of reference, loads from 0 to the paper's 3 N maximum, at 10 and
// 100 Hz, never trips the range or the frozen check (default settings).
TEST(SensorChecksInClosedLoop, NeverTripOnHealthyRuns) {
  struct Run {
    const char* reference;
    double load_n, rate_hz;
  };
  for (const Run& r :
       {Run{"step", 0.0, 10.0}, Run{"triangle", 3.0, 10.0}, Run{"random", 1.7, 10.0},
        Run{"sine", 2.6, 10.0}, Run{"smooth-random", 1.2, 100.0}, Run{"step", 3.0, 100.0}}) {
    const std::string where = std::string(r.reference) + " " + std::to_string(r.load_n) + " N " +
                              std::to_string(r.rate_hz);
    RigSimulator sim(SimulatorParams::paper(), 7);
    CountingEstimator est(fresh_linear_model());
    PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
    ReferenceSettings rs;
    rs.seed = 7;
    const auto ref = make_reference(r.reference, rs);
    ClosedLoopSettings cs;
    cs.duration_s = 60.0;
    cs.rate_hz = r.rate_hz;
    ClosedLoop loop(sim, est, pid, *ref, cs);
    const LoopSummary s = loop.run(7, LoadProfile(r.load_n));
    EXPECT_EQ(est.count(Status::kOutOfRange), 0u) << where;
    EXPECT_EQ(est.count(Status::kSensorFrozen), 0u) << where;
    EXPECT_EQ(est.count(Status::kInvalidInput), 0u) << where;
    EXPECT_EQ(s.safety_ticks, 0u) << where;
  }
}

// An infinite sensor value in the loop's log: write_rig_log() refuses infinities, so
// ClosedLoop::log_dataset() records them as not measured, or `pamctl track` would lose the
// whole log at the end of such a run.
TEST(SensorFaultLog, InfiniteSensorValueIsRecordedAsNotMeasured) {
  FaultyRig rig(Fault::kInf, 15.0, 18.0);  // loop time 10 ... 13 s (5 s pre-roll)
  std::unique_ptr<Estimator> est = fresh_linear_model();
  PidController pid(PidGains::simulated_rig(), PlantModel::simulated_rig());
  TriangleReference ref;
  ClosedLoopSettings cs;
  cs.duration_s = 25.0;
  cs.safety.hold_s = 1.0;  // the timing expect_log_records() checks
  ClosedLoop loop(rig, *est, pid, ref, cs);
  const LoopSummary s = loop.run(1, LoadProfile(1.7));
  expect_log_records(loop, s.safety_ticks);
}

// A 10 s step-reference run of an MPC with settings `ms` on the simulator, true length fed
// back, no pre-roll: the failures start at the first logged tick (a failing pre-roll vents).
struct FailingMpcRun {
  static ClosedLoopSettings settings() {
    ClosedLoopSettings c;
    c.duration_s = 10.0;
    c.preroll_s = 0.0;
    return c;
  }
  FailingMpcRun(std::uint64_t seed, const MpcSettings& ms)
      : sim(SimulatorParams::paper(), seed),
        mpc(PlantModel::simulated_rig(), ms),
        cs(settings()),
        loop(sim, truth, mpc, ref, cs),
        s(loop.run(seed, LoadProfile(1.7))) {}
  RigSimulator sim;
  TruthEstimator truth;
  MpcController mpc;
  StepReference ref;
  ClosedLoopSettings cs;
  ClosedLoop loop;
  LoopSummary s;
};

// An MPC that cannot finish a solve (one Ipopt iteration): every tick is a solver failure; the
// loop keeps going on the fallback (the shifted plan, then the safety policy), never commands a
// non-finite or out-of-range pressure, and every tick's status is logged.
TEST(ControllerFaults, MpcSolverFailureFallsBackAndIsLogged) {
  MpcSettings ms = MpcSettings::simulated_rig();
  ms.max_iter = 1;
  ms.deadline_ms = 10000.0;  // only the iteration limit, also in slow (sanitizer) builds
  const FailingMpcRun run(3, ms);
  const ClosedLoop& loop = run.loop;
  const ClosedLoopSettings& cs = run.cs;
  const LoopSummary& s = run.s;
  ASSERT_EQ(loop.log().size(), 100u);
  std::size_t failed = 0;
  for (const TickRecord& r : loop.log()) {
    EXPECT_TRUE(std::isfinite(r.command_kpa));
    EXPECT_GE(r.command_kpa, cs.safety.min_kpa);
    EXPECT_LE(r.command_kpa, cs.safety.max_kpa);
    failed += r.status == Status::kSolverFailed ? 1 : 0;
    EXPECT_TRUE(r.status == Status::kSolverFailed || r.status == Status::kHolding ||
                r.status == Status::kVented || is_usable(r.status))
        << to_string(r.status);
  }
  EXPECT_GT(failed, 0u);
  EXPECT_EQ(s.fallback_ticks, failed);
  EXPECT_GT(s.fallback_ticks + s.safety_ticks, 50u) << "most ticks should be fallbacks";
  const Dataset d = loop.log_dataset();
  EXPECT_EQ(static_cast<std::size_t>(
                std::count(d.text("status").begin(), d.text("status").end(), "solver_failed")),
            failed);
}

// The deadline: an impossible one (1 ns) makes every solve stop at once.
TEST(ControllerFaults, MpcDeadlineMissFallsBackOnThePlanAndIsLogged) {
  MpcSettings ms = MpcSettings::simulated_rig();
  ms.deadline_ms = 1e-6;
  const FailingMpcRun run(4, ms);
  const ClosedLoopSettings& cs = run.cs;
  const LoopSummary& s = run.s;
  const auto& log = run.loop.log();
  ASSERT_EQ(log.size(), 100u);
  EXPECT_EQ(log[0].status, Status::kDeadlineMissed);
  // The first hold_s (0.5 s) run on the shifted plan of the last good solve (here: the held
  // initial command); a controller that has done nothing but fall back for longer than hold_s
  // is then treated like an invalid estimate: the command is held for hold_s and vented. Every
  // tick is marked and the command stays finite and inside the limits.
  std::size_t fallback = 0, vented = 0;
  for (std::size_t k = 0; k < log.size(); ++k) {
    const TickRecord& r = log[k];
    EXPECT_TRUE(r.status == Status::kDeadlineMissed || r.status == Status::kHolding ||
                r.status == Status::kVented)
        << to_string(r.status);
    EXPECT_TRUE(std::isfinite(r.command_kpa));
    EXPECT_GE(r.command_kpa, cs.safety.min_kpa);
    EXPECT_LE(r.command_kpa, cs.safety.max_kpa);
    if (k < 5) {
      EXPECT_EQ(r.status, Status::kDeadlineMissed) << "tick " << k;
    }
    fallback += r.status == Status::kDeadlineMissed ? 1 : 0;
    vented += r.status == Status::kVented ? 1 : 0;
    if (k >= 15) {  // 0.5 s of fallbacks + 0.5 s held
      EXPECT_EQ(r.status, Status::kVented) << "tick " << k;
      EXPECT_EQ(r.command_kpa, cs.safety.min_kpa) << "tick " << k;
    }
  }
  EXPECT_GT(vented, 80u);
  EXPECT_EQ(s.fallback_ticks, fallback);
  EXPECT_EQ(s.fallback_ticks + s.safety_ticks, log.size());
}

}  // namespace
}  // namespace pamctl
