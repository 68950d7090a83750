// The one suite every estimator kind runs: streaming equals offline, no allocation per update,
// non-finite inputs, reset, save/load round trip and broken model files.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/linear_estimator.hpp>
#include <pamctl/estimators/neural_estimator.hpp>
#include <pamctl/estimators/nn.hpp>
#include <pamctl/estimators/training.hpp>
#include <sstream>
#include <string>

#include "alloc_counter.hpp"
#include "estimator_cases.hpp"
#include "synthetic.hpp"

namespace pamctl::test {
namespace {

namespace fs = std::filesystem;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// Streams every run of `data` through `e` (reset between runs) and returns the estimates of
// every target, as predict_targets() lays them out.
std::vector<std::vector<double>> stream(Estimator& e, const Dataset& data,
                                        std::vector<Status>* statuses = nullptr) {
  const auto names = e.input_names();
  const std::size_t n_out = e.target_names().size();
  std::vector<std::vector<double>> out(n_out, std::vector<double>(data.rows()));
  std::vector<double> x(names.size()), y(n_out);
  for (const RunRange& run : data.runs()) {
    e.reset();
    for (std::size_t r = run.begin; r < run.end; ++r) {
      for (std::size_t i = 0; i < names.size(); ++i) x[i] = data.numeric(names[i])[r];
      const Estimate est = e.update(x.data(), x.size(), y.data());
      if (statuses != nullptr) statuses->push_back(est.status);
      EXPECT_EQ(est.length_mm, y[0]);
      for (std::size_t t = 0; t < n_out; ++t) out[t][r] = y[t];
    }
  }
  return out;
}

class EstimatorSuite : public ::testing::TestWithParam<EstimatorCase> {
 protected:
  void SetUp() override {
    train_ = GetParam().train_data();
    test_ = GetParam().test_data();
    model_ = GetParam().make(train_);
    ASSERT_NE(model_, nullptr);
    dir_ = fs::temp_directory_path() /
           ("pamctl_est_" + GetParam().name + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // An identical, independent copy of the model (through its file; training twice need not
  // be bit-identical).
  std::unique_ptr<Estimator> twin() const {
    const std::string file = path("twin.json");
    model_->save(file);
    return load_estimator(file);
  }

  Dataset train_, test_;
  std::unique_ptr<Estimator> model_;
  fs::path dir_;
};

TEST_P(EstimatorSuite, KindAndNamesAreReported) {
  EXPECT_EQ(model_->kind(), GetParam().name);
  EXPECT_EQ(model_->input_names(), GetParam().inputs);
  EXPECT_EQ(model_->target_names(), GetParam().targets);
  EXPECT_EQ(model_->lookback(), GetParam().lookback);
}

TEST_P(EstimatorSuite, StreamingEqualsOfflinePredict) {
  const auto offline = model_->predict_targets(test_);
  const auto online = stream(*model_, test_);
  ASSERT_EQ(offline.size(), online.size());
  for (std::size_t t = 0; t < offline.size(); ++t) {
    ASSERT_EQ(offline[t].size(), test_.rows());
    double scale = 1.0;
    for (double v : offline[t]) scale = std::max(scale, std::abs(v));
    for (std::size_t r = 0; r < test_.rows(); ++r)
      ASSERT_NEAR(online[t][r], offline[t][r], 1e-5 * scale) << "target " << t << " row " << r;
  }
  EXPECT_EQ(model_->predict(test_), offline[0]);
}

TEST_P(EstimatorSuite, SampleOverloadMapsTheDefaultColumns) {
  if (model_->input_names() != std::vector<std::string>{col::kPressure, col::kFiber} &&
      model_->kind() != "truth")
    GTEST_SKIP() << "inputs are not Sample fields";
  const auto offline = model_->predict(test_);
  const RunRange run = test_.runs().front();
  model_->reset();
  for (std::size_t r = run.begin; r < run.end; ++r) {
    const Estimate e = model_->update(test_.sample(r));
    ASSERT_TRUE(is_usable(e.status));
    ASSERT_NEAR(e.length_mm, offline[r], 1e-5 * std::abs(offline[r])) << "row " << r;
  }
}

TEST_P(EstimatorSuite, WarmsUpThenReportsOk) {
  std::vector<Status> statuses;
  stream(*model_, test_, &statuses);
  const std::size_t warm = GetParam().warm_up;
  const RunRange run = test_.runs().front();
  for (std::size_t i = 0; i < run.size(); ++i)
    ASSERT_EQ(statuses[i], i + 1 < warm ? Status::kWarmingUp : Status::kOk) << "sample " << i;
}

TEST_P(EstimatorSuite, UpdateNeverAllocates) {
  const auto names = model_->input_names();
  std::vector<double> x(names.size()), y(model_->target_names().size());
  const RunRange run = test_.runs().front();
  auto feed = [&](std::size_t r) {
    for (std::size_t i = 0; i < names.size(); ++i) x[i] = test_.numeric(names[i])[r];
    return model_->update(x.data(), x.size(), y.data());
  };
  feed(run.begin);  // a first call may touch lazily created state; none should exist
  std::size_t allocated = 0;
  {
    CountAllocations guard;
    model_->reset();
    for (std::size_t r = run.begin; r < run.end; ++r) (void)feed(r);
    x[0] = std::nan("");
    (void)model_->update(x.data(), x.size(), y.data());
    (void)model_->update(test_.sample(run.begin));
    allocated = guard.count();
  }
  EXPECT_EQ(allocated, 0u);
  // The counter works: an allocation inside the guard is seen.
  CountAllocations guard;
  auto* p = new std::vector<double>(100);
  delete p;
  const std::size_t after_new = guard.count();
  EXPECT_GT(after_new, 0u);
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  // malloc (what Eigen uses) is seen too.
  void* volatile m = std::malloc(64);
  std::free(m);
  EXPECT_GT(guard.count(), after_new);
#endif
}

TEST_P(EstimatorSuite, NonFiniteInputHoldsTheLastEstimateAndDoesNotPoisonTheWindow) {
  const auto names = model_->input_names();
  const std::size_t n_out = model_->target_names().size();
  std::vector<double> x(names.size()), y(n_out), y_ref(n_out);
  const RunRange run = test_.runs().front();
  auto copy = twin();
  model_->reset();
  copy->reset();
  for (std::size_t r = run.begin; r < run.end; ++r) {
    for (std::size_t i = 0; i < names.size(); ++i) x[i] = test_.numeric(names[i])[r];
    const Estimate ref = copy->update(x.data(), x.size(), y_ref.data());
    const Estimate got = model_->update(x.data(), x.size(), y.data());
    ASSERT_EQ(got.length_mm, ref.length_mm) << "row " << r;
    if ((r - run.begin) % 7 == 3) {
      for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
        for (std::size_t i = 0; i < names.size(); ++i) {
          std::vector<double> xb = x;
          xb[i] = bad;
          const Estimate held = model_->update(xb.data(), xb.size(), y.data());
          ASSERT_EQ(held.status, Status::kInvalidInput);
          ASSERT_TRUE(std::isfinite(held.length_mm));
          ASSERT_EQ(held.length_mm, ref.length_mm);
          for (std::size_t t = 0; t < n_out; ++t) ASSERT_EQ(y[t], y_ref[t]);
        }
      }
    }
  }
  // A wrong input count is refused the same way.
  EXPECT_EQ(model_->update(x.data(), x.size() + 1, nullptr).status, Status::kInvalidInput);
  EXPECT_EQ(model_->update(nullptr, x.size(), nullptr).status, Status::kInvalidInput);
}

TEST_P(EstimatorSuite, OfflinePredictHoldsOverNonFiniteRows) {
  Dataset d = test_;
  const std::string first = model_->input_names()[0];
  std::vector<double> col = d.numeric(first);
  const RunRange run = d.runs().front();
  col[run.begin + 5] = std::nan("");
  d.set_numeric(first, col);
  const auto est = model_->predict(d);
  EXPECT_EQ(est[run.begin + 5], est[run.begin + 4]);
  EXPECT_EQ(stream(*model_, d)[0], est);
}

TEST_P(EstimatorSuite, ResetStartsANewRun) {
  const auto runs = test_.runs();
  ASSERT_GE(runs.size(), 2u);
  const Dataset second = test_.slice(runs[1].begin, runs[1].end);
  auto fresh = twin();
  const auto expected = stream(*fresh, second);
  stream(*model_, test_.slice(runs[0].begin, runs[0].end));
  // stream() resets before the run.
  const auto got = stream(*model_, second);
  EXPECT_EQ(got, expected);
}

TEST_P(EstimatorSuite, SaveLoadRoundTripGivesEqualOutputs) {
  const std::string file = path("model.json");
  model_->save(file);
  const auto loaded = load_estimator(file);
  ASSERT_NE(loaded, nullptr);
  EXPECT_EQ(loaded->kind(), model_->kind());
  EXPECT_EQ(loaded->input_names(), model_->input_names());
  EXPECT_EQ(loaded->target_names(), model_->target_names());
  EXPECT_EQ(loaded->lookback(), model_->lookback());
  EXPECT_EQ(loaded->predict_targets(test_), model_->predict_targets(test_));
  // Saving the loaded model reproduces the file byte for byte.
  loaded->save(path("again.json"));
  EXPECT_EQ(read_text(path("again.json")), read_text(file));
}

// Each broken file gives a ModelError whose message names the file and the field.
TEST_P(EstimatorSuite, BrokenModelFilesNameTheField) {
  if (!GetParam().has_model_fields) GTEST_SKIP() << "no weights or preprocessing";
  const std::string good = path("good.json");
  model_->save(good);
  const std::string text = read_text(good);
  const auto doc = nlohmann::ordered_json::parse(text);
  struct Case {
    std::string what;
    std::function<std::string()> make;
    std::string field;  // expected substring of ModelError::field()
  };
  auto mutate = [&](const std::function<void(nlohmann::ordered_json&)>& f) {
    auto j = doc;
    f(j);
    return j.dump();
  };
  const std::vector<Case> cases = {
      {"wrong version", [&] { return mutate([](auto& j) { j["version"] = 99; }); }, "version"},
      {"wrong format", [&] { return mutate([](auto& j) { j["format"] = "onnx"; }); }, "format"},
      {"missing lookback", [&] { return mutate([](auto& j) { j.erase("lookback"); }); },
       "lookback"},
      {"missing inputs", [&] { return mutate([](auto& j) { j.erase("inputs"); }); }, "inputs"},
      {"missing target_std",
       [&] { return mutate([](auto& j) { j["preprocessing"].erase("target_std"); }); },
       "preprocessing.target_std"},
      {"zero input_std",
       [&] { return mutate([](auto& j) { j["preprocessing"]["input_std"][0] = 0.0; }); },
       "preprocessing.input_std[0]"},
      {"missing weights", [&] { return mutate([](auto& j) { j.erase("weights"); }); }, "weights"},
      {"negative sample period",
       [&] { return mutate([](auto& j) { j["sample_period_s"] = -0.1; }); }, "sample_period_s"},
      {"sample period as text",
       [&] { return mutate([](auto& j) { j["sample_period_s"] = "0.1"; }); }, "sample_period_s"},
      {"wrong shape",
       [&] {
         return mutate([](auto& j) {
           auto& w = j["weights"][0];
           w["shape"][0] = w["shape"][0].template get<int>() + 1;
         });
       },
       "weights[0]"},
      {"wrong declared shape, values resized to match",
       [&] {
         return mutate([](auto& j) {
           auto& w = j["weights"][0];
           w["shape"] = {static_cast<int>(w["values"].size()) + 1};
           w["values"].push_back(0.5);
         });
       },
       "weights"},
      {"non-finite weight",
       [&] { return mutate([](auto& j) { j["weights"][0]["values"][0] = 1e39; }); }, "weights[0]"},
      {"missing tensor",
       [&] { return mutate([](auto& j) { j["weights"].erase(j["weights"].size() - 1); }); },
       "weights"},
      {"truncated file", [&] { return text.substr(0, text.size() / 2); }, ""},
      {"empty file", [&] { return std::string(); }, ""},
  };
  for (const auto& c : cases) {
    const std::string bad = path("bad.json");
    write_text(bad, c.make());
    try {
      (void)load_estimator(bad);
      ADD_FAILURE() << c.what << ": loaded without error";
    } catch (const ModelError& e) {
      EXPECT_EQ(e.file(), bad) << c.what;
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << c.what << ": " << e.what();
      EXPECT_NE(e.field().find(c.field), std::string::npos)
          << c.what << ": field '" << e.field() << "', message: " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << c.what << ": not a ModelError: " << e.what();
    }
  }
}

// The file's architecture block holds exactly the type, the keys NetworkSpec's field list gives
// this kind and a note; each of those keys, missing or mistyped, is refused naming its path.
TEST_P(EstimatorSuite, ArchitectureBlockComesFromTheFieldList) {
  if (!GetParam().has_model_fields) GTEST_SKIP() << "no architecture";
  const std::string good = path("good.json");
  model_->save(good);
  const auto doc = nlohmann::ordered_json::parse(read_text(good));
  const std::string bad = path("bad.json");
  auto refusal = [&](const nlohmann::ordered_json& j) -> std::string {
    write_text(bad, j.dump());
    try {
      (void)load_estimator(bad);
    } catch (const ModelError& e) {
      EXPECT_EQ(e.file(), bad);
      return e.field() + " | " + e.what();
    }
    return "loaded";
  };
  std::vector<std::string> keys;
  for (const auto& [k, v] : doc["architecture"].items()) keys.push_back(k);
  auto wrong_type = doc;
  wrong_type["architecture"]["type"] = "gru";
  EXPECT_EQ(refusal(wrong_type).substr(0, 20), "architecture.type | ");
  auto no_block = doc;
  no_block.erase("architecture");
  EXPECT_EQ(refusal(no_block).substr(0, 15), "architecture | ");
  const auto* neural = dynamic_cast<const NeuralEstimator*>(model_.get());
  if (neural == nullptr) {
    EXPECT_EQ(keys, (std::vector<std::string>{"type", "equation"}));
    return;
  }
  const nn::NetworkSpec& spec = neural->network().spec();
  std::vector<std::string> listed = {"type"};
  nn::NetworkSpec::fields().for_each([&](const auto& f) {
    if (!f.json_in(spec)) return;
    const std::string key = std::string(f.json_key).substr(std::string("architecture.").size());
    listed.push_back(key);
    auto missing = doc;
    missing["architecture"].erase(key);
    EXPECT_EQ(refusal(missing), std::string(f.json_key) + " | " + bad + ": field '" + f.json_key +
                                    "': missing field");
    auto mistyped = doc;
    mistyped["architecture"][key] = nlohmann::ordered_json::object();
    EXPECT_EQ(refusal(mistyped).rfind(f.json_key, 0), 0U) << key;
  });
  listed.push_back("output");
  EXPECT_EQ(keys, listed);
  // An LSTM has its gate activation, an MLP not; BatchNorm's epsilon is PyTorch's only.
  EXPECT_EQ(doc["architecture"].contains("recurrent_activation"), GetParam().name == "lstm");
  auto eps = doc;
  eps["architecture"]["batchnorm_eps"] = 1e-3;
  EXPECT_EQ(refusal(eps), "architecture.batchnorm_eps | " + bad +
                              ": field 'architecture.batchnorm_eps': expected 1e-05 (fold other "
                              "epsilons into bn.running_var), found 0.001");
  auto hidden = doc;
  hidden["architecture"]["hidden"] = {6, 0};
  EXPECT_EQ(refusal(hidden).rfind("architecture.hidden[1] | ", 0), 0U) << refusal(hidden);
}

// The training record: the keys of TrainSummary's field list for the kind, then the training
// options' (neural), as text.
TEST_P(EstimatorSuite, TrainingRecordComesFromTheFieldLists) {
  if (!GetParam().has_model_fields) GTEST_SKIP() << "not trained";
  const auto& record = dynamic_cast<const ModelEstimator&>(*model_).info().training;
  std::vector<std::string> keys;
  for (const auto& [k, v] : record) keys.push_back(k);
  const std::string u = "_" + unit_from_name(GetParam().targets.front());
  auto value = [&](const std::string& key) {
    for (const auto& [k, v] : record)
      if (k == key) return v;
    return std::string("(none)");
  };
  EXPECT_EQ(value("rows"), std::to_string(train_.rows()));
  EXPECT_EQ(value("runs"), std::to_string(train_.runs().size()));
  if (GetParam().name == "linear") {
    EXPECT_EQ(keys, (std::vector<std::string>{"rows", "runs", "method", "fit_rmse" + u}));
    EXPECT_GT(std::stod(value("fit_rmse" + u)), 0.0);
    return;
  }
  EXPECT_EQ(keys,
            (std::vector<std::string>{"rows", "windows", "runs", "epochs_run", "best_epoch",
                                      "best_val_loss", "best_val_rmse" + u, "interrupted", "epochs",
                                      "batch", "lr", "val_split", "lr_schedule", "seed"}));
  const TrainSettings s = tiny_settings();
  EXPECT_EQ(value("epochs"), std::to_string(s.epochs));
  EXPECT_EQ(value("epochs_run"), std::to_string(s.epochs));
  EXPECT_EQ(value("batch"), std::to_string(s.batch));
  EXPECT_EQ(value("lr"), "0.002");
  EXPECT_EQ(value("val_split"), "0.1");
  EXPECT_EQ(value("lr_schedule"), "cosine");
  EXPECT_EQ(value("seed"), std::to_string(s.seed));
  EXPECT_EQ(value("interrupted"), "false");
}

INSTANTIATE_TEST_SUITE_P(AllKinds, EstimatorSuite, ::testing::ValuesIn(all_cases()),
                         [](const auto& info) { return info.param.label; });

TEST(LoadEstimator, MissingFileIsAnIoError) {
  EXPECT_THROW((void)load_estimator("/nonexistent/model.json"), IoError);
}

TEST(LoadEstimator, UnknownKindIsRefused) {
  try {
    (void)parse_estimator(R"({"format": "pamctl-model", "version": 1, "kind": "gru"})", "m.json");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "kind");
  }
}

}  // namespace
}  // namespace pamctl::test
