// Backpropagation through time against central finite differences, in double precision, for
// every parameter block of every layer type; and the float path against the double one.
#include "nn/nn_internal.hpp"  // first: its diagnostic pragma must precede Eigen

#include <gtest/gtest.h>

#include <cmath>
#include <pamctl/estimators/nn.hpp>
#include <random>
#include <set>
#include <vector>

namespace pamctl::nn {
namespace {

struct Case {
  std::vector<float> windows, targets;
  std::size_t count;
};

Case make_case(const NetworkSpec& spec, std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  Case c;
  c.count = count;
  c.windows.resize(count * spec.lookback * spec.inputs);
  c.targets.resize(count * spec.outputs);
  for (float& v : c.windows) v = n(rng);
  for (float& v : c.targets) v = n(rng);
  return c;
}

// Moves BN and PReLU away from their identity-like defaults so every path is exercised, and
// makes some PReLU inputs negative.
void perturb(Network& net, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  auto ts = net.parameters();
  for (Tensor& t : ts) {
    if (t.name == "bn.weight")
      for (float& v : t.values) v = 1.0f + u(rng);
    else if (t.name == "bn.bias" || t.name == "prelu.alpha")
      for (float& v : t.values) v = u(rng);
    else if (t.name.rfind("lstm.", 0) == 0 || t.name.rfind("dense.", 0) == 0)
      for (float& v : t.values) v *= 2.0f;  // livelier gates
  }
  net.set_parameters(ts);
}

template <typename V>
std::vector<double> to_double(const V& v) {
  return {v.begin(), v.end()};
}

void check_gradients(const NetworkSpec& spec, unsigned seed) {
  Network net(spec, seed);
  perturb(net, seed);
  const Network::Impl& m = NetworkAccess::impl(net);
  const Case c = make_case(spec, 5, seed + 1);
  std::vector<double> params = to_double(m.params), buffers = to_double(m.buffers);
  std::vector<double> grad;
  reference_loss_and_gradients<double>(m, params, buffers, c.windows.data(), c.targets.data(),
                                       c.count, &grad);
  ASSERT_EQ(grad.size(), m.layout.param_size);
  std::set<std::string> checked;
  for (const Block& b : m.layout.params) {
    double scale = 0.0;
    for (std::size_t i = 0; i < b.size; ++i) scale = std::max(scale, std::abs(grad[b.offset + i]));
    if (spec.lookback == 1 && b.name.find("weight_hh") != std::string::npos)
      EXPECT_EQ(scale, 0.0) << b.name << ": a one-step window never uses h_{-1} = 0";
    else
      EXPECT_GT(scale, 1e-8) << b.name << ": gradient identically zero; the test is vacuous";
    for (std::size_t i = 0; i < b.size; ++i) {
      const std::size_t k = b.offset + i;
      const double h = 1e-6;
      const double saved = params[k];
      params[k] = saved + h;
      const double lp = reference_loss_and_gradients<double>(m, params, buffers, c.windows.data(),
                                                             c.targets.data(), c.count, nullptr);
      params[k] = saved - h;
      const double lm = reference_loss_and_gradients<double>(m, params, buffers, c.windows.data(),
                                                             c.targets.data(), c.count, nullptr);
      params[k] = saved;
      const double fd = (lp - lm) / (2 * h);
      ASSERT_NEAR(grad[k], fd, 1e-6 * (std::abs(fd) + scale) + 1e-9) << b.name << "[" << i << "]";
    }
    checked.insert(b.name);
  }
  // Every block of the layout was visited (the layout lists every trainable tensor).
  EXPECT_EQ(checked.size(), m.layout.params.size());
}

NetworkSpec tiny_lstm() {
  NetworkSpec s;
  s.arch = Arch::kLstm;
  s.inputs = 2;
  s.outputs = 2;
  s.hidden = {4, 3};
  s.lookback = 4;
  return s;
}

TEST(NnGradients, LstmMatchesFiniteDifferences) { check_gradients(tiny_lstm(), 1); }

TEST(NnGradients, ThreeLayerLstmMatchesFiniteDifferences) {
  NetworkSpec s = tiny_lstm();
  s.hidden = {3, 4, 3};
  s.lookback = 3;
  check_gradients(s, 2);
}

TEST(NnGradients, HardSigmoidLstmMatchesFiniteDifferences) {
  NetworkSpec s = tiny_lstm();
  s.recurrent_activation = "hard_sigmoid";
  check_gradients(s, 3);
}

TEST(NnGradients, LstmWithoutHeadLayersMatchesFiniteDifferences) {
  NetworkSpec s = tiny_lstm();
  s.batchnorm = false;
  s.prelu = false;
  check_gradients(s, 4);
}

TEST(NnGradients, SingleStepLstmMatchesFiniteDifferences) {
  NetworkSpec s = tiny_lstm();
  s.lookback = 1;
  check_gradients(s, 5);
}

TEST(NnGradients, MlpMatchesFiniteDifferences) {
  NetworkSpec s = NetworkSpec::paper_mlp(3, 2);
  s.hidden = {5, 4, 3};
  check_gradients(s, 6);
}

TEST(NnGradients, FloatPathAgreesWithDoubleReference) {
  for (NetworkSpec spec : {tiny_lstm(), NetworkSpec::paper_mlp(2, 1)}) {
    spec.hidden = {12, 10};
    Network net(spec, 7);
    perturb(net, 7);
    const Network::Impl& m = NetworkAccess::impl(net);
    const Case c = make_case(spec, 9, 8);
    std::vector<double> grad;
    const double ref_loss =
        reference_loss_and_gradients<double>(m, to_double(m.params), to_double(m.buffers),
                                             c.windows.data(), c.targets.data(), c.count, &grad);
    std::vector<Tensor> g;
    const double loss = loss_and_gradients(net, c.windows.data(), c.targets.data(), c.count, &g);
    EXPECT_NEAR(loss, ref_loss, 1e-5 * ref_loss);
    ASSERT_EQ(g.size(), m.layout.params.size());
    for (std::size_t bi = 0; bi < g.size(); ++bi) {
      const Block& b = m.layout.params[bi];
      EXPECT_EQ(g[bi].name, b.name);
      EXPECT_EQ(g[bi].shape, b.shape);
      double scale = 0.0;
      for (std::size_t i = 0; i < b.size; ++i)
        scale = std::max(scale, std::abs(grad[b.offset + i]));
      for (std::size_t i = 0; i < b.size; ++i)
        ASSERT_NEAR(g[bi].values[i], grad[b.offset + i], 1e-4 * scale + 1e-7) << b.name << i;
    }
  }
}

TEST(NnGradients, LossAndGradientsLeavesRunningStatisticsAlone) {
  Network net(tiny_lstm(), 3);
  const auto before = net.parameters();
  const Case c = make_case(tiny_lstm(), 6, 3);
  loss_and_gradients(net, c.windows.data(), c.targets.data(), c.count, nullptr);
  const auto after = net.parameters();
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_EQ(before[i].values, after[i].values);
}

TEST(NnGradients, DoubleForwardMatchesFloatInference) {
  NetworkSpec spec = tiny_lstm();
  spec.hidden = {16, 16};
  spec.lookback = 10;
  Network net(spec, 3);
  perturb(net, 3);
  const Network::Impl& m = NetworkAccess::impl(net);
  const Case c = make_case(spec, 4, 9);
  std::vector<double> ref;
  reference_forward<double>(m, to_double(m.params), to_double(m.buffers), c.windows.data(), c.count,
                            &ref);
  std::vector<float> out(c.count * spec.outputs);
  net.infer_batch(c.windows.data(), c.count, out.data());
  for (std::size_t i = 0; i < out.size(); ++i)
    EXPECT_NEAR(out[i], ref[i], 1e-5 * (1 + std::abs(ref[i])));
}

}  // namespace
}  // namespace pamctl::nn
