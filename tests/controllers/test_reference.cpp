#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/controllers/reference.hpp>
#include <pamctl/error.hpp>

namespace pamctl {
namespace {

TEST(Reference, TriangleHitsItsCornersAtTheRightTimes) {
  TriangleReference tri;  // 85-99 mm, 0.05 Hz
  EXPECT_DOUBLE_EQ(tri.at(0.0), 99.0);
  EXPECT_NEAR(tri.at(10.0), 85.0, 1e-12);
  EXPECT_NEAR(tri.at(20.0), 99.0, 1e-12);
  EXPECT_NEAR(tri.at(5.0), 92.0, 1e-12);
  EXPECT_FALSE(tri.jumps_between(0.0, 100.0));
}

TEST(Reference, SineStaysInsideItsRange) {
  SineReference sine;
  for (double t = 0.0; t < 40.0; t += 0.37) {
    EXPECT_GE(sine.at(t), 85.0 - 1e-12);
    EXPECT_LE(sine.at(t), 99.0 + 1e-12);
  }
  EXPECT_NEAR(sine.at(10.0), 85.0, 1e-9);
}

TEST(Reference, StepsJumpEveryHold) {
  ReferenceSettings s;
  s.hold_s = 6.0;
  StepReference step(s);
  EXPECT_DOUBLE_EQ(step.at(0.0), 99.0);
  EXPECT_DOUBLE_EQ(step.at(5.9), 99.0);
  EXPECT_NE(step.at(6.0), 99.0);
  EXPECT_TRUE(step.jumps_between(5.95, 6.05));
  EXPECT_FALSE(step.jumps_between(6.05, 6.15));
}

TEST(Reference, RandomIsDeterministicInRangeAndSmoothWhenAsked) {
  ReferenceSettings s;
  s.seed = 7;
  RandomReference a(s), b(s);
  s.seed = 8;
  RandomReference c(s);
  bool differs = false;
  for (int k = 0; k < 50; ++k) {
    EXPECT_EQ(a.level(k), b.level(k));
    EXPECT_GE(a.level(k), 85.0);
    EXPECT_LT(a.level(k), 99.0);
    differs |= a.level(k) != c.level(k);
  }
  EXPECT_TRUE(differs);
  s.seed = 7;
  RandomReference smooth(s, true);
  EXPECT_EQ(smooth.kind(), "smooth-random");
  // Continuous with a bounded slope: no jump larger than the raised cosine allows.
  const double max_slope = 3.14159265 / 2.0 * 14.0 / s.hold_s;  // [mm/s]
  for (double t = 0.0; t < 60.0; t += 0.01)
    EXPECT_LE(std::abs(smooth.at(t + 0.01) - smooth.at(t)), max_slope * 0.01 + 1e-9) << t;
  EXPECT_NEAR(smooth.at(2 * s.hold_s), a.level(2), 1e-12);
}

TEST(Reference, PreviewMatchesAt) {
  TriangleReference tri;
  double out[5];
  tri.preview(3.0, 0.1, 5, out);
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(out[k], tri.at(3.0 + 0.1 * (k + 1)));
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Reference, CsvInterpolatesAndJumps) {
  const std::string path =
      write_temp("ref_ok.csv", "# comment\ntime_s,reference_mm\n0,90\n10,95\n10,88\n20,88\n");
  CsvReference ref(path);
  EXPECT_DOUBLE_EQ(ref.at(-1.0), 90.0);
  EXPECT_DOUBLE_EQ(ref.at(5.0), 92.5);
  EXPECT_DOUBLE_EQ(ref.at(10.0), 88.0);
  EXPECT_DOUBLE_EQ(ref.at(30.0), 88.0);
  EXPECT_TRUE(ref.jumps_between(9.95, 10.05));
  EXPECT_FALSE(ref.jumps_between(10.05, 19.0));
  EXPECT_EQ(make_reference(path)->kind(), "csv");
}

// A plateau change written as a short ramp (faster than the muscle can follow) is a step for
// the metrics, like a jump; a slow ramp is not; a run of steep segments one way is one step.
TEST(Reference, CsvSteepRampsAreStepsAndSlowRampsAreNot) {
  const std::vector<std::pair<double, double>> pts = {
      {0.0, 95.0},  {10.0, 95.0}, {10.2, 90.0},  // 25 mm/s: a step at 10 s
      {20.0, 90.0}, {30.0, 95.0},                // 0.5 mm/s: a ramp, no step
      {40.0, 95.0}, {40.1, 92.0}, {40.3, 86.0},  // 30 mm/s twice, one way: one step at 40 s
      {45.0, 86.0}, {45.0, 92.0},                // a jump
      {45.1, 86.0}};                             // steep back down at once: the same step
  const CsvReference ref(pts, "ramps");
  EXPECT_EQ(ref.step_times_s(), (std::vector<double>{10.0, 40.0, 45.0}));
  EXPECT_TRUE(ref.jumps_between(9.95, 10.05));
  EXPECT_FALSE(ref.jumps_between(10.05, 39.95));  // the slow ramp
  EXPECT_TRUE(ref.jumps_between(39.95, 40.05));
  EXPECT_FALSE(ref.jumps_between(40.05, 44.95));  // the second steep segment is the same step
  EXPECT_TRUE(ref.jumps_between(44.95, 45.05));
  EXPECT_DOUBLE_EQ(ref.at(10.1), 92.5);  // the ramp itself is still followed as written
  // 26 mm/s as the threshold: the 25 mm/s ramp is no step; infinity: only jumps are.
  EXPECT_EQ(CsvReference(pts, "ramps", 26.0).step_times_s(), (std::vector<double>{40.0, 45.0}));
  EXPECT_EQ(CsvReference(pts, "ramps", std::numeric_limits<double>::infinity()).step_times_s(),
            (std::vector<double>{45.0}));
  try {
    (void)CsvReference(pts, "ramps", 0.0);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("step_slope_mm_per_s"), std::string::npos) << e.what();
  }
  // make_reference passes the settings' slope to a CSV file.
  const std::string path =
      write_temp("ref_ramp.csv", "time_s,reference_mm\n0,95\n10,95\n10.2,90\n20,90\n");
  EXPECT_TRUE(make_reference(path)->jumps_between(9.95, 10.05));
  ReferenceSettings only_jumps;
  only_jumps.step_slope_mm_per_s = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(make_reference(path, only_jumps)->jumps_between(9.95, 10.05));
}

TEST(Reference, CsvErrorsNameFileLineAndColumn) {
  const std::string path = write_temp("ref_bad.csv", "time_s,reference_mm\n0,90\n1,abc\n");
  try {
    CsvReference ref(path);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(e.column(), "reference_mm");
  }
  const std::string back = write_temp("ref_back.csv", "time_s,reference_mm\n1,90\n0,91\n");
  EXPECT_THROW(CsvReference{back}, DataError);
  const std::string nohdr = write_temp("ref_nohdr.csv", "t,r\n0,90\n");
  EXPECT_THROW(CsvReference{nohdr}, DataError);
  EXPECT_THROW(CsvReference{"/nonexistent/ref.csv"}, DataError);
}

// make_reference refuses a CSV row outside the settings' range (the lengths the loop can
// reach) naming its line, and a near miss of a built-in name that is no file.
TEST(Reference, MakeReferenceChecksTheRangeAndNames) {
  const std::string path =
      write_temp("ref_high.csv", "time_s,reference_mm\n0,90\n# note\n5,99.5\n");
  try {
    (void)make_reference(path);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 4u);
    EXPECT_EQ(e.column(), "reference_mm");
    EXPECT_NE(std::string(e.what()).find("found 99.5 mm at time 5 s; expected 85 ... 99 mm"),
              std::string::npos)
        << e.what();
  }
  ReferenceSettings wide;
  wide.max_mm = 100.0;
  EXPECT_EQ(make_reference(path, wide)->kind(), "csv");
  EXPECT_NO_THROW(CsvReference{path});  // the reader alone has no range
  try {
    (void)make_reference("triangel");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'triangle'?"), std::string::npos)
        << e.what();
  }
}

TEST(Reference, SettingsValidate) {
  ReferenceSettings s;
  s.max_mm = 80.0;
  EXPECT_THROW(TriangleReference{s}, ConfigError);
  s = ReferenceSettings{};
  s.frequency_hz = 0.0;
  EXPECT_THROW(s.validate(), ConfigError);
}

}  // namespace
}  // namespace pamctl
