// `pamctl simulate`: exit codes, messages and the rig log it writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <pamctl/rig_log.hpp>

namespace pamctl {
namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string err;
};

class SimulateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pamctl_sim_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs the tool with `args`, stderr captured to a file.
  Result run(const std::string& args) const {
    const fs::path err = dir_ / "stderr.txt";
    const std::string cmd =
        std::string("'") + PAMCTL_TOOL_PATH + "' " + args + " 2> '" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream f(err);
    std::stringstream ss;
    ss << f.rdbuf();
    r.err = ss.str();
    return r;
  }
  fs::path dir_;
};

TEST_F(SimulateCli, WritesAReadableRigLog) {
  const fs::path out = dir_ / "manual.csv";
  const Result r = run("simulate --protocol manual --seed 3 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  RigLogReadOptions opts;
  opts.required = {"pressure_kpa", "fiber", "length_mm", "load_n", "command_kpa"};
  const Dataset d = read_rig_log(out.string(), opts);
  EXPECT_EQ(d.rows(), 1200u);
  EXPECT_EQ(d.meta("sim_seed"), "3");
  EXPECT_EQ(d.meta("set"), "manual");
  ASSERT_EQ(d.runs().size(), 1u);
  EXPECT_EQ(d.runs()[0].pattern, "manual");
  EXPECT_NE(r.err.find("simulate"), std::string::npos) << "progress goes to stderr";
}

TEST_F(SimulateCli, SameSeedSameFileAndRateOption) {
  const fs::path a = dir_ / "a.csv", b = dir_ / "b.csv";
  ASSERT_EQ(
      run("simulate --protocol test --seed 5 --rate-hz 5 --out '" + a.string() + "'").exit_code, 0);
  ASSERT_EQ(
      run("simulate --protocol test --seed 5 --rate-hz 5 --out '" + b.string() + "'").exit_code, 0);
  // The same bytes, but for the provenance lines (the command names its output, created_utc
  // the time): docs/rig-log.md.
  const auto without_provenance = [](const fs::path& path) {
    std::ifstream in(path);
    std::string text, line;
    while (std::getline(in, line))
      if (line.rfind("# command=", 0) != 0 && line.rfind("# created_utc=", 0) != 0)
        text += line + "\n";
    return text;
  };
  EXPECT_EQ(without_provenance(a), without_provenance(b));
  const Dataset d = read_rig_log(a.string());
  EXPECT_EQ(d.runs().size(), 9u);
  EXPECT_EQ(d.runs()[0].size(), 325u);  // 65 s step pattern at 5 Hz
}

TEST_F(SimulateCli, BadOptionsExitWithCode2AndOneLine) {
  const std::string out = "'" + (dir_ / "x.csv").string() + "'";
  for (const std::string& args : std::vector<std::string>{
           "simulate --protocol nope --out " + out,
           "simulate --protocol train --rate-hz 0 --out " + out,
           "simulate --protocol train --rate-hz abc --out " + out, "simulate --protocol train",
           "simulate --protocol train --out '" + (dir_ / "missing" / "x.csv").string() + "'"}) {
    const Result r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    // One line of message (progress lines aside): the last line names the problem.
    ASSERT_FALSE(r.err.empty()) << args;
    EXPECT_EQ(r.err.back(), '\n');
    EXPECT_NE(r.err.find("pamctl: "), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.csv"));
}

TEST_F(SimulateCli, TheJointRigWritesBothMusclesColumnsAndTheAngle) {
  const fs::path out = dir_ / "joint.csv";
  const Result r =
      run("simulate --rig joint --protocol manual --seed 2 --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> required = {"angle_deg", "payload_n"};
  for (const char* m : {"flexor", "extensor"})
    for (const char* c : {"command_kpa", "pressure_kpa", "fiber", "load_n", "length_mm"})
      required.push_back(std::string(c) + "_" + m);
  const Dataset d = read_rig_log(out.string(), RigLogReadOptions::requiring(required));
  EXPECT_EQ(d.rows(), 1200u);
  EXPECT_EQ(d.meta("rig"), "joint");
  EXPECT_EQ(d.meta("command_timing"), "ending");
  EXPECT_FALSE(d.has("pressure_kpa")) << "a joint log has no single-muscle columns";
  // The flexor and the extensor are driven apart: their pressures differ.
  const std::vector<double>& pf = d.numeric("pressure_kpa_flexor");
  const std::vector<double>& pe = d.numeric("pressure_kpa_extensor");
  double apart = 0.0;
  for (std::size_t k = 0; k < pf.size(); ++k) apart = std::max(apart, std::abs(pf[k] - pe[k]));
  EXPECT_GT(apart, 50.0);
  const Result again = run("simulate --rig joint --protocol manual --seed 2 --out '" +
                           (dir_ / "b.csv").string() + "'");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const Dataset b = read_rig_log((dir_ / "b.csv").string(), RigLogReadOptions::requiring(required));
  EXPECT_EQ(b.numeric("angle_deg"), d.numeric("angle_deg"));
  EXPECT_EQ(b.numeric("fiber_extensor"), d.numeric("fiber_extensor"));
}

}  // namespace
}  // namespace pamctl
