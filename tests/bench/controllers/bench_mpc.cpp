// MPC solve-time benchmark. The MPC runs in closed loop on the rig simulator (smooth random
// reference, at the MPC's grid step: 10 Hz, or 100 Hz for the loop-rate MPC; 2.1 N) so every
// solve sees a realistic, changing problem; only update() is timed. Per-solve wall and thread
// CPU times are collected and reported as median and p99 counters. The condensed program (the
// default) runs against the full one (BM_MpcWarmFull, BM_MpcColdFull) in the same run; the
// cold variants discard the warm start before every solve (the first-tick cost).
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/sim/simulator.hpp>

namespace {

// CPU time of this thread [ms]: what a solve costs, independent of the machine's load.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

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
  // The controller's grid step (a loop-rate MPC runs its loop at it) and whole preview.
  const double dt = mpc ? mpc->settings().dt_s : 0.1;
  std::vector<double> preview(controller->preview_ticks(dt));
  std::vector<double> ms, cpu;
  ms.reserve(100000);
  cpu.reserve(100000);
  double iterations = 0.0;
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
    const double c0 = thread_cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    const pamctl::ControlOutput out = controller->update(in);
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_ms();
    state.PauseTiming();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    cpu.push_back(c1 - c0);
    if (mpc) iterations += mpc->last_solve().iterations;
    s = rig.step(out.command_kpa, dt);
    t += dt;
    state.ResumeTiming();
  }
  // Wall time (what the loop waits) and thread CPU time (what the solve costs) per update;
  // 1 ms = 1 % of the 100 ms period.
  state.counters["median_ms"] = percentile(ms, 0.5);
  state.counters["p99_ms"] = percentile(ms, 0.99);
  state.counters["cpu_median_ms"] = percentile(cpu, 0.5);
  state.counters["cpu_p99_ms"] = percentile(cpu, 0.99);
  state.counters["iterations"] = iterations / static_cast<double>(ms.size());
}

pamctl::MpcSettings bench_settings() {
  pamctl::MpcSettings s = pamctl::MpcSettings::simulated_rig();
  s.horizon = 20;
  s.deadline_ms = 1000.0;  // measure the solve, not the deadline
  return s;
}

pamctl::MpcSettings full_settings() {
  pamctl::MpcSettings s = bench_settings();
  s.condensed = false;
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
// Baseline for the condensed program: the full one (pressures, lengths and slacks as
// variables, the model as equality rows), the controller's program before it.
void BM_MpcWarmFull(benchmark::State& state) {
  run(
      state,
      [] {
        return std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(),
                                                       full_settings());
      },
      false);
}
void BM_MpcColdFull(benchmark::State& state) {
  run(
      state,
      [] {
        return std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(),
                                                       full_settings());
      },
      true);
}
// The floor: two moves over the horizon, so what is left is Ipopt's own cost per solve.
void BM_MpcWarmTwoMoves(benchmark::State& state) {
  run(
      state,
      [] {
        pamctl::MpcSettings s = bench_settings();
        s.move_blocks = 2;
        return std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(), s);
      },
      false);
}
// The MPC at the loop rate: a 100 Hz loop solving every tick on a 10 ms grid with a 2 s
// horizon (N = 200), moves blocked to `state.range(0)` knots.
void BM_MpcLoopRate(benchmark::State& state) {
  const int knots = static_cast<int>(state.range(0));
  run(
      state,
      [knots] {
        pamctl::MpcSettings s = bench_settings();
        s.dt_s = 0.01;
        s.horizon = 200;
        s.move_blocks = knots;
        return std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(), s);
      },
      false);
}
// Baseline for the fill/exhaust regulator: the same preset with one lag for both directions
// (the regulator rows then reduce to the linear zero-order hold).
void BM_MpcWarmOneLag(benchmark::State& state) {
  run(
      state,
      [] {
        pamctl::PlantModel m = pamctl::PlantModel::simulated_rig();
        m.exhaust_lag_s = m.pressure_lag_s;
        return std::make_unique<pamctl::MpcController>(m, bench_settings());
      },
      false);
}
// Baseline for the warm start: the recipe, which restarts every warm solve at
// mu_init = 1e-4 (the solution's own multipliers sit near mu = 1e-6).
void BM_MpcWarmMu1e4(benchmark::State& state) {
  run(
      state,
      [] {
        pamctl::MpcSettings s = bench_settings();
        s.warm_mu_init = 1e-4;
        return std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(), s);
      },
      false);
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
BENCHMARK(BM_MpcWarmFull)->Iterations(600)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcWarmTwoMoves)->Iterations(600)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcLoopRate)->Arg(10)->Arg(20)->Iterations(3000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcColdFull)->Iterations(200)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcWarmOneLag)->Iterations(600)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MpcWarmMu1e4)->Iterations(600)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Pid)->Iterations(600)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
