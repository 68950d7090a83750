// A model trained at one sample rate, streamed or run offline on a faster one: it records its
// training period and is decimated to it (SampleDecimator), so a 10 Hz model in a 100 Hz loop
// still sees its own clock.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>

#include "estimator_cases.hpp"
#include "synthetic.hpp"

namespace pamctl::test {
namespace {

namespace fs = std::filesystem;

// A 100 Hz log with the paper's columns: smooth pressure, a fiber signal with fast content
// (what a moving average at the wrong rate filters differently).
Dataset fast_log(std::size_t rows) {
  Dataset d;
  for (std::size_t i = 0; i < rows; ++i) {
    Sample s;
    s.time_s = 0.01 * static_cast<double>(i);
    s.pressure_kpa = 150.0 + 100.0 * std::sin(0.5 * s.time_s);
    s.fiber = 1.0 - 0.0006 * s.pressure_kpa + 0.004 * std::sin(9.0 * s.time_s);
    s.load_n = 1.9;
    s.length_mm = 100.0 - 0.05 * s.pressure_kpa;
    d.append(s, 0, "fast");
  }
  return d;
}

// Every `stride`-th row of `d` (one run).
Dataset every(const Dataset& d, std::size_t stride) {
  Dataset out;
  for (std::size_t r = 0; r < d.rows(); r += stride) out.append(d.sample(r), 0, "slow");
  return out;
}

std::vector<Estimate> stream(Estimator& e, const Dataset& d) {
  std::vector<Estimate> out;
  e.reset();
  for (std::size_t r = 0; r < d.rows(); ++r) out.push_back(e.update(d.sample(r)));
  return out;
}

class SampleRate : public ::testing::Test {
 protected:
  void SetUp() override {
    TrainSettings s = tiny_settings();
    model_ = train_estimator(EstimatorKind::kLstm, muscle_data({1.2, 2.6}, 80, 1), s);
    // The log below is not the training muscle: keep the range check (a policy on top of the
    // rate, docs/estimators.md) out of the comparison.
    SensorCheckSettings checks;
    checks.check_range = false;
    model_->set_sensor_checks(checks);
    dir_ = fs::temp_directory_path() / ("pamctl_rate_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::unique_ptr<ModelEstimator> model_;
  fs::path dir_;
};

TEST_F(SampleRate, TrainingRecordsTheDataPeriodAndTheFileKeepsIt) {
  EXPECT_NEAR(model_->info().sample_period_s, 0.1, 1e-12);  // muscle_data is at 10 Hz
  model_->save(path("m.json"));
  const auto loaded = load_estimator(path("m.json"));
  const auto* m = dynamic_cast<const ModelEstimator*>(loaded.get());
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->info().sample_period_s, model_->info().sample_period_s);
  // Without sample times nothing is known, and the file has no field.
  Dataset untimed = muscle_data({1.2, 2.6}, 80, 1);
  for (double& t : untimed.numeric(col::kTime)) t = std::nan("");
  const auto blind = train_estimator(EstimatorKind::kLinear, untimed, tiny_settings());
  EXPECT_TRUE(std::isnan(blind->info().sample_period_s));
  blind->save(path("blind.json"));
  std::ifstream in(path("blind.json"));
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str().find("sample_period_s"), std::string::npos);
}

// Streamed at 100 Hz, the 10 Hz model gives at every tenth sample what it gives on the 10 Hz
// log of those samples, and holds it (with its status) in between; offline prediction of the
// 100 Hz log is the same. Without the period the model reads 100 Hz rows as its own: a 0.05 s
// lookback instead of 0.5 s, and other estimates.
TEST_F(SampleRate, AFasterLogIsDecimatedToTheModelsRate) {
  const Dataset fast = fast_log(1200);
  const Dataset slow = every(fast, 10);
  const std::vector<Estimate> f = stream(*model_, fast);
  const std::vector<Estimate> s = stream(*model_, slow);
  ASSERT_EQ(s.size(), 120u);
  for (std::size_t r = 0; r < fast.rows(); ++r) {
    ASSERT_EQ(f[r].length_mm, s[r / 10].length_mm) << "row " << r;
    ASSERT_EQ(f[r].status, s[r / 10].status) << "row " << r;
  }
  EXPECT_EQ(s.back().status, Status::kOk);
  const std::vector<double> offline = model_->predict(fast);
  for (std::size_t r = 0; r < fast.rows(); ++r)
    ASSERT_NEAR(offline[r], f[r].length_mm, 1e-5 * std::abs(f[r].length_mm)) << "row " << r;

  model_->save(path("m.json"));
  std::ifstream in(path("m.json"));
  nlohmann::ordered_json doc = nlohmann::ordered_json::parse(in);
  ASSERT_EQ(doc.erase("sample_period_s"), 1u);
  std::ofstream(path("undated.json")) << doc.dump();
  const auto undated = load_estimator(path("undated.json"));
  dynamic_cast<ModelEstimator&>(*undated).set_sensor_checks(model_->sensor_checks());
  const std::vector<Estimate> u = stream(*undated, fast);
  double differ = 0.0;
  for (std::size_t r = 0; r < fast.rows(); ++r)
    differ = std::max(differ, std::abs(u[r].length_mm - f[r].length_mm));
  EXPECT_GT(differ, 1e-3) << "the undated model streams every row";
}

// The rule itself: at the model's rate every sample enters; faster, the one nearest each
// period (jitter of a third of a period does not skip or double one); a new run starts over.
TEST(SampleDecimator, KeepsTheSampleNearestEachPeriod) {
  SampleDecimator d(0.1);
  const auto feed = [&](const std::vector<double>& times) {
    std::vector<double> in;
    for (double t : times) {
      d.observe(t);
      if (d.due(t)) {
        d.entered(t);
        in.push_back(t);
      }
    }
    return in;
  };
  EXPECT_EQ(feed({0.0, 0.1, 0.2, 0.3}), (std::vector<double>{0.0, 0.1, 0.2, 0.3}));
  d.reset();
  std::vector<double> fast;
  for (int i = 0; i <= 30; ++i) fast.push_back(0.01 * i);
  const std::vector<double> kept = feed(fast);
  ASSERT_EQ(kept.size(), 4u);
  for (std::size_t k = 0; k < kept.size(); ++k) EXPECT_NEAR(kept[k], 0.1 * k, 1e-12);
  d.reset();
  EXPECT_EQ(feed({0.0, 0.13, 0.2, 0.31, 0.4}), (std::vector<double>{0.0, 0.13, 0.2, 0.31, 0.4}));
  EXPECT_EQ(feed({0.0, 0.05}), (std::vector<double>{0.0}));  // time went back: a new run
  SampleDecimator none;                                      // no period: everything enters
  none.observe(0.0);
  none.entered(0.0);
  none.observe(0.001);
  EXPECT_TRUE(none.due(0.001));
}

}  // namespace
}  // namespace pamctl::test
