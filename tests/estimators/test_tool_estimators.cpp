// The train, predict and evaluate commands of the pamctl tool, run as a user would.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pamctl/rig_log.hpp>
#include <sstream>
#include <string>

#include "../tool/tool_runner.hpp"
#include "synthetic.hpp"

namespace pamctl::test {
namespace {

namespace fs = std::filesystem;

using Result = ToolResult;

class ToolEstimators : public ToolTest {
 protected:
  void SetUp() override {
    ToolTest::SetUp();
    write_rig_log(p("train.csv"), muscle_data({1.2, 2.6}, 120, 1, 0.0005));
    write_rig_log(p("test.csv"), muscle_data({1.9}, 100, 2, 0.0005));
  }
};

TEST_F(ToolEstimators, TrainPredictEvaluateLinear) {
  Result r = run("train --model linear --data " + p("train.csv") + " --out " + p("lin.json") +
                 " --log " + p("lin_log.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(p("lin.json")));
  // A least-squares fit has no epochs: its log is the header alone, after the provenance lines.
  const std::string lin_log = slurp(p("lin_log.csv"));
  EXPECT_EQ(lin_log.rfind("# pamctl_version=", 0), 0u) << lin_log;
  EXPECT_EQ(lin_log.substr(lin_log.find("\nepoch") + 1),
            "epoch,train_loss,val_loss,val_rmse_mm,lr,elapsed_s,best\n");

  r = run("predict --model " + p("lin.json") + " --data " + p("test.csv") + " --out " +
          p("pred.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset pred = read_rig_log(p("pred.csv"));
  ASSERT_TRUE(pred.has_numeric("length_est_mm"));
  EXPECT_TRUE(pred.has_text("pattern"));  // input columns are carried through
  EXPECT_EQ(pred.rows(), 300u);

  r = run("evaluate --model " + p("lin.json") + " --data " + p("test.csv") + " --format json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto all = nlohmann::json::parse(r.out);
  ASSERT_EQ(all.at("models").size(), 1u);
  const auto& j = all.at("models")[0];
  for (const char* k : {"step", "triangle", "random", "all"}) {
    ASSERT_TRUE(j["rmse_mm"].contains(k)) << k;
    EXPECT_GT(j["rmse_mm"][k].get<double>(), 0.0);
  }
  EXPECT_EQ(j["rows"].get<int>(), 300);
  // The same RMSE as computing Eq. 3 from predict's output.
  double sum2 = 0.0;
  const auto& est = pred.numeric("length_est_mm");
  const auto& truth = pred.numeric("length_mm");
  for (std::size_t i = 0; i < pred.rows(); ++i) sum2 += (est[i] - truth[i]) * (est[i] - truth[i]);
  EXPECT_NEAR(j["rmse_mm"]["all"].get<double>(), std::sqrt(sum2 / 300.0), 1e-6);

  r = run("evaluate --model " + p("lin.json") + " --data " + p("test.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Triangle Wave"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("linear"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1.9 N"), std::string::npos) << r.out;
}

// The model records the 10 Hz of its training data; data at 5 Hz (every second row) cannot be
// decimated to it, and predict and evaluate say so (still exit 0); data at 10 Hz do not warn.
TEST_F(ToolEstimators, DataSlowerThanTheTrainingDataIsWarnedAbout) {
  ASSERT_EQ(run("train --model linear --data " + p("train.csv") + " --out " + p("lin.json")).code,
            0);
  const auto doc = nlohmann::json::parse(slurp(p("lin.json")));
  EXPECT_NEAR(doc["sample_period_s"].get<double>(), 0.1, 1e-12);
  const Dataset test = read_rig_log(p("test.csv"));
  Dataset slow;
  for (std::size_t r = 0; r < test.rows(); r += 2) slow.append(test.slice(r, r + 1));
  write_rig_log(p("slow.csv"), slow);
  for (const std::string& cmd : {"evaluate --model " + p("lin.json") + " --data " + p("slow.csv"),
                                 "predict --model " + p("lin.json") + " --data " + p("slow.csv") +
                                     " --out " + p("pred.csv")}) {
    const Result r = run(cmd);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("trained on samples every 0.1 s and the data gives one every 0.2 s"),
              std::string::npos)
        << cmd << ": " << r.err;
  }
  const Result same = run("evaluate --model " + p("lin.json") + " --data " + p("test.csv"));
  ASSERT_EQ(same.code, 0) << same.err;
  EXPECT_EQ(same.err.find("warning"), std::string::npos) << same.err;
}

TEST_F(ToolEstimators, DataLackingAModelInputIsRefusedWithExitCode2) {
  ASSERT_EQ(run("train --model linear --data " + p("train.csv") + " --out " + p("lin.json")).code,
            0);
  std::ofstream(p("nofiber.csv")) << "time_s,pressure_kpa,length_mm\n0,1,100\n0.1,2,99\n";
  Result r = run("predict --model " + p("lin.json") + " --data " + p("nofiber.csv") + " --out " +
                 p("x.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("fiber"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("needs input column"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(p("x.csv")));
  r = run("evaluate --model " + p("lin.json") + " --data " + p("nofiber.csv"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("fiber"), std::string::npos) << r.err;
}

TEST_F(ToolEstimators, OnlyTheColumnsAModelUsesAreRequired) {
  // A log with other sensors only: train on them and predict with them.
  Dataset d = play_system_data(3, 60, 5);
  write_rig_log(p("synth.csv"), d);
  Result r = run("train --model linear --data " + p("synth.csv") +
                 " --inputs a_v,b_v,c_kpa --target y1_mm,y2_deg --out " + p("m.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("predict --model " + p("m.json") + " --data " + p("synth.csv") + " --out " + p("o.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset o = read_rig_log(p("o.csv"), RigLogReadOptions{{"y1_est_mm", "y2_est_deg"}});
  EXPECT_EQ(o.rows(), d.rows());
  r = run("evaluate --model " + p("m.json") + " --data " + p("synth.csv") + " --format json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto all = nlohmann::json::parse(r.out);
  ASSERT_EQ(all.at("models").size(), 1u);
  const auto& j = all.at("models")[0];
  ASSERT_EQ(j["targets"].size(), 2u);
  EXPECT_EQ(j["targets"][1]["name"], "y2_deg");
  EXPECT_EQ(j["targets"][1]["unit"], "deg");
  EXPECT_EQ(j["targets"][0]["group_column"], "run");  // no pattern column: per run
  EXPECT_TRUE(j["targets"][0]["rmse"].contains("2"));
}

TEST_F(ToolEstimators, BadOptionsAreUsageErrors) {
  EXPECT_EQ(run("train --model gru --data " + p("train.csv") + " --out " + p("m.json")).code, 2);
  EXPECT_EQ(run("train --model linear --data " + p("train.csv") + " --out " + p("m.json") +
                " --preset slow")
                .code,
            2);
  const Result r = run("train --model linear --data " + p("train.csv") + " --out " + p("m.json") +
                       " --inputs fiber --target fiber");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("TrainSettings.targets"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pamctl::test
