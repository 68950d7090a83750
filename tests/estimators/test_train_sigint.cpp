// `pamctl train` stopped by Ctrl-C (SIGINT) mid-training, as a user would: the tool must exit
// with status 130 after writing a complete, loadable model file with the best weights so far
// and a complete --log file.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "synthetic.hpp"

namespace pamctl::test {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

/// Data lines of a training log (the file must end with a newline: no half-written line).
std::vector<std::vector<std::string>> log_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  if (text.empty() || text.back() != '\n') return rows;
  std::vector<std::string> lines = split(text.substr(0, text.size() - 1), '\n');
  std::size_t header = 0;  // after the `# key=value` provenance lines
  while (header < lines.size() && lines[header].rfind("#", 0) == 0) ++header;
  for (std::size_t i = header + 1; i < lines.size(); ++i) rows.push_back(split(lines[i], ','));
  return rows;
}

class TrainSigint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pamctl_train_sigint_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    write_rig_log(p("train.csv"), muscle_data({1.2, 2.6}, 120, 1, 0.0005));
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string p(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

TEST_F(TrainSigint, CtrlCLeavesACompleteModelAndLog) {
  // Far more epochs than the test waits for: only SIGINT can end this run in time.
  const std::vector<std::string> args = {PAMCTL_TOOL_PATH, "train",
                                         "--model",        "lstm",
                                         "--data",         p("train.csv"),
                                         "--out",          p("model.json"),
                                         "--log",          p("log.csv"),
                                         "--hidden",       "8",
                                         "--lookback",     "10",
                                         "--epochs",       "100000",
                                         "--batch",        "32",
                                         "--lr",           "1e-3",
                                         "--threads",      "1"};
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(p("stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  // Wait until a few epochs are logged (the log grows in log.partial.csv, rewritten atomically
  // after each epoch, and takes its name when training ends: docs/errors.md, "Data safety").
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  std::size_t logged = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    logged = log_rows(slurp(p("log.partial.csv"))).size();
    if (logged >= 3) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_GE(logged, 3u) << "training logged too few epochs in 20 s\n" << slurp(p("stderr.txt"));
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status) << "\n"
                                 << slurp(p("stderr.txt"));
  EXPECT_EQ(WEXITSTATUS(status), 130) << slurp(p("stderr.txt"));
  EXPECT_NE(slurp(p("stderr.txt")).find("interrupted: best weights so far"), std::string::npos)
      << slurp(p("stderr.txt"));

  // The log: the header, then epochs 1..k, every line complete.
  EXPECT_FALSE(std::filesystem::exists(p("log.partial.csv"))) << "the partial log was left";
  const std::string text = slurp(p("log.csv"));
  ASSERT_NE(text.find("\nepoch,train_loss,val_loss,val_rmse_mm,lr,elapsed_s,best\n"),
            std::string::npos);
  EXPECT_EQ(text.rfind("# pamctl_version=", 0), 0u);  // the provenance comes first
  const auto rows = log_rows(text);
  ASSERT_GE(rows.size(), logged);
  int best_in_log = 0;
  double best_rmse = INFINITY;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 7u) << "line " << i + 2;
    EXPECT_EQ(std::stoi(rows[i][0]), static_cast<int>(i) + 1);
    for (int k = 1; k < 6; ++k) EXPECT_TRUE(std::isfinite(std::stod(rows[i][k]))) << i;
    const double rmse = std::stod(rows[i][3]);
    EXPECT_EQ(rows[i][6] == "1", rmse < best_rmse) << "best flag of epoch " << i + 1;
    if (rmse < best_rmse) {
      best_rmse = rmse;
      best_in_log = static_cast<int>(i) + 1;
    }
  }

  // The model: complete, loadable, interrupted, with the best logged epoch's weights.
  const auto doc = nlohmann::json::parse(slurp(p("model.json")));
  const auto& training = doc.at("training");
  EXPECT_EQ(training.at("interrupted"), "true");
  EXPECT_EQ(std::stoi(training.at("best_epoch").get<std::string>()), best_in_log);
  EXPECT_GE(std::stoi(training.at("epochs_run").get<std::string>()), static_cast<int>(rows.size()));
  const auto model = load_estimator(p("model.json"));
  ASSERT_EQ(model->lookback(), 10u);
  const Dataset data = read_rig_log(p("train.csv"));
  const std::vector<double> est = model->predict(data);
  ASSERT_EQ(est.size(), data.rows());
  for (std::size_t i = 9; i < est.size(); ++i) ASSERT_TRUE(std::isfinite(est[i])) << i;
}

}  // namespace
}  // namespace pamctl::test
