// Sensor plausibility in the trained estimators (docs/errors.md, "Faults at run time"): the
// input range learned from the training data and stored in the model file, and the frozen
// (stuck) sensor check. Both must flag what a broken sensor produces and never what a healthy
// one produces: the simulator's own test protocols, a vented muscle at rest (0 kPa), 10 Hz and
// 1 kHz streams.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

namespace pamctl::test {
namespace {

const Dataset& train_set() {
  static const Dataset d = simulate_set(ProtocolSet::kTrain, SimulateOptions{});
  return d;
}

std::string temp_file(const std::string& name) {
  return ::testing::TempDir() + "pamctl_checks_" + std::to_string(::getpid()) + "_" + name;
}

// The paper's linear fit on the simulated training set, saved once; each call loads a fresh
// estimator from the file (so the tests also go through the model file).
std::unique_ptr<ModelEstimator> linear_model() {
  static const std::string path = [] {
    const std::string f = temp_file("linear.json");
    train_estimator(EstimatorKind::kLinear, train_set(), TrainSettings{})->save(f);
    return f;
  }();
  std::unique_ptr<Estimator> e = load_estimator(path);
  return std::unique_ptr<ModelEstimator>(dynamic_cast<ModelEstimator*>(e.release()));
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The middle of input i's plausible range: a value every check accepts.
double mid(const ModelEstimator& est, std::size_t i) {
  const Preprocessing& p = est.info().preprocessing;
  return 0.5 * (p.input_min[i] + p.input_max[i]);
}

struct Counts {
  std::size_t out_of_range = 0, frozen = 0, invalid = 0, rows = 0;
};

// Streams every run of `d` through a fresh estimator, sample by sample.
Counts stream(ModelEstimator& est, const Dataset& d) {
  Counts c;
  const auto& t = d.numeric(col::kTime);
  const auto& p = d.numeric(col::kPressure);
  const auto& f = d.numeric(col::kFiber);
  for (const RunRange& run : d.runs()) {
    est.reset();
    for (std::size_t r = run.begin; r < run.end; ++r) {
      Sample s;
      s.time_s = t[r];
      s.pressure_kpa = p[r];
      s.fiber = f[r];
      const Status st = est.update(s).status;
      c.out_of_range += st == Status::kOutOfRange;
      c.frozen += st == Status::kSensorFrozen;
      c.invalid += st == Status::kInvalidInput;
      ++c.rows;
    }
  }
  return c;
}

TEST(InputRange, IsTheTrainingMinMaxWidenedByTheMarginAndStoredInTheFile) {
  const auto est = linear_model();
  const Preprocessing& p = est->info().preprocessing;
  ASSERT_EQ(p.input_min.size(), 2u);
  ASSERT_EQ(p.input_max.size(), 2u);
  EXPECT_DOUBLE_EQ(p.range_margin, kDefaultRangeMargin);
  const char* names[2] = {col::kPressure, col::kFiber};
  for (int i = 0; i < 2; ++i) {
    const auto& v = train_set().numeric(names[i]);
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    const double span = *hi - *lo;
    EXPECT_DOUBLE_EQ(p.input_min[i], *lo - 0.25 * span) << names[i];
    EXPECT_DOUBLE_EQ(p.input_max[i], *hi + 0.25 * span) << names[i];
  }
  const std::string f = temp_file("range_roundtrip.json");
  est->save(f);
  const auto doc = nlohmann::json::parse(slurp(f));
  ASSERT_TRUE(doc.contains("input_range"));
  EXPECT_EQ(doc["input_range"]["min"].size(), 2u);
  EXPECT_DOUBLE_EQ(doc["input_range"]["margin"].get<double>(), 0.25);
}

TEST(InputRange, NeuralModelsLearnItToo) {
  TrainSettings s = TrainSettings::fast();
  s.hidden = {4};
  s.epochs = 1;
  s.lookback = 3;
  s.threads = 1;
  s.range_margin = 0.5;
  const auto lstm = train_estimator(EstimatorKind::kLstm, train_set(), s);
  const auto& v = train_set().numeric(col::kFiber);
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  EXPECT_DOUBLE_EQ(lstm->info().preprocessing.input_min[1], *lo - 0.5 * (*hi - *lo));
  EXPECT_DOUBLE_EQ(lstm->info().preprocessing.input_max[1], *hi + 0.5 * (*hi - *lo));
}

// The margin must not reject normal operation on data like the training data: the model on
// its own protocols' test and manual sets, at the paper's rate and at 100 Hz, never trips a
// check. (Closed-loop runs: tests/tool/test_runtime_faults.cpp.)
TEST(SensorChecks, NeverTripOnTheSimulatorsTestAndManualSets) {
  auto est = linear_model();
  for (ProtocolSet set : {ProtocolSet::kTest, ProtocolSet::kManual}) {
    const Counts c = stream(*est, simulate_set(set, SimulateOptions{}));
    EXPECT_GT(c.rows, 1000u);
    EXPECT_EQ(c.out_of_range, 0u) << to_string(set);
    EXPECT_EQ(c.frozen, 0u) << to_string(set);
    EXPECT_EQ(c.invalid, 0u) << to_string(set);
  }
  SimulateOptions fast;
  fast.rate_hz = 100.0;
  fast.seed = 5;
  const Counts c = stream(*est, simulate_set(ProtocolSet::kManual, fast));
  EXPECT_GT(c.rows, 10000u);
  EXPECT_EQ(c.out_of_range + c.frozen + c.invalid, 0u);
}

TEST(SensorChecks, OutOfRangeHoldsTheEstimateAndStaysOutOfTheWindow) {
  auto est = linear_model();
  auto twin = linear_model();  // never sees the bad samples
  const double lo = est->info().preprocessing.input_min[0];
  const double hi = est->info().preprocessing.input_max[0];
  const double f0 = mid(*est, 1);
  Sample s{0.0, 120.0, f0, 1.7, kNotMeasured, 120.0};
  for (int k = 0; k < 5; ++k) {
    s.time_s = 0.1 * k;
    s.pressure_kpa = 100.0 + 10.0 * k;
    s.fiber = f0 + 0.001 * k;
    ASSERT_TRUE(is_usable(est->update(s).status));
    (void)twin->update(s);
  }
  const double held = est->update(s).length_mm;
  (void)twin->update(s);
  for (double bad : {hi + 1.0, lo - 1.0, 1e9}) {
    Sample b = s;
    b.pressure_kpa = bad;
    const Estimate e = est->update(b);
    EXPECT_EQ(e.status, Status::kOutOfRange) << bad;
    EXPECT_DOUBLE_EQ(e.length_mm, held);
  }
  Sample b = s;
  b.fiber = est->info().preprocessing.input_max[1] * 1.5;
  EXPECT_EQ(est->update(b).status, Status::kOutOfRange);
  // NaN takes precedence (it is not a number at all).
  b.pressure_kpa = std::nan("");
  EXPECT_EQ(est->update(b).status, Status::kInvalidInput);
  // Back in range: the same estimate as an estimator that never saw the bad samples.
  s.pressure_kpa = 170.0;
  EXPECT_EQ(est->update(s).length_mm, twin->update(s).length_mm);
  EXPECT_STREQ(to_string(Status::kOutOfRange), "out_of_range");
  EXPECT_FALSE(is_usable(Status::kOutOfRange));

  // The check can be turned off; the value is then used.
  SensorCheckSettings off;
  off.check_range = false;
  est->set_sensor_checks(off);
  b = s;
  b.pressure_kpa = hi + 1.0;
  EXPECT_TRUE(is_usable(est->update(b).status));
}

// Offline, the model's answer is wanted even outside its range (another rig's recordings):
// predict() equals a stream with the range check off, and rows_out_of_range() counts the rows
// that a checked stream refuses.
TEST(SensorChecks, OfflinePredictExtrapolatesOverOutOfRangeRowsAndCountsThem) {
  auto est = linear_model();
  auto unchecked = linear_model();
  SensorCheckSettings off;
  off.check_range = false;
  unchecked->set_sensor_checks(off);
  Dataset d = simulate_set(ProtocolSet::kManual, SimulateOptions{});
  auto p = d.numeric(col::kPressure);
  for (std::size_t r = 300; r < 320; ++r) p[r] = 5000.0;
  d.set_numeric(col::kPressure, p);
  const std::vector<double> offline = est->predict(d);
  const auto& f = d.numeric(col::kFiber);
  const auto& t = d.numeric(col::kTime);
  for (std::size_t r = 0; r < d.rows(); ++r) {
    const Sample s{t[r], p[r], f[r], 1.5, kNotMeasured, 0.0};
    const Estimate e = est->update(s);
    ASSERT_EQ(unchecked->update(s).length_mm, offline[r]) << r;
    if (r >= 300 && r < 320) {
      EXPECT_EQ(e.status, Status::kOutOfRange);
      EXPECT_EQ(e.length_mm, offline[299]);                  // the stream holds
      EXPECT_GT(std::abs(offline[r] - offline[299]), 10.0);  // offline: 5000 kPa, far off
    }
  }
  EXPECT_EQ(est->rows_out_of_range(d), 20u);
}

// A model file without "input_range" (written before it existed, or imported) loads and is
// simply not range-checked; a malformed one is refused naming the field.
TEST(InputRange, OldFilesLoadWithoutTheCheckAndBrokenRangesAreRefused) {
  const std::string f = temp_file("old.json");
  linear_model()->save(f);
  auto doc = nlohmann::ordered_json::parse(slurp(f));
  doc.erase("input_range");
  std::ofstream(temp_file("old_edit.json")) << doc.dump();
  auto old = load_estimator(temp_file("old_edit.json"));
  Sample s{0.0, 1e6, -1e6, 1.7, kNotMeasured, 0.0};
  EXPECT_TRUE(is_usable(old->update(s).status));

  auto broken = [&](const std::function<void(nlohmann::ordered_json&)>& edit,
                    const std::string& field) {
    auto d = nlohmann::ordered_json::parse(slurp(f));
    edit(d);
    const std::string g = temp_file("broken.json");
    std::ofstream(g) << d.dump();
    try {
      (void)load_estimator(g);
      ADD_FAILURE() << "loaded a model with a broken " << field;
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  broken([](auto& d) { d["input_range"]["min"] = {1.0}; }, "input_range.min");
  broken([](auto& d) { d["input_range"]["max"][0] = -1e9; }, "input_range.min[0]");
  broken([](auto& d) { d["input_range"]["max"][1] = "x"; }, "input_range.max[1]");
  broken([](auto& d) { d["input_range"] = 3; }, "input_range");
}

// Samples at `rate_hz` from t = 0: fiber varies (a healthy noise pattern) until `freeze_s`, then
// repeats its last value exactly; pressure is exactly 0 kPa throughout (vented, clamped).
std::vector<Status> frozen_fiber_run(ModelEstimator& est, double rate_hz, double freeze_s,
                                     double end_s, double thaw_s = 1e9) {
  std::vector<Status> out;
  const auto n = static_cast<long>(std::lround(end_s * rate_hz));
  const double f0 = mid(est, 1);
  double fiber = f0;
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    if (t < freeze_s || t >= thaw_s) fiber = f0 + 0.001 * static_cast<double>(k % 3);
    out.push_back(est.update(Sample{t, 0.0, fiber, 1.7, kNotMeasured, 0.0}).status);
  }
  return out;
}

TEST(FrozenSensor, AFiberThatStopsUpdatingIsFlaggedAfterTheSameTimeAt10HzAnd1kHz) {
  for (double rate_hz : {10.0, 1000.0}) {
    auto est = linear_model();
    SensorCheckSettings cs;
    cs.frozen_after_s = 2.0;
    est->set_sensor_checks(cs);
    // The fiber repeats from the sample at 1.0 s on; flagged once more than 2 s have passed.
    const auto st = frozen_fiber_run(*est, rate_hz, 1.0 + 0.5 / rate_hz, 6.0, 5.0);
    const auto at = [&](double t) {
      return st[static_cast<std::size_t>(std::lround(t * rate_hz))];
    };
    EXPECT_TRUE(is_usable(at(2.9))) << rate_hz;
    EXPECT_EQ(at(3.05), Status::kSensorFrozen) << rate_hz;
    EXPECT_EQ(at(4.9), Status::kSensorFrozen) << rate_hz;
    EXPECT_TRUE(is_usable(at(5.0))) << rate_hz << ": changed again";
    EXPECT_TRUE(is_usable(at(5.9))) << rate_hz;
    const auto frozen = std::count(st.begin(), st.end(), Status::kSensorFrozen);
    EXPECT_NEAR(static_cast<double>(frozen) / rate_hz, 2.0, 0.1 + 1.0 / rate_hz) << rate_hz;
  }
  EXPECT_STREQ(to_string(Status::kSensorFrozen), "sensor_frozen");
  EXPECT_FALSE(is_usable(Status::kSensorFrozen));
}

TEST(FrozenSensor, TheHeldEstimateIsTheLastValidOneAndResetForgetsTheStretch) {
  auto est = linear_model();
  SensorCheckSettings cs;
  cs.frozen_after_s = 1.0;
  est->set_sensor_checks(cs);
  Sample s{0.0, 50.0, mid(*est, 1), 1.7, kNotMeasured, 0.0};
  double last = 0.0;
  for (int k = 0; k < 15; ++k) {
    s.time_s = 0.1 * k;
    s.pressure_kpa = 50.0 + k;  // pressure moves, fiber is stuck
    const Estimate e = est->update(s);
    if (is_usable(e.status)) last = e.length_mm;  // t = 1.0 s is on the limit itself
    if (k >= 11) {
      EXPECT_EQ(e.status, Status::kSensorFrozen) << k;
      EXPECT_EQ(e.length_mm, last) << k;
    }
  }
  est->reset();
  s.time_s = 0.0;
  EXPECT_TRUE(is_usable(est->update(s).status));
}

// The vented muscle reads exactly 0 kPa for as long as it rests: healthy, and not watched by
// default. A user who watches the pressure gets the check they asked for.
TEST(FrozenSensor, PressureAtExactlyZeroAtRestIsNotFrozenByDefault) {
  auto est = linear_model();
  const auto st = frozen_fiber_run(*est, 10.0, 1e9, 120.0);  // fiber healthy, pressure 0
  EXPECT_EQ(std::count(st.begin(), st.end(), Status::kSensorFrozen), 0);
  SensorCheckSettings watch_pressure;
  watch_pressure.frozen_inputs = {"pressure_kpa"};
  est->set_sensor_checks(watch_pressure);
  est->reset();
  const auto st2 = frozen_fiber_run(*est, 10.0, 1e9, 20.0);
  EXPECT_GT(std::count(st2.begin(), st2.end(), Status::kSensorFrozen), 100);
}

// The simulator's vented muscle at rest for 2 minutes (the quietest a healthy sensor gets):
// its fiber (0.6 mV noise on a 0.8 mV ADC step) never repeats for 5 s, at 10 Hz or 1 kHz.
TEST(FrozenSensor, TheSimulatedMuscleAtRestIsNeverFrozen) {
  for (double rate_hz : {10.0, 1000.0}) {
    RigSimulator sim(SimulatorParams::paper(), 11);
    sim.set_load(1.2);
    auto est = linear_model();
    std::size_t frozen = 0, zero_kpa = 0;
    const auto n = static_cast<long>(120.0 * rate_hz);
    for (long k = 0; k < n; ++k) {
      const Sample s = sim.step(0.0, 1.0 / rate_hz);
      zero_kpa += s.pressure_kpa == 0.0;
      frozen += est->update(s).status == Status::kSensorFrozen;
    }
    EXPECT_EQ(frozen, 0u) << rate_hz;
    EXPECT_GT(zero_kpa, 0u) << "the vented pressure reads exactly 0 kPa at times";
  }
}

TEST(FrozenSensor, ResolutionAndTheFallbackClockOfTheArrayOverload) {
  auto est = linear_model();
  SensorCheckSettings cs;
  cs.frozen_after_s = 1.0;
  cs.frozen_resolution = 0.01;
  cs.fallback_dt_s = 0.1;
  est->set_sensor_checks(cs);
  // No time: 0.1 s per sample. Changes of 0.005 V are within the resolution: still "frozen".
  const double f0 = mid(*est, 1);
  std::vector<Status> st;
  for (int k = 0; k < 20; ++k) {
    const double x[2] = {100.0, f0 + 0.005 * (k % 2)};
    st.push_back(est->update(x, 2, nullptr).status);
  }
  EXPECT_TRUE(is_usable(st[9]));
  EXPECT_EQ(st[11], Status::kSensorFrozen);
  const double moved[2] = {100.0, f0 + 0.05};
  EXPECT_TRUE(is_usable(est->update(moved, 2, nullptr).status));
  // Off.
  cs.frozen_after_s = 0.0;
  est->set_sensor_checks(cs);
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(is_usable(est->update(moved, 2, nullptr).status));
}

TEST(SensorCheckSettings, InvalidSettingsNameTheField) {
  auto expect_field = [](const SensorCheckSettings& s, const std::string& field) {
    try {
      s.validate();
      ADD_FAILURE() << "accepted " << field;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  SensorCheckSettings s;
  s.frozen_after_s = -1.0;
  expect_field(s, "SensorCheckSettings.frozen_after_s");
  s = {};
  s.frozen_resolution = std::nan("");
  expect_field(s, "SensorCheckSettings.frozen_resolution");
  s = {};
  s.fallback_dt_s = 0.0;
  expect_field(s, "SensorCheckSettings.fallback_dt_s");
  s = {};
  s.frozen_inputs = {"load_n"};
  try {
    linear_model()->set_sensor_checks(s);
    ADD_FAILURE() << "watched an input the model does not have";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'load_n' is not an input"), std::string::npos)
        << e.what();
  }
  TrainSettings t;
  t.range_margin = -0.1;
  EXPECT_THROW(t.validate(), ConfigError);
}

}  // namespace
}  // namespace pamctl::test
