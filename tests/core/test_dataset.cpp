#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <pamctl/dataset.hpp>
#include <pamctl/error.hpp>
#include <pamctl/plant.hpp>

namespace pamctl {
namespace {

Dataset two_runs() {
  Dataset d;
  for (int r = 0; r < 2; ++r)
    for (int i = 0; i < 5; ++i) {
      Sample s;
      s.time_s = 0.1 * i;
      s.pressure_kpa = 10.0 * i + r;
      s.fiber = 1.0;
      d.append(s, r + 7, r == 0 ? "step" : "random");
    }
  return d;
}

TEST(Dataset, AppendCreatesStandardColumnsAndRuns) {
  const Dataset d = two_runs();
  EXPECT_EQ(d.rows(), 10u);
  EXPECT_TRUE(d.has_numeric("pressure_kpa"));
  EXPECT_TRUE(d.has_text("pattern"));
  EXPECT_TRUE(std::isnan(d.sample(3).length_mm));
  const auto runs = d.runs();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[1].begin, 5u);
  EXPECT_EQ(runs[1].end, 10u);
  EXPECT_EQ(runs[1].run, 8);
  EXPECT_EQ(runs[1].pattern, "random");
  EXPECT_DOUBLE_EQ(d.view("pressure_kpa", runs[1])[2], 21.0);
  const Eigen::MatrixXd m = d.matrix({"time_s", "pressure_kpa"}, runs[1]);
  EXPECT_EQ(m.rows(), 5);
  EXPECT_DOUBLE_EQ(m(4, 1), 41.0);
}

TEST(Dataset, MissingColumnNamesIt) {
  const Dataset d = two_runs();
  try {
    (void)d.numeric("strain");
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_EQ(e.column(), "strain");
    EXPECT_NE(std::string(e.what()).find("strain"), std::string::npos);
  }
}

TEST(Dataset, ColumnSizeMismatchIsRefused) {
  Dataset d = two_runs();
  EXPECT_THROW(d.set_numeric("x", std::vector<double>(3, 0.0)), DataError);
  d.set_numeric("x", std::vector<double>(10, 1.0));
  EXPECT_TRUE(d.has_numeric("x"));
}

TEST(Dataset, RemoveDropsOneColumnAndKeepsTheOthersInOrder) {
  Dataset d = two_runs();
  std::vector<std::string> names = d.column_names();
  ASSERT_TRUE(d.remove("pressure_kpa"));
  names.erase(std::find(names.begin(), names.end(), "pressure_kpa"));
  EXPECT_EQ(d.column_names(), names);
  EXPECT_EQ(d.rows(), 10u);
  EXPECT_FALSE(d.has("pressure_kpa"));
  EXPECT_FALSE(d.remove("pressure_kpa"));
  EXPECT_EQ(d.runs().size(), two_runs().runs().size());
  for (const std::string& n : names) ASSERT_TRUE(d.remove(n));
  EXPECT_EQ(d.rows(), 0u);
}

TEST(Dataset, SliceAndAppendRoundTrip) {
  const Dataset d = two_runs();
  Dataset a = d.slice(0, 5);
  a.append(d.slice(5, 10));
  EXPECT_EQ(a.rows(), 10u);
  EXPECT_EQ(a.numeric("pressure_kpa"), d.numeric("pressure_kpa"));
  EXPECT_THROW((void)d.slice(4, 11), DataError);
}

TEST(LoadProfile, InterpolatesAndHolds) {
  const LoadProfile p({{0.0, 1.0}, {10.0, 2.0}});
  EXPECT_DOUBLE_EQ(p.at(-1.0), 1.0);
  EXPECT_DOUBLE_EQ(p.at(5.0), 1.5);
  EXPECT_DOUBLE_EQ(p.at(20.0), 2.0);
  EXPECT_THROW(LoadProfile({{0.0, 1.0}, {0.0, 2.0}}), ConfigError);
  EXPECT_THROW(LoadProfile({{0.0, -1.0}}), ConfigError);
}

}  // namespace
}  // namespace pamctl
