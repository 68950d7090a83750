// What a user of the `pamctl` tool sees when an output cannot be written: exit code 2, one line
// on stderr naming the path and the reason, and nothing already on disk lost (docs/errors.md).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string err;
};

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ToolErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "pamctl_tool_errors_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// Runs `pamctl <args>` through sh (so `prefix` can set limits) with stderr captured.
  Result run(const std::string& args, const std::string& prefix = "") const {
    const fs::path err = dir_ / "stderr.txt";
    const std::string cmd = "sh -c \"" + prefix + "exec '" + PAMCTL_TOOL_PATH + "' " + args +
                            "\" >/dev/null 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.err = slurp(err);
    fs::remove(err);
    return r;
  }
  /// Files in the scratch folder (to see that no temporary file is left behind).
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename());
    std::sort(out.begin(), out.end());
    return out;
  }
  /// The message is one line that names `path`.
  static void expect_one_line_naming(const Result& r, const std::string& path) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    // Progress lines may come first; the error is the last line, and only one.
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.back(), '\n');
    const std::string last = r.err.substr(r.err.rfind('\n', r.err.size() - 2) + 1);
    EXPECT_NE(last.find("cannot write"), std::string::npos) << r.err;
  }
  fs::path dir_;
};

TEST_F(ToolErrors, SimulateIntoAMissingFolder) {
  const std::string out = (dir_ / "no" / "such" / "train.csv").string();
  const Result r = run("simulate --protocol test --out '" + out + "'");
  expect_one_line_naming(r, out);
  EXPECT_TRUE(entries().empty());
}

TEST_F(ToolErrors, SimulateOntoAFolder) {
  fs::create_directory(dir_ / "out");
  const Result r = run("simulate --protocol test --out '" + (dir_ / "out").string() + "'");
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
  const Result r =
      run("simulate --protocol test --out '" + out.string() + "'", "trap '' XFSZ; ulimit -f 64; ");
  expect_one_line_naming(r, out.string());
  EXPECT_EQ(slurp(out), before);
  EXPECT_EQ(entries(), std::vector<std::string>{"test.csv"});
}

TEST_F(ToolErrors, SimulateReplacesAnExistingFileWhole) {
  const fs::path out = dir_ / "test.csv";
  { std::ofstream(out) << "old\n"; }
  const Result r = run("simulate --protocol test --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(out).rfind("# ", 0), 0u);
  EXPECT_EQ(entries(), std::vector<std::string>{"test.csv"});
}

}  // namespace
