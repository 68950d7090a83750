// What a user of the `pamctl` tool sees when an output cannot be written: exit code 2, one line
// on stderr naming the path and the reason, and nothing already on disk lost (docs/errors.md).
#include <string>
#include <vector>

#include "../tool/tool_runner.hpp"

namespace {

using pamctl::test::slurp;
using pamctl::test::ToolResult;
namespace fs = std::filesystem;

class ToolErrors : public pamctl::test::ToolTest {
 protected:
  /// The message is one line that names `path`.
  static void expect_one_line_naming(const ToolResult& r, const std::string& path) {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    // Progress lines may come first; the error is the last line, and only one.
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.back(), '\n');
    const std::string last = r.err.substr(r.err.rfind('\n', r.err.size() - 2) + 1);
    EXPECT_NE(last.find("cannot write"), std::string::npos) << r.err;
  }
};

TEST_F(ToolErrors, SimulateIntoAMissingFolder) {
  const std::string out = (dir_ / "no" / "such" / "train.csv").string();
  const ToolResult r = run("simulate --protocol test --out '" + out + "'");
  expect_one_line_naming(r, out);
  EXPECT_TRUE(entries().empty());
}

TEST_F(ToolErrors, SimulateOntoAFolder) {
  fs::create_directory(dir_ / "out");
  const ToolResult r = run("simulate --protocol test --out '" + (dir_ / "out").string() + "'");
  expect_one_line_naming(r, (dir_ / "out").string());
  EXPECT_TRUE(fs::is_directory(dir_ / "out"));
  EXPECT_EQ(entries(), std::vector<std::string>{"out"});
}

TEST_F(ToolErrors, SimulateOnAFullDiskKeepsTheExistingFile) {
  // A 64 KiB file-size limit (with SIGXFSZ ignored, as a full disk gives ENOSPC rather than a
  // signal) makes the write fail part-way through the 5000-row log.
  const fs::path out = dir_ / "test.csv";
  { std::ofstream(out) << "# an earlier log\ntime_s,pressure_kpa,fiber\n0,1,2\n"; }
  const std::string before = slurp(out);
  const ToolResult r =
      run("simulate --protocol test --out '" + out.string() + "'", "trap '' XFSZ; ulimit -f 64; ");
  expect_one_line_naming(r, out.string());
  EXPECT_EQ(slurp(out), before);
  EXPECT_EQ(entries(), std::vector<std::string>{"test.csv"});
}

TEST_F(ToolErrors, SimulateReplacesAnExistingFileWhole) {
  const fs::path out = dir_ / "test.csv";
  { std::ofstream(out) << "old\n"; }
  const ToolResult r = run("simulate --protocol test --out '" + out.string() + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(out).rfind("# ", 0), 0u);
  EXPECT_EQ(entries(), std::vector<std::string>{"test.csv"});
}

}  // namespace
