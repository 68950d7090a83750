// Phenomena of the rig simulator (paper Section 2.4), one test each.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/sim/simulator.hpp>

namespace pamctl {
namespace {

/// Holds `command_kpa` for `seconds` at 100 Hz and returns the last sample.
Sample hold(RigSimulator& sim, double command_kpa, double seconds) {
  Sample s;
  const int n = static_cast<int>(std::lround(seconds * 100.0));
  for (int k = 0; k < n; ++k) s = sim.step(command_kpa, 0.01);
  return s;
}

TEST(RigSimulator, RestLengthIs100mm) {
  RigSimulator sim(SimulatorParams::paper(), 3);
  sim.set_load(0.0);
  sim.reset(3);
  const Sample s = hold(sim, 0.0, 2.0);
  EXPECT_NEAR(s.length_mm, 100.0, 0.1);
  EXPECT_NEAR(s.pressure_kpa, 0.0, 1.0);
}

TEST(RigSimulator, FullPressureLengthIsAbout83mmUnderLightLoad) {
  RigSimulator sim(SimulatorParams::paper(), 3);
  sim.set_load(1.0);
  const Sample s = hold(sim, 300.0, 10.0);
  EXPECT_NEAR(s.pressure_kpa, 300.0, 1.5);
  EXPECT_NEAR(s.length_mm, 83.0, 1.0);
}

TEST(RigSimulator, MoreLoadContractsLess) {
  double len[2];
  for (int i = 0; i < 2; ++i) {
    RigSimulator sim(SimulatorParams::paper(), 3);
    sim.set_load(i == 0 ? 1.0 : 3.0);
    len[i] = hold(sim, 300.0, 10.0).length_mm;
  }
  EXPECT_GT(len[1] - len[0], 0.5);
}

TEST(RigSimulator, SameSeedSameSamplesOtherSeedOtherNoise) {
  auto run = [](std::uint64_t seed) {
    RigSimulator sim(SimulatorParams::paper(), seed);
    sim.set_load(1.7);
    std::vector<double> out;
    for (int k = 0; k < 300; ++k) {
      const Sample s = sim.step(k < 150 ? 200.0 : 50.0, 0.1);
      out.insert(out.end(), {s.time_s, s.pressure_kpa, s.fiber, s.load_n, s.length_mm});
    }
    return out;
  };
  const auto a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Different seeds differ by noise only, not by physics.
  double max_length_diff = 0.0;
  for (std::size_t i = 4; i < a.size(); i += 5)
    max_length_diff = std::max(max_length_diff, std::abs(a[i] - c[i]));
  EXPECT_LT(max_length_diff, 0.2);
}

TEST(RigSimulator, ResetRestoresTheInitialState) {
  RigSimulator sim(SimulatorParams::paper(), 5);
  sim.set_load(2.0);
  sim.reset(5);  // starts at rest under the current load
  const Sample first = sim.step(100.0, 0.1);
  (void)hold(sim, 300.0, 20.0);
  sim.reset(5);
  EXPECT_EQ(sim.time_s(), 0.0);
  const Sample again = sim.step(100.0, 0.1);
  EXPECT_EQ(first.fiber, again.fiber);
  EXPECT_EQ(first.length_mm, again.length_mm);
}

TEST(RigSimulator, ValidateNamesTheField) {
  SimulatorParams p = SimulatorParams::paper();
  p.regulator.dead_time_s = -1.0;
  try {
    p.validate();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "SimulatorParams.regulator.dead_time_s");
    EXPECT_NE(std::string(e.what()).find("[0, 1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RigSimulator(p, 1), ConfigError);
  EXPECT_NO_THROW(SimulatorParams::paper().validate());
}

}  // namespace
}  // namespace pamctl
