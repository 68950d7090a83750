// The engine against PyTorch: golden files written by tests/golden/make_torch_golden.py (float64
// PyTorch 1.13, Debian's python3-torch) and committed under tests/data/golden. No torch needed.
#include "nn/nn_internal.hpp"  // first: its diagnostic pragma must precede Eigen

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pamctl/estimators/nn.hpp>
#include <string>
#include <vector>

namespace pamctl::nn {
namespace {

using nlohmann::json;

json load(const std::string& name) {
  std::ifstream in(std::string(PAMCTL_TEST_DATA_DIR) + "/golden/" + name);
  EXPECT_TRUE(in) << "missing golden file " << name;
  return json::parse(in);
}

NetworkSpec spec_of(const json& j) {
  NetworkSpec s;
  s.arch = j.at("arch") == "lstm" ? Arch::kLstm : Arch::kMlp;
  s.inputs = j.at("inputs");
  s.outputs = j.at("outputs");
  s.hidden = j.at("hidden").get<std::vector<int>>();
  s.lookback = j.at("lookback");
  s.batchnorm = j.at("batchnorm");
  s.prelu = j.at("prelu");
  return s;
}

std::vector<Tensor> tensors_of(const json& j) {
  std::vector<Tensor> ts;
  for (const json& t : j) {
    Tensor x;
    x.name = t.at("name");
    x.shape = t.at("shape").get<std::vector<int>>();
    for (double v : t.at("values")) x.values.push_back(static_cast<float>(v));
    ts.push_back(std::move(x));
  }
  return ts;
}

std::vector<float> floats(const json& j) {
  std::vector<float> v;
  for (double x : j) v.push_back(static_cast<float>(x));
  return v;
}

// |a - b| <= tol (|b| + rms(reference tensor)): relative, with the tensor's scale as the floor
// for entries near zero.
template <typename A>
void expect_close(const A& actual, const json& expected, double tol, const std::string& what) {
  ASSERT_EQ(actual.size(), expected.size()) << what;
  double rms = 0.0;
  for (double e : expected) rms += e * e;
  rms = std::sqrt(rms / static_cast<double>(expected.size()));
  for (std::size_t i = 0; i < actual.size(); ++i) {
    const double e = expected[i];
    EXPECT_NEAR(static_cast<double>(actual[i]), e, tol * (std::abs(e) + rms))
        << what << "[" << i << "]";
  }
}

const json& tensor_named(const json& list, const std::string& name) {
  for (const json& t : list)
    if (t.at("name") == name) return t;
  throw std::runtime_error("golden file lacks " + name);
}

class Golden : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    doc = load(GetParam());
    spec = spec_of(doc.at("spec"));
    net = std::make_unique<Network>(spec, 0);
    net->set_parameters(tensors_of(doc.at("tensors")));
    windows = floats(doc.at("windows"));
    targets = floats(doc.at("targets"));
    count = doc.at("count");
  }
  json doc;
  NetworkSpec spec;
  std::unique_ptr<Network> net;
  std::vector<float> windows, targets;
  std::size_t count = 0;
};

TEST_P(Golden, EvalOutputsMatchPytorch) {
  std::vector<float> out(count * spec.outputs);
  net->infer_batch(windows.data(), count, out.data(), 2);
  expect_close(out, doc.at("eval_out"), 1e-5, "eval_out");
}

// Largest |a - b| / (|b| + rms(b)) over a tensor: expect_close()'s measure.
template <typename A>
double worst_error(const A& actual, const json& expected) {
  double rms = 0.0;
  for (double e : expected) rms += e * e;
  rms = std::sqrt(rms / static_cast<double>(expected.size()));
  double worst = 0.0;
  for (std::size_t i = 0; i < actual.size(); ++i) {
    const double e = expected[i];
    worst = std::max(worst, std::abs(static_cast<double>(actual[i]) - e) / (std::abs(e) + rms));
  }
  return worst;
}

// The training path in float32 (threads, train()'s batch step). float32 arithmetic cannot give
// these gradients to 1e-5 on this case: the BatchNorm backward over a batch of 6-7 windows
// cancels (N dxhat - sum dxhat - xhat sum(dxhat xhat)) and the livelier gates saturate, so
// the float32 rounding of the forward pass is amplified. PyTorch in float32 (same inputs,
// gradients_float32 in the golden file) lands as far off. Which tensor is hit hardest depends
// on the order of float32 accumulation, which differs between builds (-O3 vs the sanitizer
// build's -O2 vectorise differently: one tensor went from 1.8e-5 to 3.2e-5), so the scale is
// the network's: pamctl's worst float32 gradient error must be within 1e-5, or within twice
// PyTorch's worst float32 error on the same network, and never beyond 1e-3 (a wrong gradient
// term errs by O(1)). The sanitizer builds (-O1, compiler default CPU: SSE2 instead of the
// AVX-512 kernels) put the MLP's dense.1.bias, a small gradient (rms 0.013 against 0.1-0.9
// for the other tensors) that is a cancelling sum, at 1.2e-4; PyTorch float32 has 6.8e-4
// there. The 1e-5 comparison of the same kernels is the double test below.
TEST_P(Golden, TrainingLossAndGradientsMatchPytorch) {
  std::vector<Tensor> grads;
  const double loss = loss_and_gradients(*net, windows.data(), targets.data(), count, &grads);
  const double expected = doc.at("train_loss");
  EXPECT_NEAR(loss, expected, 1e-5 * expected);
  const json& golden = doc.at("gradients");
  const json& torch32 = doc.at("gradients_float32");
  ASSERT_EQ(grads.size(), golden.size());
  double ours_worst = 0.0, theirs_worst = 0.0;
  std::string worst_name;
  for (const Tensor& g : grads) {
    const json& e = tensor_named(golden, g.name).at("values");
    EXPECT_EQ(g.shape, tensor_named(golden, g.name).at("shape").get<std::vector<int>>()) << g.name;
    ASSERT_EQ(g.values.size(), e.size()) << g.name;
    const double ours = worst_error(g.values, e);
    const double theirs = worst_error(tensor_named(torch32, g.name).at("values"), e);
    std::printf("  %-20s float32 error: pamctl %.2e, PyTorch %.2e\n", g.name.c_str(), ours, theirs);
    if (ours > ours_worst) {
      ours_worst = ours;
      worst_name = g.name;
    }
    theirs_worst = std::max(theirs_worst, theirs);
  }
  EXPECT_LE(ours_worst, std::min(1e-3, std::max(1e-5, 2.0 * theirs_worst)))
      << worst_name << " (PyTorch float32 worst " << theirs_worst << ")";
}

TEST_P(Golden, DoubleReferenceMatchesPytorchTightly) {
  const Network::Impl& m = NetworkAccess::impl(*net);
  std::vector<double> p(m.params.begin(), m.params.end()), b(m.buffers.begin(), m.buffers.end());
  std::vector<double> grad;
  const double loss =
      reference_loss_and_gradients<double>(m, p, b, windows.data(), targets.data(), count, &grad);
  EXPECT_NEAR(loss, doc.at("train_loss").get<double>(), 1e-12);
  for (const Block& blk : m.layout.params) {
    const std::vector<double> g(grad.begin() + blk.offset, grad.begin() + blk.offset + blk.size);
    // The 1e-5 against PyTorch, met with four decimal digits to spare.
    expect_close(g, tensor_named(doc.at("gradients"), blk.name).at("values"), 1e-9, blk.name);
  }
}

TEST_P(Golden, AdamStepsMatchPytorch) {
  const json& adam = doc.at("adam");
  const Network::Impl& m = NetworkAccess::impl(*net);
  std::vector<double> p(m.params.begin(), m.params.end()), b(m.buffers.begin(), m.buffers.end());
  Adam<double> opt;
  int done = 0;
  for (const json& after : adam.at("after")) {
    const int steps = after.at("steps");
    for (; done < steps; ++done)
      reference_train_step<double>(m, p, b, opt, windows.data(), targets.data(), count,
                                   adam.at("lr"), adam.at("beta1"), adam.at("beta2"),
                                   adam.at("eps"));
    for (const Block& blk : m.layout.params) {
      const std::vector<double> v(p.begin() + blk.offset, p.begin() + blk.offset + blk.size);
      expect_close(v, tensor_named(after.at("tensors"), blk.name).at("values"), 1e-9,
                   blk.name + " after " + std::to_string(steps));
    }
    for (const Block& blk : m.layout.buffers) {
      const std::vector<double> v(b.begin() + blk.offset, b.begin() + blk.offset + blk.size);
      expect_close(v, tensor_named(after.at("tensors"), blk.name).at("values"), 1e-9,
                   blk.name + " after " + std::to_string(steps));
    }
  }
}

// The real training path (threads, float, train()'s batch step) for one Adam step.
TEST_P(Golden, OneEpochOfTrainMatchesOnePytorchAdamStep) {
  const json& adam = doc.at("adam");
  TrainOptions opt;
  opt.epochs = 1;
  opt.batch = static_cast<int>(count);
  opt.val_split = 0.0;
  opt.threads = 2;
  opt.lr = adam.at("lr");
  opt.beta1 = adam.at("beta1");
  opt.beta2 = adam.at("beta2");
  opt.eps = adam.at("eps");
  const TrainResult r = train(*net, windows.data(), targets.data(), count, opt);
  ASSERT_EQ(r.best_epoch, 1);
  EXPECT_NEAR(r.history.at(0).train_loss, doc.at("train_loss").get<double>(), 1e-5);
  const json& after = adam.at("after").at(0);
  ASSERT_EQ(after.at("steps"), 1);
  for (const Tensor& t : net->parameters())
    expect_close(t.values, tensor_named(after.at("tensors"), t.name).at("values"), 1e-5, t.name);
}

INSTANTIATE_TEST_SUITE_P(Torch, Golden, ::testing::Values("nn_lstm.json", "nn_mlp.json"));

}  // namespace
}  // namespace pamctl::nn
