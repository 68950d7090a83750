#pragma once
/// @file
/// The one scratch-folder fixture and `pamctl` runner of the tests (tests/tool, tests/core):
/// ScratchTest gives each test its own temporary folder; ToolTest also runs the `pamctl` tool
/// (PAMCTL_TOOL_PATH) in it as a user would, for the tests of what a user sees on bad input
/// and on signals (docs/errors.md).

#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace pamctl::test {

namespace fs = std::filesystem;

/// What a run of the tool gave.
struct ToolResult {
  int code = -1;    ///< exit code, or 128 + signal number when a signal ended it
  std::string out;  ///< stdout
  std::string err;  ///< stderr
  /// The last line of stderr (without its newline): the error message, after any progress lines.
  std::string last_err_line() const {
    std::string e = err;
    if (!e.empty() && e.back() == '\n') e.pop_back();
    const auto nl = e.rfind('\n');
    return nl == std::string::npos ? e : e.substr(nl + 1);
  }
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

/// The header of linear_log_rows(): the columns a linear estimator trains on.
constexpr const char* kLinearLogHeader = "time_s,pressure_kpa,fiber,length_mm\n";

/// 80 rows of a linear muscle with a little deterministic scatter (no header): a small rig log
/// that `train --model linear` fits, for the tests of what a user sees.
inline std::string linear_log_rows() {
  std::string s;
  char line[160];
  for (int i = 0; i < 80; ++i) {
    const double p = 150.0 + 100.0 * std::sin(0.3 * i), f = 0.5 + 0.3 * std::cos(0.17 * i);
    const double l = 100.0 - 0.05 * p + 4.0 * f + 0.01 * std::sin(1.7 * i);
    std::snprintf(line, sizeof line, "%.1f,%.6f,%.6f,%.6f\n", 0.1 * i, p, f, l);
    s += line;
  }
  return s;
}

/// A scratch folder per test (removed with everything in it afterwards).
class ScratchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "pamctl_test_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// The path of `name` inside the scratch folder.
  std::string p(const std::string& name) const { return (dir_ / name).string(); }

  /// The files in the scratch folder, sorted (to see that nothing was added or left behind).
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path dir_;
};

/// A scratch folder per test and a runner of the tool inside it.
class ToolTest : public ScratchTest {
 protected:
  /// Runs `pamctl <args>` (through sh: `prefix` may set limits, e.g. "ulimit -f 64; ").
  ToolResult run(const std::string& args, const std::string& prefix = "") const {
    const std::string out = p(".stdout"), err = p(".stderr");
    const std::string cmd = "sh -c \"" + prefix + "exec '" + PAMCTL_TOOL_PATH + "' " + args +
                            "\" >'" + out + "' 2>'" + err + "'";
    const int status = std::system(cmd.c_str());
    ToolResult r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = slurp(out);
    r.err = slurp(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }
};

}  // namespace pamctl::test
