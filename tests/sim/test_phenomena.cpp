// The phenomena of the paper's Section 2.4 and Section 2.6 on the simulator, one test each.
#include <gtest/gtest.h>

#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

namespace pamctl {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Runs `profile` (one command per dt_s) and returns the samples.
std::vector<Sample> run(RigSimulator& sim, const std::vector<double>& profile, double dt_s) {
  std::vector<Sample> out;
  out.reserve(profile.size());
  for (double c : profile) out.push_back(sim.step(c, dt_s));
  return out;
}

/// Mean of `field` over the samples with pressure within 3 kPa of `p_kpa` while rising
/// (rising = true) or falling, between samples [begin, end).
double branch_mean(const std::vector<Sample>& s, double Sample::*field, double p_kpa, bool rising,
                   std::size_t begin, std::size_t end) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t k = std::max<std::size_t>(begin, 1); k < end; ++k) {
    const bool up = s[k].command_kpa > s[k - 1].command_kpa;
    const bool down = s[k].command_kpa < s[k - 1].command_kpa;
    if ((rising ? up : down) && std::abs(s[k].pressure_kpa - p_kpa) < 3.0) {
      sum += s[k].*field;
      ++n;
    }
  }
  EXPECT_GT(n, 0) << "no sample near " << p_kpa << " kPa";
  return n > 0 ? sum / n : NAN;
}

TEST(Phenomena, StepIsRealTimeSafeByContract) {
  RigSimulator sim;
  static_assert(noexcept(sim.step(0.0, 0.0)), "step() must be noexcept");
  const Sample s = sim.step(std::nan(""), 0.1);  // non-finite command = vent
  EXPECT_EQ(s.command_kpa, 0.0);
  const Sample z = sim.step(100.0, 0.0);  // no time passes
  EXPECT_NEAR(z.time_s, 0.1, 1e-12);
}

TEST(Phenomena, BendRadiusFollowsEquation1) {
  const RigSimulator sim;
  const FiberParams& f = sim.params().fiber;
  const double th = f.theta0_deg * kPi / 180.0;
  // At l = l0 the fiber keeps its braided helix: R = r0 / sin^2(theta0).
  EXPECT_NEAR(sim.bend_radius_mm(f.l0_mm), f.r0_mm / (std::sin(th) * std::sin(th)), 1e-9);
  // Shorter muscle, tighter helix: R(83 mm) from the helix geometry directly.
  const double cos_t = 0.83 * std::cos(th);
  EXPECT_NEAR(sim.bend_radius_mm(83.0), f.r0_mm / (std::sin(th) * std::sqrt(1 - cos_t * cos_t)),
              1e-9);
  EXPECT_LT(sim.bend_radius_mm(83.0), sim.bend_radius_mm(100.0));
}

TEST(Phenomena, RegulatorDeadTimeAndLag) {
  RigSimulator sim(SimulatorParams::paper(), 1);
  const RegulatorParams& r = sim.params().regulator;
  // Before the dead time has elapsed nothing reaches the muscle.
  (void)sim.step(200.0, r.dead_time_s - 0.005);
  EXPECT_EQ(sim.true_pressure_kpa(), 0.0);
  // The measured pressure lags the command: far from 200 kPa shortly after, close later.
  Sample s = sim.step(200.0, 0.1);
  EXPECT_LT(s.pressure_kpa, 120.0);
  EXPECT_GT(s.pressure_kpa, 5.0);
  for (int k = 0; k < 30; ++k) s = sim.step(200.0, 0.1);
  EXPECT_NEAR(s.pressure_kpa, 200.0, 1.5);
  // Filling is slower than exhausting: time to cover 63 % of a 100 kPa change.
  auto time_to = [&](double from, double to) {
    RigSimulator t(SimulatorParams::paper(), 1);
    for (int k = 0; k < 500; ++k) (void)t.step(from, 0.01);
    const double target = from + 0.63 * (to - from);
    for (int k = 1; k < 1000; ++k) {
      (void)t.step(to, 0.001);
      if ((to - t.true_pressure_kpa()) * (to - from) <= (to - target) * (to - from))
        return k * 0.001;
    }
    return 1.0;
  };
  const double fill = time_to(100.0, 200.0), exhaust = time_to(200.0, 100.0);
  EXPECT_GT(fill, exhaust);
  EXPECT_GT(fill, r.dead_time_s);
}

TEST(Phenomena, RateLimitedPressure) {
  RigSimulator sim(SimulatorParams::paper(), 1);
  double prev = 0.0, max_rate = 0.0;
  for (int k = 0; k < 1000; ++k) {
    (void)sim.step(450.0, 0.001);
    max_rate = std::max(max_rate, (sim.true_pressure_kpa() - prev) / 0.001);
    prev = sim.true_pressure_kpa();
  }
  EXPECT_LE(max_rate, sim.params().regulator.rate_limit_kpa_per_s * (1 + 1e-9));
  EXPECT_GT(max_rate, 0.9 * sim.params().regulator.rate_limit_kpa_per_s);
}

TEST(Phenomena, LengthLagsPressureWithWellDampedMechanics) {
  RigSimulator sim(SimulatorParams::paper(), 1);
  sim.set_load(1.2);
  sim.reset(1);
  std::vector<double> len;
  for (int k = 0; k < 300; ++k) len.push_back(sim.step(200.0, 0.01).length_mm);
  const double final_mm = len.back();
  // Monotone approach (well damped): no overshoot beyond the final value by > 0.2 mm.
  double min_mm = 1e9;
  for (double l : len) min_mm = std::min(min_mm, l);
  EXPECT_GT(min_mm, final_mm - 0.2);
  EXPECT_GT(len[20] - final_mm, 2.0);  // 0.2 s after the command it is still far
}

TEST(Phenomena, HysteresisLoopWidthOnSlowTriangle) {
  // Fig. 4: 0 -> 300 -> 0 kPa over 60 s, five cycles; a loop of a few mm.
  RigSimulator sim(SimulatorParams::paper(), 2);
  sim.set_load(1.0);
  sim.reset(2);
  auto cmd = command_profile(Pattern::kTriangle, 300.0, 10.0, 0);
  cmd.resize(cmd.size() + 200, 0.0);  // then 20 s vented
  const auto s = run(sim, cmd, 0.1);
  for (double p : {100.0, 150.0, 200.0}) {
    const double up = branch_mean(s, &Sample::length_mm, p, true, 600, 3000);
    const double down = branch_mean(s, &Sample::length_mm, p, false, 600, 3000);
    EXPECT_GT(up - down, 1.5) << "at " << p << " kPa";  // friction: longer when inflating
    EXPECT_LT(up - down, 6.0) << "at " << p << " kPa";
  }
  // No friction without pressure: vented, the muscle creeps back to rest.
  EXPECT_NEAR(s.back().length_mm, s[0].length_mm, 0.1);
}

TEST(Phenomena, FiberFallsAsTheMuscleContracts) {
  // Macrobending (Fig. 5): at each load the sensor output falls with the length.
  RigSimulator sim(SimulatorParams::paper(), 4);
  sim.set_load(1.0);
  const auto s = run(sim, command_profile(Pattern::kTriangle, 30.0, 10.0, 0), 0.1);
  const double rest = s[5].fiber, contracted = s[299].fiber;
  EXPECT_LT(contracted, 0.85 * rest);
  EXPECT_LT(s[299].length_mm, 86.0);
}

TEST(Phenomena, LoadEffectOnFiberAtFixedLength) {
  // Microbending from the sleeve tension: same held length, more load, less light.
  double fiber[2];
  for (int i = 0; i < 2; ++i) {
    RigSimulator sim(SimulatorParams::paper(), 5);
    sim.set_load(i == 0 ? 1.0 : 3.0);
    sim.hold_length(100.0);
    Sample s;
    for (int k = 0; k < 50; ++k) s = sim.step(0.0, 0.1);
    EXPECT_DOUBLE_EQ(sim.true_length_mm(), 100.0);
    fiber[i] = s.fiber;
  }
  EXPECT_LT(fiber[1], fiber[0] - 0.02);  // well above noise and ADC step (~1 mV)
}

TEST(Phenomena, LoadEffectOnFiberAtEqualLength) {
  // Fig. 5: under a larger load the same length is reached at a higher pressure, and the
  // sensor output there is lower (microbending from tension and pressure).
  double fiber[2], pressure[2];
  for (int i = 0; i < 2; ++i) {
    RigSimulator sim(SimulatorParams::paper(), 5);
    sim.set_load(i == 0 ? 1.0 : 3.0);
    sim.reset(5);
    const auto s = run(sim, command_profile(Pattern::kTriangle, 30.0, 10.0, 0), 0.1);
    std::size_t k = 0;
    while (k + 1 < s.size() && s[k].length_mm > 90.0) ++k;
    ASSERT_LT(k + 1, s.size());
    fiber[i] = s[k].fiber;
    pressure[i] = s[k].pressure_kpa;
  }
  EXPECT_GT(pressure[1], pressure[0]);
  EXPECT_LT(fiber[1], fiber[0] - 0.02);
}

TEST(Phenomena, PressureEffectOnFiberAtFixedLengthWithHysteresis) {
  // Fig. 6: both ends clamped at the initial length; the output still changes with pressure,
  // with a hysteresis loop.
  RigSimulator sim(SimulatorParams::paper(), 6);
  sim.set_load(1.0);
  sim.reset(6);
  sim.hold_length(100.0);
  const auto s = run(sim, command_profile(Pattern::kTriangle, 120.0, 10.0, 0), 0.1);
  for (const Sample& x : s) ASSERT_NEAR(x.length_mm, 100.0, 0.05);
  EXPECT_LT(s[300].fiber, s[0].fiber - 0.1);  // 300 kPa vs vented
  // Second cycle: falling branch below the rising one at mid pressure (its own hysteresis).
  const double up = branch_mean(s, &Sample::fiber, 150.0, true, 600, 1200);
  const double down = branch_mean(s, &Sample::fiber, 150.0, false, 600, 1200);
  EXPECT_GT(up - down, 0.005);
}

TEST(Phenomena, FirstCycleDiffersFromLaterOnes) {
  // Fig. 6: the first loop differs from the later ones (history); later loops repeat.
  RigSimulator sim(SimulatorParams::paper(), 7);
  sim.set_load(1.0);
  sim.reset(7);
  sim.hold_length(100.0);
  const auto s = run(sim, command_profile(Pattern::kTriangle, 180.0, 10.0, 0), 0.1);
  const double first = branch_mean(s, &Sample::fiber, 150.0, true, 0, 600);
  const double second = branch_mean(s, &Sample::fiber, 150.0, true, 600, 1200);
  const double third = branch_mean(s, &Sample::fiber, 150.0, true, 1200, 1800);
  EXPECT_GT(std::abs(first - second), 4.0 * std::abs(second - third));
  EXPECT_GT(std::abs(first - second), 0.003);
}

TEST(Phenomena, DriftAndNoiseAreSmall) {
  // Sensor noise and LED drift stay well below the 0.3 mm an estimator must resolve: at a
  // constant state the fiber output moves by less than 0.3 % over a minute.
  RigSimulator sim(SimulatorParams::paper(), 8);
  sim.set_load(1.5);
  sim.reset(8);
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k < 600; ++k) {
    const double v = sim.step(0.0, 0.1).fiber;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GT(hi, lo);  // there is noise
  EXPECT_LT((hi - lo) / hi, 0.003);
}

}  // namespace
}  // namespace pamctl
