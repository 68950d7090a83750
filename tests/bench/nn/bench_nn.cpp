// Speed of the NN engine on the paper's models (issue 3, section 6).
//   cmake --preset bench && cmake --build --preset bench --target bench_nn
//   build/bench/tests/bench/nn/bench_nn
// Baseline in the same session: /usr/bin/python3 tests/bench/nn/torch_baseline.py
#include <benchmark/benchmark.h>

#include <ctime>
#include <pamctl/estimators/nn.hpp>
#include <random>
#include <vector>

namespace {

using pamctl::nn::Arch;
using pamctl::nn::Network;
using pamctl::nn::NetworkSpec;

// Multiply-adds x 2 of one window's forward pass (gates fused, the head only at the last step).
double window_flops(const NetworkSpec& s) {
  double f = 0.0;
  int d = s.inputs;
  for (int h : s.hidden) {
    f += s.arch == Arch::kLstm ? 2.0 * 4 * h * (d + h) * s.lookback : 2.0 * h * d;
    d = h;
  }
  return f + 2.0 * d * s.outputs;
}

std::vector<float> random_data(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> v(n);
  for (float& x : v) x = g(rng);
  return v;
}

void report_flops(benchmark::State& state, double flops_per_item) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops_per_item * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

// One window through the paper LSTM (30 steps, 3 x 150): the per-tick cost of an estimator that
// re-runs its whole window.
void BM_PaperLstmWindow(benchmark::State& state) {
  const NetworkSpec spec = NetworkSpec::paper_lstm();
  Network net(spec, 1);
  auto ws = net.make_workspace();
  const auto window = random_data(static_cast<std::size_t>(spec.lookback * spec.inputs), 2);
  float out = 0.0f;
  for (auto _ : state) {
    net.infer(window.data(), &out, *ws);
    benchmark::DoNotOptimize(out);
  }
  report_flops(state, window_flops(spec));
}
BENCHMARK(BM_PaperLstmWindow)->Unit(benchmark::kMicrosecond);

void BM_PaperMlpRow(benchmark::State& state) {
  const NetworkSpec spec = NetworkSpec::paper_mlp();
  Network net(spec, 1);
  auto ws = net.make_workspace();
  const auto row = random_data(static_cast<std::size_t>(spec.inputs), 2);
  float out = 0.0f;
  for (auto _ : state) {
    net.infer(row.data(), &out, *ws);
    benchmark::DoNotOptimize(out);
  }
  report_flops(state, window_flops(spec));
}
BENCHMARK(BM_PaperMlpRow)->Unit(benchmark::kMicrosecond);

// predict(): 1,000 windows through infer_batch on 1 and 2 threads.
void BM_PaperLstmPredict(benchmark::State& state) {
  const NetworkSpec spec = NetworkSpec::paper_lstm();
  Network net(spec, 1);
  const std::size_t count = 1000;
  const auto windows = random_data(count * spec.lookback * spec.inputs, 3);
  std::vector<float> out(count);
  for (auto _ : state)
    net.infer_batch(windows.data(), count, out.data(), static_cast<int>(state.range(0)));
  report_flops(state, window_flops(spec) * count);
}
BENCHMARK(BM_PaperLstmPredict)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One training epoch on the paper-sized set: 7,200 windows, batch 256, Adam, threads = arg.
void BM_PaperLstmTrainEpoch(benchmark::State& state) {
  const NetworkSpec spec = NetworkSpec::paper_lstm();
  const std::size_t count = 7200;
  const auto windows = random_data(count * spec.lookback * spec.inputs, 4);
  const auto targets = random_data(count, 5);
  pamctl::nn::TrainOptions opt = pamctl::nn::TrainOptions::paper();
  opt.epochs = 1;
  opt.val_split = 0.0;
  opt.threads = static_cast<int>(state.range(0));
  double cpu_s = 0.0;
  for (auto _ : state) {
    Network net(spec, 1);
    const std::clock_t c0 = std::clock();  // process CPU time: all threads
    pamctl::nn::train(net, windows.data(), targets.data(), count, opt);
    cpu_s += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  }
  // On a shared machine wall time includes waiting for a core; process CPU time / threads is
  // what the epoch takes on idle cores.
  state.counters["process_cpu_s"] = cpu_s / static_cast<double>(state.iterations());
  report_flops(state, 3.0 * window_flops(spec) * count);  // forward + backward ~ 3x forward
}
BENCHMARK(BM_PaperLstmTrainEpoch)
    ->Arg(2)
    ->Arg(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
