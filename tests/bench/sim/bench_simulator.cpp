// Cost of the rig simulator per simulated second (1000 internal steps), against a named
// baseline in the same run: BM_BaselineLagPlant, a bare dead-time + first-order-lag pressure
// model integrated at the same 1 kHz (the least a 1 kHz plant can cost). The ratio of the two
// is the price of the muscle, fiber and sensor models; the "rt_factor" counter is simulated
// seconds per wall-clock second.
//
//   cmake --preset bench && cmake --build --preset bench --target bench_simulator
//   build/bench/tests/bench/sim/bench_simulator
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>

#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

namespace {

void BM_RigSimulatorStep(benchmark::State& state) {
  pamctl::RigSimulator sim(pamctl::SimulatorParams::paper(), 1);
  sim.set_load(1.7);
  const auto cmd = pamctl::command_profile(pamctl::Pattern::kRandom, 60.0, 10.0, 3);
  std::size_t k = 0;
  for (auto _ : state) {
    // 10 output samples of 0.1 s = one simulated second.
    for (int i = 0; i < 10; ++i) {
      benchmark::DoNotOptimize(sim.step(cmd[k], 0.1));
      k = (k + 1) % cmd.size();
    }
  }
  state.counters["rt_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RigSimulatorStep);

void BM_BaselineLagPlant(benchmark::State& state) {
  std::array<double, 81> delay{};
  std::size_t pos = 0;
  double p = 0.0;
  const double a = 1.0 - std::exp(-0.001 / 0.3);
  const auto cmd = pamctl::command_profile(pamctl::Pattern::kRandom, 60.0, 10.0, 3);
  std::size_t k = 0;
  for (auto _ : state) {
    for (int i = 0; i < 10; ++i) {
      for (int j = 0; j < 100; ++j) {
        delay[pos] = cmd[k];
        pos = (pos + 1) % delay.size();
        p += (delay[pos] - p) * a;
      }
      benchmark::DoNotOptimize(p);
      k = (k + 1) % cmd.size();
    }
  }
  state.counters["rt_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BaselineLagPlant);

void BM_SimulateTrainSet(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(pamctl::simulate_set(pamctl::ProtocolSet::kTrain));
}
BENCHMARK(BM_SimulateTrainSet)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
