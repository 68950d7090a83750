// train(): learning, determinism, best-weight keeping, early stopping, interruption, errors.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <pamctl/error.hpp>
#include <pamctl/estimators/nn.hpp>
#include <random>
#include <vector>

namespace pamctl::nn {
namespace {

NetworkSpec tiny() {
  NetworkSpec s;
  s.arch = Arch::kLstm;
  s.inputs = 2;
  s.outputs = 1;
  s.hidden = {8, 8};
  s.lookback = 6;
  return s;
}

// Target: a function of the window's history (needs memory, not just the last row).
struct Data {
  std::vector<float> windows, targets;
  std::size_t count = 0;
};

Data history_task(const NetworkSpec& s, std::size_t count, unsigned seed, bool noise = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  Data d;
  d.count = count;
  d.windows.resize(count * s.lookback * s.inputs);
  d.targets.resize(count * s.outputs);
  for (std::size_t i = 0; i < count; ++i) {
    double mean = 0.0;
    for (int t = 0; t < s.lookback; ++t)
      for (int k = 0; k < s.inputs; ++k) {
        const float v = n(rng);
        d.windows[(i * s.lookback + t) * s.inputs + k] = v;
        if (k == 0) mean += v / s.lookback;
      }
    d.targets[i] = noise ? n(rng) : static_cast<float>(2.0 * mean);
  }
  return d;
}

double mse(const Network& net, const Data& d) {
  std::vector<float> out(d.count);
  net.infer_batch(d.windows.data(), d.count, out.data());
  double s = 0.0;
  for (std::size_t i = 0; i < d.count; ++i) s += (out[i] - d.targets[i]) * (out[i] - d.targets[i]);
  return s / static_cast<double>(d.count);
}

TrainOptions quick() {
  TrainOptions o;
  o.epochs = 25;
  o.batch = 32;
  o.lr = 1e-2;
  o.val_split = 0.2;
  o.threads = 2;
  o.seed = 5;
  return o;
}

TEST(NnTrain, LearnsAHistoryDependentTarget) {
  const Data train_set = history_task(tiny(), 600, 1), test_set = history_task(tiny(), 200, 2);
  Network net(tiny(), 3);
  const double before = mse(net, test_set);
  int calls = 0;
  TrainOptions o = quick();
  o.on_epoch = [&calls](const EpochReport& r) {
    ++calls;
    EXPECT_EQ(r.epoch, calls);
    EXPECT_TRUE(std::isfinite(r.train_loss));
    EXPECT_TRUE(std::isfinite(r.val_loss));
  };
  const TrainResult r =
      train(net, train_set.windows.data(), train_set.targets.data(), train_set.count, o);
  EXPECT_EQ(calls, o.epochs);
  EXPECT_EQ(r.history.size(), static_cast<std::size_t>(o.epochs));
  const double after = mse(net, test_set);
  // Target variance is 4/6 = 0.67; a trained net explains most of it on unseen windows.
  EXPECT_LT(after, 0.1 * before) << "before " << before << " after " << after;
  EXPECT_LT(after, 0.1);
}

TEST(NnTrain, DeterministicForSeedAndThreads) {
  const Data d = history_task(tiny(), 300, 4);
  TrainOptions o = quick();
  o.epochs = 4;
  Network a(tiny(), 1), b(tiny(), 1), c(tiny(), 1);
  train(a, d.windows.data(), d.targets.data(), d.count, o);
  train(b, d.windows.data(), d.targets.data(), d.count, o);
  o.seed = 6;
  train(c, d.windows.data(), d.targets.data(), d.count, o);
  const auto pa = a.parameters(), pb = b.parameters(), pc = c.parameters();
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_EQ(pa[i].values, pb[i].values) << pa[i].name;
  EXPECT_NE(pa[0].values, pc[0].values);
}

TEST(NnTrain, OneAndTwoThreadsAgreeUpToRounding) {
  const Data d = history_task(tiny(), 200, 7);
  TrainOptions o = quick();
  o.epochs = 2;
  Network a(tiny(), 1), b(tiny(), 1);
  o.threads = 1;
  const TrainResult ra = train(a, d.windows.data(), d.targets.data(), d.count, o);
  o.threads = 2;
  const TrainResult rb = train(b, d.windows.data(), d.targets.data(), d.count, o);
  ASSERT_EQ(ra.history.size(), rb.history.size());
  for (std::size_t e = 0; e < ra.history.size(); ++e)
    EXPECT_NEAR(ra.history[e].train_loss, rb.history[e].train_loss,
                1e-4 * ra.history[e].train_loss);
}

TEST(NnTrain, KeepsTheBestEpochsWeights) {
  // Noise targets: validation loss gets worse as the net memorises, so the best epoch is early.
  const Data d = history_task(tiny(), 200, 8, true);
  TrainOptions o = quick();
  o.epochs = 30;
  o.lr = 3e-2;
  Network a(tiny(), 2);
  const TrainResult ra = train(a, d.windows.data(), d.targets.data(), d.count, o);
  ASSERT_GE(ra.best_epoch, 1);
  ASSERT_LT(ra.best_epoch, o.epochs) << "the task should overfit";
  double min_val = 1e300;
  for (const EpochReport& r : ra.history) min_val = std::min(min_val, r.val_loss);
  EXPECT_EQ(ra.best_val_loss, min_val);
  EXPECT_TRUE(ra.history[ra.best_epoch - 1].best);
  // Training again for exactly best_epoch epochs reproduces the kept weights (determinism).
  o.epochs = ra.best_epoch;
  Network b(tiny(), 2);
  train(b, d.windows.data(), d.targets.data(), d.count, o);
  const auto pa = a.parameters(), pb = b.parameters();
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_EQ(pa[i].values, pb[i].values) << pa[i].name;
}

TEST(NnTrain, EarlyStoppingAfterPatienceEpochs) {
  const Data d = history_task(tiny(), 200, 9, true);
  TrainOptions o = quick();
  o.epochs = 200;
  o.lr = 3e-2;
  o.patience = 4;
  Network net(tiny(), 1);
  const TrainResult r = train(net, d.windows.data(), d.targets.data(), d.count, o);
  ASSERT_TRUE(r.stopped_early);
  EXPECT_EQ(static_cast<int>(r.history.size()) - r.best_epoch, o.patience);
}

TEST(NnTrain, StopFlagEndsTrainingAndKeepsBestWeights) {
  const Data d = history_task(tiny(), 200, 10);
  std::atomic<bool> stop{false};
  TrainOptions o = quick();
  o.stop = &stop;
  o.on_epoch = [&stop](const EpochReport& r) {
    if (r.epoch == 2) stop = true;
  };
  Network net(tiny(), 1);
  const TrainResult r = train(net, d.windows.data(), d.targets.data(), d.count, o);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.history.size(), 2u);
  EXPECT_GE(r.best_epoch, 1);

  // Raised before the start: nothing completes and the initial weights stay.
  Network fresh(tiny(), 1), untouched(tiny(), 1);
  stop = true;
  o.on_epoch = nullptr;
  const TrainResult r2 = train(fresh, d.windows.data(), d.targets.data(), d.count, o);
  EXPECT_TRUE(r2.interrupted);
  EXPECT_EQ(r2.best_epoch, -1);
  EXPECT_TRUE(r2.history.empty());
  EXPECT_EQ(fresh.parameters()[0].values, untouched.parameters()[0].values);
}

TEST(NnTrain, SchedulesChangeTheRate) {
  const Data d = history_task(tiny(), 100, 11);
  TrainOptions o = quick();
  o.epochs = 5;
  o.lr_schedule = "cosine";
  o.lr_min = 1e-4;
  Network net(tiny(), 1);
  TrainResult r = train(net, d.windows.data(), d.targets.data(), d.count, o);
  EXPECT_DOUBLE_EQ(r.history[0].lr, o.lr);
  for (std::size_t e = 1; e < r.history.size(); ++e)
    EXPECT_LT(r.history[e].lr, r.history[e - 1].lr);
  EXPECT_NEAR(r.history[4].lr, 1e-4 + (o.lr - 1e-4) * 0.5 * (1 + std::cos(M_PI * 4 / 5)), 1e-12);

  const Data noise = history_task(tiny(), 200, 12, true);
  o.lr_schedule = "plateau";
  o.lr = 3e-2;
  o.epochs = 40;
  o.plateau_patience = 2;
  o.lr_min = 1e-3;
  Network net2(tiny(), 1);
  r = train(net2, noise.windows.data(), noise.targets.data(), noise.count, o);
  EXPECT_LT(r.history.back().lr, o.lr);
  EXPECT_GE(r.history.back().lr, o.lr_min);
}

TEST(NnTrain, MlpTrainsToo) {
  NetworkSpec s = NetworkSpec::paper_mlp();
  s.hidden = {16, 16};
  Data d;
  d.count = 400;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t i = 0; i < d.count; ++i) {
    const float a = u(rng), b = u(rng);
    d.windows.push_back(a);
    d.windows.push_back(b);
    d.targets.push_back(a * b + 0.5f * a);
  }
  Network net(s, 1);
  const double before = mse(net, d);
  TrainOptions o = quick();
  o.epochs = 40;
  train(net, d.windows.data(), d.targets.data(), d.count, o);
  EXPECT_LT(mse(net, d), 0.2 * before);
}

TEST(NnTrain, RejectsBadOptionsAndData) {
  auto expect_field = [](TrainOptions o, const std::string& field) {
    try {
      o.validate();
      ADD_FAILURE() << "accepted " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  TrainOptions o;
  o.batch = 1;
  expect_field(o, "TrainOptions.batch");
  o = TrainOptions();
  o.lr = -1;
  expect_field(o, "TrainOptions.lr");
  o = TrainOptions();
  o.val_split = 0.95;
  expect_field(o, "TrainOptions.val_split");
  o = TrainOptions();
  o.lr_schedule = "step";
  expect_field(o, "TrainOptions.lr_schedule");
  o = TrainOptions();
  o.threads = 0;
  expect_field(o, "TrainOptions.threads");
  EXPECT_NO_THROW(TrainOptions::paper().validate());
  EXPECT_EQ(TrainOptions::paper().lr, 1e-4);
  EXPECT_EQ(TrainOptions::paper().batch, 256);
  EXPECT_EQ(TrainOptions::paper().epochs, 1000);
  EXPECT_EQ(TrainOptions::paper().val_split, 0.1);

  Data d = history_task(tiny(), 50, 1);
  d.windows[37] = std::nanf("");
  Network net(tiny(), 1);
  EXPECT_THROW(train(net, d.windows.data(), d.targets.data(), d.count, quick()), DataError);
  d = history_task(tiny(), 2, 1);
  EXPECT_THROW(train(net, d.windows.data(), d.targets.data(), d.count, quick()), DataError);
}

}  // namespace
}  // namespace pamctl::nn
