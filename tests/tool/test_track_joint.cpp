// `pamctl track --rig joint`: the joint's loop from the command line: its log and summary, the
// estimator it takes, and the options it refuses (exit 2, one line naming the option, nothing
// written).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/joint_protocols.hpp>

#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

class TrackJoint : public ToolTest {
 protected:
  std::string track(const std::string& extra) const {
    return "track --rig joint --controller pid --estimator truth --reference sine --load-n 1.6 "
           "--duration-s 20 --out '" +
           p("log.csv") + "' " + extra;
  }
};

TEST_F(TrackJoint, WritesEveryChannelAndSummarisesTheAngleAndTheCoContraction) {
  const ToolResult r = run(track("--format json --seed 2"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rig"], "joint");
  EXPECT_EQ(j["estimator"], "encoder");
  EXPECT_EQ(j["ticks"], 2000);  // 20 s at the joint's default 100 Hz
  EXPECT_LT(j["angle_rmse_deg"].get<double>(), 3.5);
  EXPECT_LT(j["co_contraction_max_error"].get<double>(), 0.06);
  const Dataset log = read_rig_log(
      p("log.csv"), RigLogReadOptions::requiring({"reference_deg", "angle_deg", "angle_est_deg",
                                                  "command_kpa_flexor", "pressure_kpa_extensor",
                                                  "fiber_flexor", "load_n_extensor"}));
  EXPECT_EQ(log.rows(), 2500u);  // with the preroll
  EXPECT_EQ(log.meta("rig"), "joint");
  EXPECT_EQ(log.meta("command_timing"), "ending");
  EXPECT_NE(log.meta("command"), "");  // provenance
}

TEST_F(TrackJoint, ClosesOnAnAngleModelAndRefusesALengthModel) {
  JointSimulateOptions o;
  o.rate_hz = 100.0;
  o.rest_s = 1.0;
  const Dataset train = simulate_joint_set(ProtocolSet::kTrain, o);
  TrainSettings ts;
  ts.inputs = {"pressure_kpa_flexor", "fiber_flexor", "pressure_kpa_extensor", "fiber_extensor"};
  ts.targets = {"angle_deg"};
  train_estimator(EstimatorKind::kLinear, train, ts)->save(p("angle.json"));
  ts.inputs = {"pressure_kpa_flexor", "fiber_flexor"};
  ts.targets = {"length_mm_flexor"};
  train_estimator(EstimatorKind::kLinear, train, ts)->save(p("length.json"));

  ToolResult r = run("track --rig joint --controller pid --estimator '" + p("angle.json") +
                     "' --reference smooth-random --load-n 1.9 --duration-s 20 --format json "
                     "--out '" +
                     p("log.csv") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["estimator"], "linear");
  EXPECT_GT(j["estimate_rmse_deg"].get<double>(), 0.0);
  r = run("track --rig joint --controller pid --estimator '" + p("length.json") +
          "' --reference sine --load-n 1.9 --out '" + p("other.csv") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.last_err_line().find("--estimator"), std::string::npos) << r.err;
  EXPECT_NE(r.last_err_line().find("angle_deg"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(p("other.csv")));
}

TEST_F(TrackJoint, RefusesWhatTheJointCannotDoWithOneLineAndNoOutput) {
  struct Case {
    std::string args, names;
  };
  const std::string base = "track --rig joint --estimator truth --out '" + p("x.csv") + "' ";
  for (const Case& c : {
           Case{base + "--controller mpc --reference sine --load-n 1", "--controller"},
           Case{base + "--controller pid --reference sinus --load-n 1", "--reference"},
           Case{base + "--controller pid --reference sine", "--load-n"},
           Case{base + "--controller pid --reference sine --load-n -1", "--load-n"},
           Case{base + "--controller pid --reference sine --load-n 1 --horizon 20", "--horizon"},
           Case{base + "--controller pid --reference sine --load-n 1 --plant p.json", "--plant"},
           Case{base + "--controller pid --reference sine --load-n 1 --angle-min-deg 50",
                "--angle-max-deg"},
           Case{base + "--controller pid --reference sine --load-n 1 --co-contraction-kpa 400",
                "--co-contraction-kpa"},
           Case{base + "--controller pid --reference sine --load-n 1 --rate-hz 0", "--rate-hz"},
           Case{"track --controller pid --estimator truth --reference sine --load-n 1 "
                "--angle-min-deg -10 --out '" +
                    p("x.csv") + "'",
                "--angle-min-deg"},
       }) {
    const ToolResult r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(r.last_err_line().rfind("pamctl: " + c.names, 0), 0u) << c.args << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(p("x.csv")));
}

TEST_F(TrackJoint, ASignalStopsTheRunAndKeepsTheEarlierLog) {
  write_text(p("log.csv"), "time_s\n0\n");  // a good result of an earlier run
  // SIGINT a second into a run of hours: the run stops after its tick, writes what it ran
  // beside the earlier log and exits 130.
  const ToolResult r =
      run("track --rig joint --controller pid --estimator truth --reference sine --load-n 1 "
          "--duration-s 9990 --out '" +
              p("log.csv") + "'",
          "(sleep 1; kill -INT \\$$) & ");
  EXPECT_EQ(r.code, 130) << r.err;
  EXPECT_EQ(slurp(p("log.csv")), "time_s\n0\n");
  const Dataset partial =
      read_rig_log(p("log.interrupted.csv"), RigLogReadOptions::requiring({"angle_deg"}));
  EXPECT_EQ(partial.meta("interrupted"), "SIGINT");
  EXPECT_GT(partial.rows(), 0u);
  EXPECT_LT(partial.rows(), 900500u);
  EXPECT_NE(r.err.find("stopped by SIGINT"), std::string::npos) << r.err;
}

TEST_F(TrackJoint, ARunLongerThanItsLogCanHoldIsRefusedBeforeItStarts) {
  const ToolResult r = run(track("--duration-s 86400"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.last_err_line().rfind("pamctl: --duration-s", 0), 0u) << r.err;
  EXPECT_FALSE(fs::exists(p("log.csv")));
}

}  // namespace
}  // namespace pamctl::test
