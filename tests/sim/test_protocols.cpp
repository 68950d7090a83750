// The paper's protocols (Section 3.1) and the simulated data sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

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

// Dwell: levels held 2-15 s after jumps and ramps of every size, half of them small moves.
TEST(Protocols, DwellHoldsLevelsAfterJumpsAndRampsOfEverySize) {
  const auto c = command_profile(Pattern::kDwell, 600.0, 10.0, 5);
  ASSERT_EQ(c.size(), 6000u);
  EXPECT_EQ(c, command_profile(Pattern::kDwell, 600.0, 10.0, 5));
  EXPECT_NE(c, command_profile(Pattern::kDwell, 600.0, 10.0, 6));
  // Split into holds (constant stretches) and the moves between them.
  std::vector<std::size_t> holds;  // lengths of the constant stretches [samples]
  std::vector<double> moves;       // level changes between consecutive holds [kPa]
  int jumps = 0, ramps = 0;
  std::size_t run = 1, move_len = 0;
  double last_level = c[0];
  for (std::size_t k = 1; k < c.size(); ++k) {
    EXPECT_TRUE(c[k] >= 0.0 && c[k] <= 300.0) << k;
    if (c[k] == c[k - 1]) {
      if (run == 0) {  // a hold starts: the move before it ended
        moves.push_back(c[k] - last_level);
        (move_len <= 1 ? jumps : ramps)++;
        move_len = 0;
      }
      ++run;
      continue;
    }
    if (run > 0) {
      holds.push_back(run);
      last_level = c[k - 1];
    }
    run = 0;
    ++move_len;
  }
  ASSERT_GT(holds.size(), 30u);
  // Every hold but the first (from rest) and last (cut by the run end) lasts 2-15 s.
  for (std::size_t i = 1; i < holds.size(); ++i) {
    EXPECT_GE(holds[i], 19u) << "hold " << i;
    EXPECT_LE(holds[i], 151u) << "hold " << i;
  }
  EXPECT_GT(*std::max_element(holds.begin(), holds.end()), 120u);  // some beyond 12 s
  const auto small =
      std::count_if(moves.begin(), moves.end(), [](double m) { return std::abs(m) <= 60.0; });
  EXPECT_GT(small, static_cast<long>(moves.size() / 3));
  EXPECT_GT(*std::max_element(moves.begin(), moves.end()), 100.0);
  EXPECT_LT(*std::min_element(moves.begin(), moves.end()), -100.0);
  EXPECT_GT(jumps, 5);
  EXPECT_GT(ramps, 10);
}

// Glide: smooth, with reversals of the pressure between its ends (minor loops).
TEST(Protocols, GlideIsSmoothWithMinorReversals) {
  const auto c = command_profile(Pattern::kGlide, 600.0, 10.0, 5);
  ASSERT_EQ(c.size(), 6000u);
  double max_jump = 0.0;
  for (std::size_t k = 1; k < c.size(); ++k) {
    max_jump = std::max(max_jump, std::abs(c[k] - c[k - 1]));
    EXPECT_TRUE(c[k] >= 0.0 && c[k] <= 300.0) << k;
  }
  EXPECT_LT(max_jump, 50.0);  // a 300 kPa glide over 1 s at most: no steps
  // Turning points (direction reversals) strictly inside the range, with the excursion
  // from the previous turning point.
  int interior_small = 0, interior = 0;
  double prev_turn = c[0];
  int dir = 0;
  for (std::size_t k = 1; k < c.size(); ++k) {
    const double d = c[k] - c[k - 1];
    if (d == 0.0) continue;
    const int s = d > 0 ? 1 : -1;
    if (dir != 0 && s != dir) {
      const double turn = c[k - 1];
      if (turn > 20.0 && turn < 280.0) {
        ++interior;
        if (std::abs(turn - prev_turn) <= 80.0) ++interior_small;
      }
      prev_turn = turn;
    }
    dir = s;
  }
  EXPECT_GT(interior, 20);
  EXPECT_GT(interior_small, 8);
  EXPECT_EQ(c, command_profile(Pattern::kGlide, 600.0, 10.0, 5));
}

TEST(Protocols, NamesRoundTripAndBadNamesThrow) {
  for (Pattern p : {Pattern::kStep, Pattern::kTriangle, Pattern::kRandom, Pattern::kManual,
                    Pattern::kDwell, Pattern::kGlide})
    EXPECT_EQ(pattern_from_string(to_string(p)), p);
  EXPECT_EQ(protocol_set_from_string("train-rich"), ProtocolSet::kTrainRich);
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

// train-rich: the train set unchanged, then dwell and glide at the same loads.
TEST(SimulateSet, TrainRichIsTrainThenDwellAndGlide) {
  const Dataset train = simulate_set(ProtocolSet::kTrain);
  const Dataset rich = simulate_set(ProtocolSet::kTrainRich);
  const auto runs = rich.runs();
  ASSERT_EQ(runs.size(), 20u);
  ASSERT_EQ(rich.rows(), train.rows() + 8u * 1200u);
  const std::vector<std::string> cols = {col::kPressure, col::kFiber, col::kLength, col::kCommand};
  const Eigen::MatrixXd a = train.matrix(cols), b = rich.matrix(cols);
  EXPECT_TRUE(a == b.topRows(a.rows()));  // bit-identical: the paper's runs come first
  const double loads[] = {1.2, 1.7, 2.1, 2.6};
  for (std::size_t i = 12; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i].pattern, i < 16 ? "dwell" : "glide");
    EXPECT_EQ(runs[i].size(), 1200u);
    EXPECT_NEAR(rich.view(col::kLoad, runs[i])[600], loads[i % 4], 0.05);
  }
  EXPECT_EQ(rich.meta("set"), "train-rich");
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
