// MPC solve-time benchmark. The MPC runs in closed loop on the rig simulator (smooth random
// reference, 10 Hz, 2.1 N) so every solve sees a realistic, changing problem; only update()
// is timed. Per-solve times are collected and reported as median and p99 counters, and as a
// share of the 100 ms control period (the targets: warm median <= 2 %, p99 <= 10 %).
// The cold variant discards the warm start before every solve (the first-tick cost).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/simulator.hpp>

namespace {

template <class MakeController>
void run(benchmark::State& state, MakeController make, bool cold) {
  std::unique_ptr<pamctl::Controller> controller = make();
  auto* mpc = dynamic_cast<pamctl::MpcController*>(controller.get());
  pamctl::RigSimulator rig(pamctl::SimulatorParams::paper(), 3);
  rig.set_load(2.1);
  rig.reset(3);
  pamctl::ReferenceSettings rs;
  rs.seed = 3;
  pamctl::RandomReference reference(rs, true);
  const double dt = 0.1;
  std::vector<double> preview(20);
  std::vector<double> ms;
  ms.reserve(100000);
  pamctl::Sample s = rig.step(0.0, dt);
  double t = 0.0;
  controller->reset(0.0);
  for (auto _ : state) {
    state.PauseTiming();
    pamctl::ControlInput in;
    in.time_s = t;
    in.dt_s = dt;
    in.reference_mm = reference.at(t);
    reference.preview(t, dt, preview.size(), preview.data());
    in.preview_mm = preview.data();
    in.preview_size = preview.size();
    in.length_est_mm = s.length_mm;
    in.pressure_kpa = s.pressure_kpa;
    in.load_n = s.load_n;
    if (cold && mpc) mpc->forget_warm_start();
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    const pamctl::ControlOutput out = controller->update(in);
    const auto t1 = std::chrono::steady_clock::now();
    state.PauseTiming();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    s = rig.step(out.command_kpa, dt);
    t += dt;
    state.ResumeTiming();
  }
  std::sort(ms.begin(), ms.end());
  const double median = ms[ms.size() / 2];
  const double p99 = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  state.counters["median_ms"] = median;
  state.counters["p99_ms"] = p99;
  state.counters["median_pct_of_100ms"] = median;  // 1 ms = 1 % of the 100 ms period
  state.counters["p99_pct_of_100ms"] = p99;
}

pamctl::MpcSettings bench_settings() {
  pamctl::MpcSettings s = pamctl::MpcSettings::simulated_rig();
  s.horizon = 20;
  s.deadline_ms = 1000.0;  // measure the solve, not the deadline
  return s;
}

void BM_MpcWarm(benchmark::State& state) {
  run(
      state,
      [] {
        return std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(),
                                                       bench_settings());
      },
      false);
}
void BM_MpcCold(benchmark::State& state) {
  run(
      state,
      [] {
        return std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(),
                                                       bench_settings());
      },
      true);
}
void BM_Pid(benchmark::State& state) {
  run(
      state,
      [] {
        return std::make_unique<pamctl::PidController>(pamctl::PidGains::simulated_rig(),
                                                       pamctl::PlantModel::simulated_rig());
      },
      false);
}

BENCHMARK(BM_MpcWarm)->Iterations(600)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcCold)->Iterations(200)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Pid)->Iterations(600)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
