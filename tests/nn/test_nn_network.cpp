// Network construction, parameters and inference against a plain-loop reference written here
// from the equations in nn.hpp (independent of the Eigen kernels).
#include <gtest/gtest.h>

#include <cmath>
#include <pamctl/error.hpp>
#include <pamctl/estimators/nn.hpp>
#include <random>
#include <vector>

namespace pamctl::nn {
namespace {

const Tensor& find(const std::vector<Tensor>& ts, const std::string& name) {
  for (const Tensor& t : ts)
    if (t.name == name) return t;
  throw std::runtime_error("no tensor " + name);
}

double sigmoid(double x, bool hard) {
  if (hard) return std::min(1.0, std::max(0.0, 0.2 * x + 0.5));
  return 1.0 / (1.0 + std::exp(-x));
}

// Reference forward of one window in double with plain loops.
std::vector<double> reference(const NetworkSpec& spec, const std::vector<Tensor>& ts,
                              const float* window) {
  const int steps = spec.lookback;
  const bool hard = spec.recurrent_activation == "hard_sigmoid";
  std::vector<std::vector<double>> seq(steps, std::vector<double>(spec.inputs));
  for (int t = 0; t < steps; ++t)
    for (int i = 0; i < spec.inputs; ++i) seq[t][i] = window[t * spec.inputs + i];
  for (std::size_t l = 0; l < spec.hidden.size(); ++l) {
    const int h = spec.hidden[l];
    const int d = static_cast<int>(seq[0].size());
    std::vector<std::vector<double>> next(steps, std::vector<double>(h));
    if (spec.arch == Arch::kLstm) {
      const auto& wi = find(ts, "lstm." + std::to_string(l) + ".weight_ih").values;
      const auto& wh = find(ts, "lstm." + std::to_string(l) + ".weight_hh").values;
      const auto& b = find(ts, "lstm." + std::to_string(l) + ".bias").values;
      std::vector<double> hp(h, 0.0), cp(h, 0.0);
      for (int t = 0; t < steps; ++t) {
        std::vector<double> z(4 * h);
        for (int r = 0; r < 4 * h; ++r) {
          double s = b[r];
          for (int k = 0; k < d; ++k) s += wi[r * d + k] * seq[t][k];
          for (int k = 0; k < h; ++k) s += wh[r * h + k] * hp[k];
          z[r] = s;
        }
        for (int u = 0; u < h; ++u) {
          const double ig = sigmoid(z[u], hard), fg = sigmoid(z[h + u], hard);
          const double gg = std::tanh(z[2 * h + u]), og = sigmoid(z[3 * h + u], hard);
          cp[u] = fg * cp[u] + ig * gg;
          hp[u] = og * std::tanh(cp[u]);
        }
        next[t] = hp;
      }
    } else {
      const auto& w = find(ts, "dense." + std::to_string(l) + ".weight").values;
      const auto& b = find(ts, "dense." + std::to_string(l) + ".bias").values;
      for (int t = 0; t < steps; ++t)
        for (int u = 0; u < h; ++u) {
          double s = b[u];
          for (int k = 0; k < d; ++k) s += w[u * d + k] * seq[t][k];
          next[t][u] = std::tanh(s);
        }
    }
    seq = next;
  }
  std::vector<double> f = seq.back();
  const int h = static_cast<int>(f.size());
  if (spec.batchnorm) {
    const auto& g = find(ts, "bn.weight").values;
    const auto& b = find(ts, "bn.bias").values;
    const auto& m = find(ts, "bn.running_mean").values;
    const auto& v = find(ts, "bn.running_var").values;
    for (int u = 0; u < h; ++u) f[u] = g[u] * (f[u] - m[u]) / std::sqrt(v[u] + 1e-5) + b[u];
  }
  if (spec.prelu) {
    const auto& a = find(ts, "prelu.alpha").values;
    for (int u = 0; u < h; ++u) f[u] = f[u] > 0 ? f[u] : a[u] * f[u];
  }
  const auto& w = find(ts, "out.weight").values;
  const auto& b = find(ts, "out.bias").values;
  std::vector<double> out(spec.outputs);
  for (int o = 0; o < spec.outputs; ++o) {
    double s = b[o];
    for (int u = 0; u < h; ++u) s += w[o * h + u] * f[u];
    out[o] = s;
  }
  return out;
}

// Randomises BN statistics and PReLU so that the test exercises them (defaults are identity-ish).
void perturb_buffers(Network& net, std::uint64_t seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  auto ts = net.parameters();
  for (Tensor& t : ts) {
    if (t.name == "bn.running_var")
      for (float& v : t.values) v = 0.5f + (u(rng) + 0.5f);
    else if (t.name == "bn.running_mean" || t.name == "bn.bias" || t.name == "prelu.alpha")
      for (float& v : t.values) v = u(rng);
    else if (t.name == "bn.weight")
      for (float& v : t.values) v = 1.0f + u(rng);
  }
  net.set_parameters(ts);
}

std::vector<float> random_windows(const NetworkSpec& spec, std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> w(count * spec.lookback * spec.inputs);
  for (float& v : w) v = n(rng);
  return w;
}

void expect_matches_reference(const NetworkSpec& spec, std::uint64_t seed) {
  Network net(spec, seed);
  perturb_buffers(net, seed);
  const auto ts = net.parameters();
  const std::size_t count = 5;
  const auto windows = random_windows(spec, count, 7);
  auto ws = net.make_workspace();
  std::vector<float> batch(count * spec.outputs);
  net.infer_batch(windows.data(), count, batch.data(), 2);
  for (std::size_t i = 0; i < count; ++i) {
    const float* w = windows.data() + i * spec.lookback * spec.inputs;
    const auto ref = reference(spec, ts, w);
    std::vector<float> out(spec.outputs);
    net.infer(w, out.data(), *ws);
    for (int o = 0; o < spec.outputs; ++o) {
      EXPECT_NEAR(out[o], ref[o], 2e-5 * (1.0 + std::abs(ref[o]))) << "window " << i;
      EXPECT_EQ(out[o], batch[i * spec.outputs + o]) << "infer_batch differs from infer";
    }
  }
}

NetworkSpec small_lstm() {
  NetworkSpec s;
  s.arch = Arch::kLstm;
  s.inputs = 3;
  s.outputs = 2;
  s.hidden = {8, 5};
  s.lookback = 6;
  return s;
}

NetworkSpec small_mlp() {
  NetworkSpec s = NetworkSpec::paper_mlp(3, 2);
  s.hidden = {7, 6, 4};
  return s;
}

TEST(NnNetwork, LstmInferenceMatchesPlainLoops) { expect_matches_reference(small_lstm(), 3); }

TEST(NnNetwork, LstmWithoutBatchNormAndPreluMatchesPlainLoops) {
  NetworkSpec s = small_lstm();
  s.batchnorm = false;
  s.prelu = false;
  s.hidden = {4, 4, 3};
  expect_matches_reference(s, 5);
}

TEST(NnNetwork, HardSigmoidLstmMatchesPlainLoops) {
  NetworkSpec s = small_lstm();
  s.recurrent_activation = "hard_sigmoid";
  expect_matches_reference(s, 11);
}

TEST(NnNetwork, PaperSizedLstmMatchesPlainLoops) {
  expect_matches_reference(NetworkSpec::paper_lstm(), 2);
}

TEST(NnNetwork, MlpInferenceMatchesPlainLoops) { expect_matches_reference(small_mlp(), 4); }

TEST(NnNetwork, NamesShapesAndCount) {
  Network net(NetworkSpec::paper_lstm(), 1);
  const auto ts = net.parameters();
  std::vector<std::string> names;
  for (const auto& t : ts) names.push_back(t.name);
  const std::vector<std::string> expected = {
      "lstm.0.weight_ih", "lstm.0.weight_hh", "lstm.0.bias",      "lstm.1.weight_ih",
      "lstm.1.weight_hh", "lstm.1.bias",      "lstm.2.weight_ih", "lstm.2.weight_hh",
      "lstm.2.bias",      "bn.weight",        "bn.bias",          "bn.running_mean",
      "bn.running_var",   "prelu.alpha",      "out.weight",       "out.bias"};
  EXPECT_EQ(names, expected);
  EXPECT_EQ(find(ts, "lstm.0.weight_ih").shape, (std::vector<int>{600, 2}));
  EXPECT_EQ(find(ts, "lstm.1.weight_hh").shape, (std::vector<int>{600, 150}));
  EXPECT_EQ(find(ts, "out.weight").shape, (std::vector<int>{1, 150}));
  // 600*2 + 600*150 + 600 + 2 * (600*150*2 + 600) + 150*3 + 150 + 1 (PyTorch: 454,351 with two
  // LSTM biases; one fused bias removes 3 * 600).
  const std::size_t expected_count =
      600 * 2 + 600 * 150 + 600 + 2 * (600 * 150 * 2 + 600) + 150 * 3 + 150 + 1;
  EXPECT_EQ(net.parameter_count(), expected_count);
}

TEST(NnNetwork, InitialisationIsPytorchDefaultAndSeeded) {
  Network a(NetworkSpec::paper_lstm(), 9), b(NetworkSpec::paper_lstm(), 9),
      c(NetworkSpec::paper_lstm(), 10);
  const auto ta = a.parameters(), tb = b.parameters(), tc = c.parameters();
  EXPECT_EQ(find(ta, "lstm.1.weight_hh").values, find(tb, "lstm.1.weight_hh").values);
  EXPECT_NE(find(ta, "lstm.1.weight_hh").values, find(tc, "lstm.1.weight_hh").values);
  const double k = 1.0 / std::sqrt(150.0);
  double mx = 0.0;
  for (float v : find(ta, "lstm.1.weight_hh").values) mx = std::max(mx, std::abs(double(v)));
  EXPECT_LE(mx, k);
  EXPECT_GT(mx, 0.95 * k);
  for (float v : find(ta, "bn.weight").values) EXPECT_EQ(v, 1.0f);
  for (float v : find(ta, "bn.running_var").values) EXPECT_EQ(v, 1.0f);
  for (float v : find(ta, "prelu.alpha").values) EXPECT_EQ(v, 0.25f);
}

TEST(NnNetwork, SetParametersRejectsBadTensorsAndKeepsTheOldOnes) {
  Network net(small_lstm(), 1);
  const auto good = net.parameters();
  const auto windows = random_windows(small_lstm(), 1, 1);
  auto ws = net.make_workspace();
  float before[2], after[2];
  net.infer(windows.data(), before, *ws);

  auto expect_field = [&](std::vector<Tensor> ts, const std::string& field) {
    try {
      net.set_parameters(ts);
      ADD_FAILURE() << "accepted bad tensors (" << field << ")";
    } catch (const ModelError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  auto missing = good;
  missing.erase(missing.begin() + 4);  // lstm.1.weight_hh
  expect_field(missing, "lstm.1.weight_hh");
  auto shape = good;
  shape[0].shape = {4, 24};
  expect_field(shape, "lstm.0.weight_ih");
  auto nan = good;
  nan[2].values[3] = std::nanf("");
  expect_field(nan, "lstm.0.bias");
  auto extra = good;
  extra.push_back(Tensor{"lstm.9.weight_ih", {1}, {0.0f}});
  expect_field(extra, "lstm.9.weight_ih");
  auto negvar = good;
  for (auto& t : negvar)
    if (t.name == "bn.running_var") t.values[0] = -1.0f;
  expect_field(negvar, "bn.running_var");

  net.infer(windows.data(), after, *ws);
  EXPECT_EQ(before[0], after[0]);
  EXPECT_EQ(before[1], after[1]);
}

TEST(NnNetwork, ParametersRoundTripThroughSetParameters) {
  Network a(small_lstm(), 1), b(small_lstm(), 2);
  perturb_buffers(a, 3);
  b.set_parameters(a.parameters());
  const auto windows = random_windows(small_lstm(), 3, 2);
  std::vector<float> oa(6), ob(6);
  a.infer_batch(windows.data(), 3, oa.data());
  b.infer_batch(windows.data(), 3, ob.data());
  EXPECT_EQ(oa, ob);
}

TEST(NnNetwork, SpecValidationNamesTheField) {
  auto expect_field = [](NetworkSpec s, const std::string& field) {
    try {
      s.validate();
      ADD_FAILURE() << "accepted " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  NetworkSpec s = small_lstm();
  s.hidden = {};
  expect_field(s, "NetworkSpec.hidden");
  s = small_lstm();
  s.hidden = {8, 0};
  expect_field(s, "NetworkSpec.hidden[1]");
  s = small_mlp();
  s.lookback = 30;
  expect_field(s, "NetworkSpec.lookback");
  s = small_lstm();
  s.recurrent_activation = "relu";
  expect_field(s, "NetworkSpec.recurrent_activation");
  s = small_lstm();
  s.inputs = 0;
  expect_field(s, "NetworkSpec.inputs");
  EXPECT_NO_THROW(NetworkSpec::paper_lstm().validate());
  EXPECT_NO_THROW(NetworkSpec::paper_mlp().validate());
}

TEST(NnNetwork, WrongWorkspaceGivesNanNotACrash) {
  Network small(small_lstm(), 1), big(NetworkSpec::paper_lstm(), 1);
  auto ws = small.make_workspace();
  const auto windows = random_windows(NetworkSpec::paper_lstm(), 1, 1);
  float out = 0.0f;
  big.infer(windows.data(), &out, *ws);
  EXPECT_TRUE(std::isnan(out));
}

}  // namespace
}  // namespace pamctl::nn
