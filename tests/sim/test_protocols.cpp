// The paper's protocols (Section 3.1) and the simulated data sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include <pamctl/error.hpp>
#include <pamctl/sim/protocols.hpp>

namespace pamctl {
namespace {

TEST(Protocols, StepLevelsAndTiming) {
  const auto c = command_profile(Pattern::kStep, 65.0, 10.0, 1);
  ASSERT_EQ(c.size(), 650u);
  for (int level = 0; level <= 6; ++level) {
    EXPECT_DOUBLE_EQ(c[level * 50], 50.0 * level);       // start of each 5 s level
    EXPECT_DOUBLE_EQ(c[level * 50 + 49], 50.0 * level);  // end of it
  }
  for (int k = 7; k <= 12; ++k) EXPECT_DOUBLE_EQ(c[k * 50 + 10], 50.0 * (12 - k));
  EXPECT_DOUBLE_EQ(*std::max_element(c.begin(), c.end()), 300.0);
}

TEST(Protocols, TrianglePeakAndSlope) {
  const auto c = command_profile(Pattern::kTriangle, 60.0, 10.0, 1);
  ASSERT_EQ(c.size(), 600u);
  EXPECT_DOUBLE_EQ(c[0], 0.0);
  EXPECT_DOUBLE_EQ(c[300], 300.0);
  EXPECT_NEAR(c[150], 150.0, 1e-9);
  EXPECT_NEAR(c[450], 150.0, 1e-9);
  EXPECT_NEAR(c[1] - c[0], 1.0, 1e-9);  // 10 kPa/s at 10 Hz
}

TEST(Protocols, RandomRangeAndPeriod) {
  const auto c = command_profile(Pattern::kRandom, 60.0, 10.0, 42);
  ASSERT_EQ(c.size(), 600u);
  std::set<double> levels;
  for (std::size_t k = 0; k < c.size(); ++k) {
    EXPECT_GE(c[k], 10.0);
    EXPECT_LE(c[k], 300.0);
    if (k % 40 != 0) {
      EXPECT_EQ(c[k], c[k - 1]) << "changed inside a 4 s hold at " << k;
    }
    levels.insert(c[k]);
  }
  EXPECT_EQ(levels.size(), 15u);
  EXPECT_EQ(c, command_profile(Pattern::kRandom, 60.0, 10.0, 42));
  EXPECT_NE(c, command_profile(Pattern::kRandom, 60.0, 10.0, 43));
}

TEST(Protocols, ManualIsSmoothAndInRange) {
  const auto c = command_profile(Pattern::kManual, 120.0, 10.0, 7);
  ASSERT_EQ(c.size(), 1200u);
  double max_jump = 0.0;
  for (std::size_t k = 1; k < c.size(); ++k)
    max_jump = std::max(max_jump, std::abs(c[k] - c[k - 1]));
  EXPECT_LT(max_jump, 30.0);  // no steps: at most ~ 300 kPa over 2 s
  EXPECT_GT(*std::max_element(c.begin(), c.end()) - *std::min_element(c.begin(), c.end()), 150.0);
  for (double v : c) EXPECT_TRUE(v >= 0.0 && v <= 300.0);
}

TEST(Protocols, NamesRoundTripAndBadNamesThrow) {
  for (Pattern p : {Pattern::kStep, Pattern::kTriangle, Pattern::kRandom, Pattern::kManual})
    EXPECT_EQ(pattern_from_string(to_string(p)), p);
  EXPECT_THROW(pattern_from_string("sine"), ConfigError);
  EXPECT_EQ(protocol_set_from_string("test"), ProtocolSet::kTest);
  EXPECT_THROW(protocol_set_from_string("Train"), ConfigError);
  EXPECT_THROW(command_profile(Pattern::kStep, 0.0, 10.0, 1), ConfigError);
  EXPECT_THROW(command_profile(Pattern::kStep, 10.0, -1.0, 1), ConfigError);
}

TEST(SimulateSet, TrainComposition) {
  const Dataset d = simulate_set(ProtocolSet::kTrain);
  const auto runs = d.runs();
  ASSERT_EQ(runs.size(), 12u);
  const double loads[] = {1.2, 1.7, 2.1, 2.6};
  const char* patterns[] = {"step", "triangle", "random"};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i].run, static_cast<std::int64_t>(i));
    EXPECT_EQ(runs[i].pattern, patterns[i / 4]);
    EXPECT_EQ(runs[i].size(), i < 4 ? 650u : 600u);
    const ColumnView t = d.view(col::kTime, runs[i]);
    EXPECT_EQ(t[0], 0.0);
    EXPECT_NEAR(t[10], 1.0, 1e-12);
    const ColumnView f = d.view(col::kLoad, runs[i]);
    double mean = 0.0;
    for (double v : f) mean += v / static_cast<double>(f.size);
    EXPECT_NEAR(mean, loads[i % 4], 0.01);
  }
  EXPECT_EQ(d.meta("set"), "train");
  EXPECT_EQ(d.meta("sim_seed"), "1");
  EXPECT_EQ(d.meta("rate_hz"), "10");
}

TEST(SimulateSet, TestAndManualComposition) {
  const Dataset t = simulate_set(ProtocolSet::kTest);
  EXPECT_EQ(t.runs().size(), 9u);
  const Dataset m = simulate_set(ProtocolSet::kManual);
  const auto runs = m.runs();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].pattern, "manual");
  EXPECT_EQ(runs[0].size(), 1200u);
  EXPECT_NEAR(m.view(col::kLoad, runs[0])[100], 1.5, 0.05);
}

TEST(SimulateSet, OptionsAreValidated) {
  SimulateOptions o;
  o.rate_hz = 0.0;
  EXPECT_THROW(simulate_set(ProtocolSet::kTrain, o), ConfigError);
  o.rate_hz = 20.0;
  const Dataset d = simulate_set(ProtocolSet::kManual, o);
  EXPECT_EQ(d.rows(), 2400u);
}

}  // namespace
}  // namespace pamctl
