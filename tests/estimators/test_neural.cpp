// MLP and LSTM estimators beyond the shared suite: they learn hysteresis a static fit cannot,
// training can be stopped, evaluation skips the warm-up rows, imported files are checked.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <pamctl/error.hpp>
#include <pamctl/estimators/evaluation.hpp>
#include <pamctl/estimators/neural_estimator.hpp>
#include <pamctl/estimators/training.hpp>

#include "synthetic.hpp"

namespace pamctl::test {
namespace {

TrainSettings small_lstm() {
  TrainSettings s = TrainSettings::fast();
  s.inputs = kSynthInputs;
  s.targets = kSynthTargets;
  s.filter_window = 1;
  s.hidden = {32};
  s.lookback = 24;
  s.epochs = 60;
  s.batch = 32;
  s.lr = 1e-2;
  s.lr_min = 1e-3;
  s.patience = 0;
  s.threads = 1;
  return s;
}

// A 3-input, 2-output system whose outputs are play operators (hysteresis): the LSTM, which
// sees the history, must clearly beat the static linear fit on new runs.
TEST(NeuralEstimator, LstmLearnsHysteresisALinearFitCannot) {
  const Dataset train = play_system_data(16, 150, 21);
  const Dataset test = play_system_data(3, 150, 22);
  const TrainSettings s = small_lstm();
  const auto lstm = train_estimator(EstimatorKind::kLstm, train, s);
  const auto linear = train_estimator(EstimatorKind::kLinear, train, s);
  const Evaluation el = evaluate(*lstm, test);
  const Evaluation ei = evaluate(*linear, test);
  ASSERT_EQ(el.targets.size(), 2u);
  for (std::size_t t = 0; t < 2; ++t) {
    SCOPED_TRACE(el.targets[t].name);
    std::printf("%s: lstm %.4f, linear %.4f\n", el.targets[t].name.c_str(), el.targets[t].rmse,
                ei.targets[t].rmse);
    EXPECT_LT(el.targets[t].rmse, 0.6 * ei.targets[t].rmse)
        << "lstm " << el.targets[t].rmse << " vs linear " << ei.targets[t].rmse;
  }
}

TEST(NeuralEstimator, RaisingStopKeepsTheBestWeightsSoFar) {
  const Dataset train = play_system_data(3, 60, 23);
  TrainSettings s = small_lstm();
  s.epochs = 1000;
  std::atomic<bool> stop{false};
  int epochs_seen = 0;
  s.stop = &stop;
  s.on_epoch = [&](const EpochProgress& e) {
    epochs_seen = e.epoch;
    EXPECT_EQ(e.epochs, 1000);
    EXPECT_GE(e.val_rmse, 0.0);
    if (e.epoch == 2) stop = true;
  };
  TrainSummary summary;
  const auto model = train_estimator(EstimatorKind::kLstm, train, s, &summary);
  EXPECT_TRUE(summary.interrupted);
  EXPECT_LE(summary.epochs_run, 3);
  EXPECT_GE(summary.best_epoch, 1);
  EXPECT_LE(epochs_seen, 3);
  // The model is usable.
  const auto est = model->predict(train);
  for (double v : est) ASSERT_TRUE(std::isfinite(v));
}

TEST(Evaluate, SkipsTheFirstLookbackMinusOneRowsOfEachRun) {
  const Dataset train = play_system_data(2, 40, 24);
  TrainSettings s = small_lstm();
  s.lookback = 7;
  s.epochs = 1;
  const auto model = train_estimator(EstimatorKind::kLstm, train, s);
  const Evaluation ev = evaluate(*model, train);
  EXPECT_EQ(ev.excluded_per_run, 6u);
  EXPECT_EQ(ev.targets[0].rows, 2u * (40u - 6u));
  // The same number by hand from predict_targets.
  const auto est = model->predict_targets(train);
  double sum2 = 0.0;
  for (const RunRange& run : train.runs())
    for (std::size_t r = run.begin + 6; r < run.end; ++r) {
      const double e = est[0][r] - train.numeric("y1_mm")[r];
      sum2 += e * e;
    }
  EXPECT_NEAR(ev.targets[0].rmse, std::sqrt(sum2 / 68.0), 1e-9);
}

TEST(NeuralEstimator, MismatchedNetworkAndInfoAreRefused) {
  ModelInfo info;
  info.kind = "lstm";
  info.inputs = signals_from_names({"pressure_kpa", "fiber"});
  info.targets = signals_from_names({"length_mm"});
  info.preprocessing = {1, {0, 0}, {1, 1}, {0}, {1}, {}, {}, 0.0};
  info.lookback = 4;
  nn::NetworkSpec spec;
  spec.hidden = {4};
  spec.lookback = 5;
  try {
    NeuralEstimator e(info, nn::Network(spec, 1));
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "lookback");
  }
  spec.lookback = 4;
  spec.inputs = 3;
  EXPECT_THROW(NeuralEstimator(info, nn::Network(spec, 1)), ModelError);
  spec.inputs = 2;
  info.kind = "mlp";
  EXPECT_THROW(NeuralEstimator(info, nn::Network(spec, 1)), ModelError);
}

}  // namespace
}  // namespace pamctl::test
