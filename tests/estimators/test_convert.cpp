// Imported models reproduce the source framework: convert.py turns the committed PyTorch
// state_dicts and the Keras weight list into model files, which are loaded here and must give
// the outputs PyTorch (or the independent numpy reference of Keras) gave, to 1e-5.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/neural_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <sstream>
#include <string>

namespace pamctl::test {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(PAMCTL_TEST_DATA_DIR) + "/estimators/";
const std::string kConvert = std::string(PAMCTL_SOURCE_DIR) + "/bindings/python/pamctl/convert.py";

struct Golden {
  std::size_t lookback = 0, inputs = 0, outputs = 0;
  std::vector<std::vector<float>> windows;
  std::vector<std::vector<double>> expected;
};

Golden read_golden(const std::string& name) {
  std::ifstream in(kData + name + ".json");
  const auto j = nlohmann::json::parse(in);
  Golden g;
  g.lookback = j["lookback"];
  g.inputs = j["inputs"];
  g.outputs = j["outputs"];
  for (const auto& w : j["windows"]) g.windows.push_back(w.get<std::vector<float>>());
  for (const auto& e : j["expected"]) g.expected.push_back(e.get<std::vector<double>>());
  return g;
}

class Convert : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pamctl_convert_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string convert(const std::string& args, const std::string& out) const {
    const std::string path = (dir_ / out).string();
    const std::string cmd = "/usr/bin/python3 " + kConvert + " " + args + " --out " + path;
    const int status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
    return path;
  }

  // Compares the loaded model's network and its streaming update() with the golden outputs.
  void expect_matches(const std::string& model_path, const Golden& g, double tol) const {
    const auto est = load_estimator(model_path);
    auto* neural = dynamic_cast<NeuralEstimator*>(est.get());
    ASSERT_NE(neural, nullptr);
    auto ws = neural->network().make_workspace();
    std::vector<float> out(g.outputs);
    std::vector<double> y(g.outputs);
    for (std::size_t k = 0; k < g.windows.size(); ++k) {
      neural->network().infer(g.windows[k].data(), out.data(), *ws);
      for (std::size_t t = 0; t < g.outputs; ++t)
        EXPECT_NEAR(out[t], g.expected[k][t], tol * std::max(1.0, std::abs(g.expected[k][t])))
            << "window " << k << " output " << t;
      // The whole estimator: identity normalisation and filter, so feeding the window's rows
      // as raw inputs gives the same output after the last one.
      est->reset();
      std::vector<double> x(g.inputs);
      for (std::size_t r = 0; r < g.lookback; ++r) {
        for (std::size_t i = 0; i < g.inputs; ++i) x[i] = g.windows[k][r * g.inputs + i];
        (void)est->update(x.data(), x.size(), y.data());
      }
      for (std::size_t t = 0; t < g.outputs; ++t)
        EXPECT_NEAR(y[t], g.expected[k][t], tol * std::max(1.0, std::abs(g.expected[k][t])));
    }
  }

  fs::path dir_;
};

TEST_F(Convert, PyTorchPaperLstmWithMultiLayerModulesMatchesPyTorch) {
  const Golden g = read_golden("torch_lstm");
  const std::string m =
      convert("torch " + kData + "torch_lstm.npz --lookback 6 --targets " + "length_mm,force_n",
              "torch_lstm.json");
  expect_matches(m, g, 1e-5);
}

TEST_F(Convert, PyTorchMlpMatchesPyTorch) {
  const Golden g = read_golden("torch_mlp");
  const std::string m =
      convert("torch " + kData + "torch_mlp.npz --targets length_mm,force_n", "torch_mlp.json");
  expect_matches(m, g, 1e-5);
}

TEST_F(Convert, KerasLstmMatchesTheNumpyReferenceOfKeras) {
  const Golden g = read_golden("keras_lstm");
  const std::string m = convert(
      "keras " + kData + "keras_lstm.npz --config " + kData + "keras_lstm_config.json --lookback 7",
      "keras_lstm.json");
  expect_matches(m, g, 1e-5);
}

// The failure importers are known for: a num_layers > 1 LSTM whose upper layers are dropped.
// Such a model loads only if its architecture is edited to match, and then the golden
// comparison sees it: the test above cannot pass with a skipped layer.
TEST_F(Convert, ASkippedLstmLayerIsCaught) {
  const Golden g = read_golden("torch_lstm");
  const std::string m =
      convert("torch " + kData + "torch_lstm.npz --lookback 6 --targets " + "length_mm,force_n",
              "torch_lstm.json");
  std::ifstream in(m);
  auto doc = nlohmann::ordered_json::parse(in);
  auto& w = doc["weights"];
  for (std::size_t i = w.size(); i-- > 0;)
    if (w[i]["name"].get<std::string>().rfind("lstm.2.", 0) == 0) w.erase(i);
  const std::string skipped = (dir_ / "skipped.json").string();
  std::ofstream(skipped) << doc.dump();
  try {
    (void)load_estimator(skipped);
    FAIL() << "a model missing layer 2 loaded";
  } catch (const ModelError& e) {
    EXPECT_NE(e.field().find("lstm.2"), std::string::npos) << e.what();
  }
  doc["architecture"]["hidden"] = {8, 8};
  std::ofstream(skipped, std::ios::trunc) << doc.dump();
  const auto est = load_estimator(skipped);
  auto* neural = dynamic_cast<NeuralEstimator*>(est.get());
  ASSERT_NE(neural, nullptr);
  auto ws = neural->network().make_workspace();
  double worst = 0.0;
  std::vector<float> out(g.outputs);
  for (std::size_t k = 0; k < g.windows.size(); ++k) {
    neural->network().infer(g.windows[k].data(), out.data(), *ws);
    for (std::size_t t = 0; t < g.outputs; ++t)
      worst = std::max(worst, std::abs(out[t] - g.expected[k][t]));
  }
  EXPECT_GT(worst, 1e-3) << "dropping a layer went unnoticed by the comparison";
}

TEST_F(Convert, ConverterRefusesWithExitCode2) {
  const std::string cmd = "/usr/bin/python3 " + kConvert + " torch " + kData +
                          "torch_lstm.npz --out " + (dir_ / "x.json").string() + " 2>/dev/null";
  const int status = std::system(cmd.c_str());  // no --lookback for an LSTM
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2);
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
}

}  // namespace
}  // namespace pamctl::test
