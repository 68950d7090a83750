// The command timing of rig logs (<pamctl/command_timing.hpp>, docs/rig-log.md "Command
// timing"): what a log's metadata says, old closed-loop logs recognised, shifts within runs.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <pamctl/command_timing.hpp>
#include <pamctl/error.hpp>
#include <pamctl/rig_log.hpp>

namespace pamctl {
namespace {

// Two runs of 3 rows, commands 1 2 3 | 4 5 6.
Dataset two_runs(const std::string& header_metadata) {
  return parse_rig_log(header_metadata +
                           "time_s,pressure_kpa,fiber,command_kpa,run\n"
                           "0,0,1,1,0\n0.1,0,1,2,0\n0.2,0,1,3,0\n"
                           "0,0,1,4,1\n0.1,0,1,5,1\n0.2,0,1,6,1\n",
                       "log.csv");
}

TEST(CommandTiming, TheMetadataSaysIt) {
  EXPECT_EQ(command_timing(two_runs("# command_timing=ending\n"), "log.csv").shift_rows, 0);
  EXPECT_EQ(command_timing(two_runs("# command_timing=following\n"), "log.csv").shift_rows, 1);
  // Without the key: the convention, unless the log is an old closed-loop log.
  EXPECT_EQ(
      command_timing(two_runs("# command=pamctl simulate --out a.csv\n"), "log.csv").shift_rows, 0);
  EXPECT_EQ(command_timing(two_runs(""), "log.csv").shift_rows, 0);
  for (const char* old : {"# command=pamctl track --controller pid --out a.csv\n",
                          "# command=pamctl node control --rig r --log a.csv\n",
                          "# estimator=truth\n# controller=pid\n",
                          "# source=pamctl node control\n# command=pamctl predict --out a.csv\n"}) {
    const CommandTiming t = command_timing(two_runs(old), "log.csv");
    EXPECT_EQ(t.shift_rows, 1) << old;
    EXPECT_NE(t.reason.find("following interval"), std::string::npos) << t.reason;
  }
  // The key wins over the writer: a new track log.
  EXPECT_EQ(
      command_timing(two_runs("# command_timing=ending\n# command=pamctl track --out a.csv\n"),
                     "log.csv")
          .shift_rows,
      0);
  // "pamctl tracker" is not "pamctl track".
  EXPECT_EQ(command_timing(two_runs("# command=pamctl tracker\n"), "log.csv").shift_rows, 0);
}

TEST(CommandTiming, ABadValueIsRefusedNamingFileAndKey) {
  try {
    (void)command_timing(two_runs("# command_timing=before\n"), "log.csv");
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), "log.csv");
    EXPECT_NE(std::string(e.what()).find("metadata 'command_timing' is 'before'; expected "
                                         "'ending'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)command_timing(
                   two_runs("# command_timing=ending\n# command_timing=following\n"), "log.csv"),
               DataError);
}

TEST(CommandTiming, ShiftsStayWithinTheirRun) {
  Dataset d = two_runs("");
  shift_commands(d, 1);
  const auto& u = d.numeric("command_kpa");
  EXPECT_TRUE(std::isnan(u[0]));
  EXPECT_EQ(u[1], 1.0);
  EXPECT_EQ(u[2], 2.0);
  EXPECT_TRUE(std::isnan(u[3]));  // not run 0's last command
  EXPECT_EQ(u[4], 4.0);
  EXPECT_EQ(u[5], 5.0);
  Dataset e = two_runs("");
  shift_commands(e, -2);
  const auto& v = e.numeric("command_kpa");
  EXPECT_EQ(v[0], 3.0);
  EXPECT_TRUE(std::isnan(v[1]));
  EXPECT_TRUE(std::isnan(v[2]));
  EXPECT_EQ(v[3], 6.0);
  Dataset f = two_runs("");
  shift_commands(f, 7);  // longer than a run: nothing left
  for (double x : f.numeric("command_kpa")) EXPECT_TRUE(std::isnan(x));
  Dataset none = parse_rig_log("time_s,pressure_kpa,fiber\n0,0,1\n", "n.csv");
  shift_commands(none, 1);  // no command column: nothing to do
  EXPECT_FALSE(none.has("command_kpa"));
}

TEST(CommandTiming, AligningShiftsOldLogsAndMarksTheResult) {
  Dataset d = two_runs("# command=pamctl track --out a.csv\n");
  const CommandTiming t = align_commands(d, "log.csv", 1);  // its own row plus one given
  EXPECT_EQ(t.shift_rows, 2);
  // Each run keeps its last row, under its first command; the rows left without one go.
  ASSERT_EQ(d.rows(), 2u);
  EXPECT_EQ(d.numeric("command_kpa")[0], 1.0);
  EXPECT_EQ(d.numeric("command_kpa")[1], 4.0);
  EXPECT_EQ(d.numeric("time_s")[1], 0.2);
  EXPECT_EQ(d.runs().size(), 2u);
  EXPECT_EQ(d.meta("command_timing"), "ending");
  // Rows of the aligned data named as rows of the file: run 1's row was the file's sixth.
  EXPECT_EQ(row_before_alignment(d, 0, 2), 2u);
  EXPECT_EQ(row_before_alignment(d, 1, 2), 5u);
  // Aligned once, it is in the convention: aligning again changes nothing.
  EXPECT_EQ(align_commands(d, "log.csv").shift_rows, 0);
  EXPECT_EQ(d.rows(), 2u);
  // A negative shift removes the runs' last rows instead.
  Dataset e = two_runs("");
  EXPECT_EQ(align_commands(e, "log.csv", -1).shift_rows, -1);
  ASSERT_EQ(e.rows(), 4u);
  EXPECT_EQ(e.numeric("command_kpa")[0], 2.0);
  EXPECT_EQ(e.numeric("time_s")[2], 0.0);
  EXPECT_EQ(row_before_alignment(e, 2, -1), 3u);
  // Written and read back, the mark stays.
  const Dataset back = parse_rig_log(format_rig_log(d), "back.csv");
  EXPECT_EQ(command_timing(back, "back.csv").shift_rows, 0);
}

}  // namespace
}  // namespace pamctl
