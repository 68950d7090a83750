// Model files' provenance and training record (round trip, a malformed field, old files) and
// fine-tuning from a trained model (TrainSettings::init, `pamctl train --init`).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/neural_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "synthetic.hpp"

namespace pamctl::test {
namespace {

namespace fs = std::filesystem;

std::string slurp_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("pamctl_fine_tune_" + name)).string();
}

// A tiny LSTM on the synthetic muscle: a few hundred rows, seconds to train.
TrainSettings tiny_lstm() {
  TrainSettings s = TrainSettings::fast();
  s.hidden = {8};
  s.lookback = 10;
  s.epochs = 25;
  s.batch = 32;
  s.lr = 1e-2;
  s.lr_min = 1e-3;
  s.patience = 0;
  s.threads = 1;
  return s;
}

const Dataset& muscle() {
  static const Dataset d = muscle_data({1.2, 2.1}, 100, 5);  // 6 runs x 100 rows
  return d;
}

std::shared_ptr<const ModelEstimator> trained_lstm() {
  static const std::shared_ptr<const ModelEstimator> m =
      train_estimator(EstimatorKind::kLstm, muscle(), tiny_lstm());
  return m;
}

TEST(ModelFileProvenance, RoundTripsWithTheTrainingRecord) {
  auto model = train_estimator(EstimatorKind::kLinear, muscle(), tiny_lstm());
  Provenance p;
  p.pamctl_version = "0.1.0";
  p.command = quote_command_line({"pamctl", "train", "--model", "linear", "--data", "a b.csv"});
  p.inputs = {{"a b.csv", "data", 4321, 600}};
  p.created_utc = "2026-12-21T10:50:00Z";
  model->set_provenance(p);
  const std::string path = temp_path("linear.json");
  model->save(path);
  const auto back = load_estimator(path);
  const auto* m = dynamic_cast<const ModelEstimator*>(back.get());
  ASSERT_NE(m, nullptr);
  const Provenance& q = m->info().provenance;
  EXPECT_EQ(q.pamctl_version, p.pamctl_version);
  EXPECT_EQ(q.command, p.command);
  EXPECT_EQ(q.created_utc, p.created_utc);
  ASSERT_EQ(q.inputs.size(), 1u);
  EXPECT_EQ(q.inputs[0].path, "a b.csv");
  EXPECT_EQ(q.inputs[0].bytes, 4321);
  EXPECT_EQ(q.inputs[0].rows, 600);
  // The linear record has its rows and its fit RMSE (no validation split) in its unit.
  bool rows = false, fit = false;
  for (const auto& [k, v] : m->info().training) {
    rows = rows || (k == "rows" && v == "600");
    fit = fit || (k == "fit_rmse_mm" && std::stod(v) > 0.0 && std::stod(v) < 5.0);
  }
  EXPECT_TRUE(rows && fit);
  // Saving what was loaded keeps it.
  back->save(path);
  EXPECT_EQ(
      dynamic_cast<const ModelEstimator*>(load_estimator(path).get())->info().provenance.command,
      p.command);
  fs::remove(path);
}

TEST(ModelFileProvenance, AModelWithoutItHasNoneInItsFile) {
  auto model = train_estimator(EstimatorKind::kLinear, muscle(), tiny_lstm());
  const std::string path = temp_path("bare.json");
  model->save(path);
  EXPECT_EQ(slurp_file(path).find("provenance"), std::string::npos);
  fs::remove(path);
}

TEST(ModelFileProvenance, OldFilesLoadAndAMalformedOneNamesTheField) {
  // Files written before it (this one is in the fuzzer's corpus) and imports have none.
  const auto old =
      load_estimator(std::string(PAMCTL_TEST_DATA_DIR) + "/../fuzz/corpus/model_file/linear.json");
  EXPECT_TRUE(dynamic_cast<const ModelEstimator*>(old.get())->info().provenance.empty());

  auto model = train_estimator(EstimatorKind::kLinear, muscle(), tiny_lstm());
  const std::string path = temp_path("bad.json");
  model->save(path);
  auto doc = nlohmann::ordered_json::parse(slurp_file(path));
  for (const auto& [value, field] : std::vector<std::pair<nlohmann::ordered_json, std::string>>{
           {nlohmann::ordered_json::parse(R"({"command": ["pamctl"]})"), "provenance.command"},
           {nlohmann::ordered_json::parse(R"({"inputs": [{"path": "a", "rows": -1}]})"),
            "provenance.inputs[0].rows"},
           {nlohmann::ordered_json("text"), "provenance"}}) {
    doc["provenance"] = value;
    try {
      (void)parse_estimator(doc.dump(), "bad.json");
      ADD_FAILURE() << value.dump() << " was accepted";
    } catch (const ModelError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  }
  fs::remove(path);
}

// The validation loss of each epoch, through on_epoch.
std::vector<double> val_losses(const Dataset& data, TrainSettings s, TrainSummary* summary,
                               std::unique_ptr<ModelEstimator>* out = nullptr) {
  std::vector<double> losses;
  s.on_epoch = [&](const EpochProgress& e) { losses.push_back(e.val_loss); };
  auto m = train_estimator(EstimatorKind::kLstm, data, s, summary);
  if (out) *out = std::move(m);
  return losses;
}

TEST(FineTune, ZeroEpochsGiveBackTheSamePredictions) {
  const auto init = trained_lstm();
  TrainSettings s = tiny_lstm();
  s.init = init;
  s.epochs = 0;
  TrainSummary summary;
  const auto tuned = train_estimator(EstimatorKind::kLstm, muscle(), s, &summary);
  EXPECT_EQ(tuned->predict(muscle()), init->predict(muscle()));
  EXPECT_EQ(summary.epochs_run, 0);
  EXPECT_EQ(summary.best_epoch, 0);
  EXPECT_TRUE(std::isfinite(summary.init_val_rmse));
  EXPECT_DOUBLE_EQ(summary.best_val_rmse, summary.init_val_rmse);
  // The normalisation is the init model's.
  EXPECT_EQ(tuned->info().preprocessing.input_mean, init->info().preprocessing.input_mean);
  EXPECT_EQ(tuned->info().preprocessing.target_std, init->info().preprocessing.target_std);
}

TEST(FineTune, StartsFromTheModelsValidationLossAndNeverEndsWorse) {
  const auto init = trained_lstm();
  // New data: other loads, as closed-loop calibration runs would add.
  const Dataset more = muscle_data({1.7, 2.6}, 100, 6);
  TrainSettings fresh = tiny_lstm();
  fresh.epochs = 3;
  TrainSummary fresh_summary;
  const auto fresh_losses = val_losses(more, fresh, &fresh_summary);
  TrainSettings tune = fresh;
  tune.init = init;
  tune.lr = 1e-3;
  tune.lr_min = 1e-4;
  TrainSummary tuned_summary;
  std::unique_ptr<ModelEstimator> tuned;
  const auto tuned_losses = val_losses(more, tune, &tuned_summary, &tuned);
  ASSERT_EQ(fresh_losses.size(), 3u);
  ASSERT_EQ(tuned_losses.size(), 3u);
  std::printf("first epoch val loss: fresh %.4f, fine-tuned %.4f (init %.4f mm RMSE)\n",
              fresh_losses[0], tuned_losses[0], tuned_summary.init_val_rmse);
  EXPECT_LT(tuned_losses[0], 0.25 * fresh_losses[0]);
  EXPECT_LE(tuned_summary.best_val_rmse, tuned_summary.init_val_rmse);
  // The record says where it started.
  bool start = false, init_rmse = false;
  for (const auto& [k, v] : tuned->info().training) {
    start = start || k == "start";
    init_rmse = init_rmse || k == "init_val_rmse_mm";
  }
  EXPECT_TRUE(start && init_rmse);
}

TEST(FineTune, AMismatchNamesTheField) {
  const auto init = trained_lstm();
  auto expect_field = [&](TrainSettings s, EstimatorKind kind, const std::string& field) {
    s.init = init;
    try {
      train_estimator(kind, muscle(), s);
      ADD_FAILURE() << field << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  TrainSettings s = tiny_lstm();
  s.hidden = {16};
  expect_field(s, EstimatorKind::kLstm, "TrainSettings.hidden");
  s = tiny_lstm();
  s.lookback = 12;
  expect_field(s, EstimatorKind::kLstm, "TrainSettings.lookback");
  s = tiny_lstm();
  s.inputs = {"fiber", "pressure_kpa"};  // the same columns in another order
  expect_field(s, EstimatorKind::kLstm, "TrainSettings.inputs");
  expect_field(tiny_lstm(), EstimatorKind::kMlp, "TrainSettings.init");
  expect_field(tiny_lstm(), EstimatorKind::kLinear, "TrainSettings.init");
  // take_architecture_from() makes any settings compatible.
  TrainSettings t = TrainSettings::paper();
  t.take_architecture_from(*init);
  t.init = init;
  t.epochs = 0;
  EXPECT_NO_THROW(t.validate());
  // A linear model has nothing to start from.
  s = tiny_lstm();
  s.init = train_estimator(EstimatorKind::kLinear, muscle(), tiny_lstm());
  try {
    s.validate();
    ADD_FAILURE() << "a linear init was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "TrainSettings.init");
  }
}

TEST(FineTune, DataAtAnotherRateIsRefused) {
  Dataset fast = muscle();
  for (double& t : fast.numeric("time_s")) t *= 0.5;  // 20 Hz
  TrainSettings s = tiny_lstm();
  s.init = trained_lstm();
  EXPECT_THROW(train_estimator(EstimatorKind::kLstm, fast, s), DataError);
}

}  // namespace
}  // namespace pamctl::test
