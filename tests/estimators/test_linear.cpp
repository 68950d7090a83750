// The linear estimator (paper Eq. 2), the shared preprocessing, settings and the evaluation.
// GCC 12 false positive in its AVX-512 headers under Eigen decompositions (GCC bug 105593).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <pamctl/error.hpp>
#include <pamctl/estimators/evaluation.hpp>
#include <pamctl/estimators/linear_estimator.hpp>
#include <pamctl/estimators/training.hpp>

#include "synthetic.hpp"

namespace pamctl::test {
namespace {

TEST(LinearEstimator, RecoversAnExactLinearSystemPerTarget) {
  Dataset d = play_system_data(2, 50, 7);
  const auto& a = d.numeric("a_v");
  const auto& b = d.numeric("b_v");
  const auto& c = d.numeric("c_kpa");
  std::vector<double> y1(d.rows()), y2(d.rows());
  for (std::size_t r = 0; r < d.rows(); ++r) {
    y1[r] = 2.0 * a[r] - 3.0 * b[r] + 0.5 * c[r] + 7.0;
    y2[r] = -a[r] + 4.0;
  }
  d.set_numeric("y1_mm", y1);
  d.set_numeric("y2_deg", y2);
  TrainSettings s;
  s.inputs = kSynthInputs;
  s.targets = kSynthTargets;
  s.filter_window = 1;
  const auto model = train_estimator(EstimatorKind::kLinear, d, s);
  const auto& lin = dynamic_cast<const LinearEstimator&>(*model);
  const Eigen::MatrixXd& k = lin.coefficients();
  ASSERT_EQ(k.rows(), 2);
  ASSERT_EQ(k.cols(), 3);
  EXPECT_NEAR(k(0, 0), 2.0, 1e-6);
  EXPECT_NEAR(k(0, 1), -3.0, 1e-6);
  EXPECT_NEAR(k(0, 2), 0.5, 1e-6);
  EXPECT_NEAR(lin.intercept()(0), 7.0, 1e-6);
  EXPECT_NEAR(k(1, 0), -1.0, 1e-6);
  EXPECT_NEAR(k(1, 1), 0.0, 1e-6);
  EXPECT_NEAR(k(1, 2), 0.0, 1e-6);
  EXPECT_NEAR(lin.intercept()(1), 4.0, 1e-6);
  const auto est = model->predict_targets(d);
  EXPECT_LT(rmse(est[0], y1), 1e-5);
  EXPECT_LT(rmse(est[1], y2), 1e-5);
  EXPECT_EQ(model->target_names(), kSynthTargets);
}

TEST(LinearEstimator, MatchesTheNormalEquationsOnTheMusclePlant) {
  // Eq. 2 fitted by QR equals the closed-form normal-equation solution (independent path).
  const Dataset d = muscle_data({1.2, 1.7, 2.6}, 100, 11, 0.001);
  TrainSettings s;
  s.filter_window = 1;
  const auto model = train_estimator(EstimatorKind::kLinear, d, s);
  const auto& lin = dynamic_cast<const LinearEstimator&>(*model);
  Eigen::MatrixXd x(d.rows(), 3);
  Eigen::VectorXd y(d.rows());
  for (std::size_t r = 0; r < d.rows(); ++r) {
    x(r, 0) = d.numeric(col::kPressure)[r];
    x(r, 1) = d.numeric(col::kFiber)[r];
    x(r, 2) = 1.0;
    y(r) = d.numeric(col::kLength)[r];
  }
  const Eigen::Vector3d sol = (x.transpose() * x).ldlt().solve(x.transpose() * y);
  EXPECT_NEAR(lin.coefficients()(0, 0), sol(0), 1e-5 * std::abs(sol(0)));
  EXPECT_NEAR(lin.coefficients()(0, 1), sol(1), 1e-4 * std::abs(sol(1)));
  EXPECT_NEAR(lin.intercept()(0), sol(2), 1e-4 * std::abs(sol(2)));
}

TEST(LinearEstimator, RefusesTooLittleData) {
  const Dataset d = muscle_data({1.2}, 1, 1).slice(0, 2);
  EXPECT_THROW((void)train_estimator(EstimatorKind::kLinear, d, TrainSettings{}), DataError);
}

TEST(LinearEstimator, MissingColumnIsADataErrorNamingIt) {
  const Dataset d = muscle_data({1.2}, 30, 1);
  TrainSettings s;
  s.inputs = {"pressure_kpa", "strain_v"};
  try {
    (void)train_estimator(EstimatorKind::kLinear, d, s);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.column(), "strain_v");
  }
}

TEST(InputPipeline, MovingAverageAndWindowMatchAHandComputation) {
  ModelInfo info;
  info.kind = "linear";
  info.inputs = signals_from_names({"x"});
  info.targets = signals_from_names({"y"});
  info.preprocessing = {3, {1.0}, {2.0}, {0.0}, {1.0}, {}, {}, 0.0};
  info.lookback = 4;
  InputPipeline p(info);
  const double xs[] = {1.0, 4.0, 7.0, 13.0, 1.0};
  // Filtered: first sample stands in for the missing history.
  const double filtered[] = {1.0, 2.0, 4.0, 8.0, 7.0};
  std::vector<double> seen;
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(p.push(&xs[k]));
    seen.push_back(filtered[k]);
    const float* w = p.window();
    for (int j = 0; j < 4; ++j) {
      const int src = std::max(0, k - 3 + j);  // rows before the run repeat its first sample
      EXPECT_FLOAT_EQ(w[j], static_cast<float>((filtered[src] - 1.0) / 2.0)) << k << "," << j;
    }
  }
  EXPECT_EQ(p.samples(), 5u);
  EXPECT_EQ(p.warm_up(), 6u);
  const double bad = std::nan("");
  EXPECT_FALSE(p.push(&bad));
  EXPECT_EQ(p.samples(), 5u);
  p.reset();
  EXPECT_EQ(p.samples(), 0u);
}

TEST(TrainSettings, DefaultsAreThePaperPreset) {
  const TrainSettings s = TrainSettings::paper();
  EXPECT_EQ(s.hidden, (std::vector<int>{150, 150, 150}));
  EXPECT_EQ(s.epochs, 1000);
  EXPECT_EQ(s.batch, 256);
  EXPECT_DOUBLE_EQ(s.lr, 1e-4);
  EXPECT_DOUBLE_EQ(s.val_split, 0.1);
  EXPECT_EQ(s.lookback, 30u);
  EXPECT_EQ(s.inputs, (std::vector<std::string>{"pressure_kpa", "fiber"}));
  EXPECT_EQ(s.targets, (std::vector<std::string>{"length_mm"}));
  EXPECT_NO_THROW(s.validate());
  EXPECT_NO_THROW(TrainSettings::fast().validate());
}

TEST(TrainSettings, ValidateNamesTheField) {
  auto field_of = [](const TrainSettings& s) {
    try {
      s.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("<none>");
  };
  TrainSettings s;
  s.lr = 0.0;
  EXPECT_EQ(field_of(s), "TrainSettings.lr");
  s = TrainSettings{};
  s.val_split = 0.9;
  EXPECT_EQ(field_of(s), "TrainSettings.val_split");
  s = TrainSettings{};
  s.hidden = {};
  EXPECT_EQ(field_of(s), "TrainSettings.hidden");
  s = TrainSettings{};
  s.targets = {"fiber"};
  EXPECT_EQ(field_of(s), "TrainSettings.targets");
  s = TrainSettings{};
  s.inputs = {"fiber", "fiber"};
  EXPECT_EQ(field_of(s), "TrainSettings.inputs");
  s = TrainSettings{};
  s.threads = 0;
  EXPECT_EQ(field_of(s), "TrainSettings.threads");
  EXPECT_THROW((void)parse_estimator_kind("gru"), ConfigError);
  EXPECT_EQ(parse_estimator_kind("lstm"), EstimatorKind::kLstm);
}

TEST(Names, EstimateColumnsAndUnits) {
  EXPECT_EQ(estimate_column_name("length_mm"), "length_est_mm");
  EXPECT_EQ(estimate_column_name("angle"), "angle_est");
  EXPECT_EQ(estimate_column_name("force_n"), "force_est_n");
  EXPECT_EQ(unit_from_name("pressure_kpa"), "kPa");
  EXPECT_EQ(unit_from_name("fiber"), "");
  EXPECT_EQ(unit_from_name("length_mm"), "mm");
}

TEST(Evaluate, RmsePerPatternLoadAndOverallByHand) {
  // A model y = fiber scored against length = fiber + error with known errors.
  ModelInfo info;
  info.kind = "linear";
  info.inputs = signals_from_names({col::kFiber});
  info.targets = signals_from_names({col::kLength});
  info.preprocessing = {1, {0.0}, {1.0}, {0.0}, {1.0}, {}, {}, 0.0};
  const LinearEstimator model(info, Eigen::MatrixXd::Ones(1, 1), Eigen::VectorXd::Zero(1));
  Dataset d;
  const double errors[3][2] = {{1.0, -1.0}, {3.0, 4.0}, {0.5, 0.5}};
  const char* patterns[] = {"random", "step", "triangle"};
  for (int run = 0; run < 3; ++run) {
    for (int i = 0; i < 2; ++i) {
      Sample s;
      s.time_s = i;
      s.fiber = 10.0 * i;
      s.length_mm = s.fiber + errors[run][i];
      s.load_n = run == 1 ? 2.04 : 1.2;
      d.append(s, run, patterns[run]);
    }
  }
  const Evaluation ev = evaluate(model, d);
  ASSERT_EQ(ev.targets.size(), 1u);
  const TargetEvaluation& t = ev.targets[0];
  EXPECT_EQ(t.unit, "mm");
  EXPECT_EQ(t.rows, 6u);
  EXPECT_NEAR(t.rmse, std::sqrt((1 + 1 + 9 + 16 + 0.25 + 0.25) / 6.0), 1e-12);
  ASSERT_EQ(t.by_group.size(), 3u);
  EXPECT_EQ(t.by_group[0].group, "step");  // the paper's order
  EXPECT_NEAR(t.by_group[0].rmse, std::sqrt(12.5), 1e-12);
  EXPECT_EQ(t.by_group[1].group, "triangle");
  EXPECT_NEAR(t.by_group[1].rmse, 0.5, 1e-12);
  EXPECT_EQ(t.by_group[2].group, "random");
  EXPECT_NEAR(t.by_group[2].rmse, 1.0, 1e-12);
  ASSERT_EQ(t.by_load.size(), 2u);
  EXPECT_EQ(t.by_load[0].group, "1.2");
  EXPECT_NEAR(t.by_load[0].rmse, std::sqrt(2.5 / 4.0), 1e-12);
  EXPECT_EQ(t.by_load[1].group, "2.0");
  EXPECT_NEAR(t.by_load[1].rmse, std::sqrt(12.5), 1e-12);
}

}  // namespace
}  // namespace pamctl::test
