// `pamctl track` with a trained model whose sensor checks trip (docs/errors.md, "Faults at run
// time"): the per-tick log says why each tick was held or vented (estimate_status) and what the
// safety policy did (status); the options that tune the checks are refused with the field named
// when out of range.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/protocols.hpp>

#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

class TrackChecks : public ToolTest {
 protected:
  // The paper's linear fit on the simulated training set, optionally with its stored pressure
  // range narrowed to [lo, hi] kPa (a model trained on gentler runs than the loop asks for).
  std::string model(double pressure_max_kpa = 0.0, const std::string& name = "linear.json") {
    const std::string f = p(name);
    train_estimator(EstimatorKind::kLinear, simulate_set(ProtocolSet::kTrain), TrainSettings{})
        ->save(f);
    if (pressure_max_kpa > 0.0) {
      auto doc = nlohmann::ordered_json::parse(slurp(f));
      doc["input_range"]["max"][0] = pressure_max_kpa;
      std::ofstream(f) << doc.dump(2);
    }
    return f;
  }
  static std::size_t count(const std::vector<std::string>& v, const std::string& s) {
    return static_cast<std::size_t>(std::count(v.begin(), v.end(), s));
  }
  std::string track(const std::string& model_file, const std::string& extra) {
    return "track --controller pid --estimator '" + model_file +
           "' --reference step --load-n 1.7 --duration-s 60 --out '" + p("log.csv") + "' " + extra;
  }
  // Offline, the same model extrapolates over the rows beyond its range; `pamctl evaluate` and
  // `pamctl predict` say how many there were instead of hiding them in the RMSE or the output.
  // Data inside the range: silent. `command(model)` is the tool's command line for that model.
  void expect_offline_range_warning(const std::string& verb,
                                    const std::function<std::string(const std::string&)>& command,
                                    const std::string& narrow, const std::string& full) {
    const Dataset test = read_rig_log(p("test.csv"));
    const auto& pressure = test.numeric("pressure_kpa");
    const auto above = static_cast<std::size_t>(
        std::count_if(pressure.begin(), pressure.end(), [](double v) { return v > 100.0; }));
    ASSERT_GT(above, 100u);
    ToolResult r = run(command(narrow));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find(verb + ": warning: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(" " + std::to_string(above) + " of " + std::to_string(test.rows()) +
                         " rows have an input outside the model's plausible range"),
              std::string::npos)
        << r.err;
    r = run(command(full));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  }
};

// A stored range that stops at 100 kPa: every tick the loop's pressure goes above it is
// out_of_range; the loop holds, then vents (which brings the pressure back into range, so it
// cycles), and the run completes with exit 0.
TEST_F(TrackChecks, OutOfRangeTicksAreHeldThenVentedAndLoggedWithTheirReason) {
  const std::string m = model(100.0);
  const ToolResult r = run(track(m, ""));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("safety ticks"), std::string::npos) << r.out;
  const Dataset log = read_rig_log(p("log.csv"), RigLogReadOptions{{"time_s"}});
  const auto& why = log.text("estimate_status");
  const auto& what = log.text("status");
  const auto& pressure = log.numeric("pressure_kpa");
  ASSERT_EQ(why.size(), 600u);
  EXPECT_GT(count(why, "out_of_range"), 10u);
  EXPECT_GT(count(what, "holding"), 0u);
  EXPECT_GT(count(what, "vented"), 0u);
  for (std::size_t k = 0; k < why.size(); ++k) {
    // The reason matches the sensor value, and every flagged tick is overridden by the policy.
    EXPECT_EQ(why[k] == "out_of_range", pressure[k] > 100.0) << k << ": " << pressure[k];
    if (why[k] == "out_of_range") {
      EXPECT_TRUE(what[k] == "holding" || what[k] == "vented") << k << ": " << what[k];
    }
  }
  // --no-range-check: the same model drives the loop through the whole run.
  const ToolResult off = run(track(m, "--no-range-check"));
  ASSERT_EQ(off.code, 0) << off.err;
  const Dataset log2 = read_rig_log(p("log.csv"), RigLogReadOptions{{"time_s"}});
  EXPECT_EQ(count(log2.text("estimate_status"), "out_of_range"), 0u);
  EXPECT_EQ(count(log2.text("status"), "vented"), 0u);
}

// The model's own range and the default frozen check on a healthy run: nothing trips.
TEST_F(TrackChecks, AHealthyRunTripsNothing) {
  const ToolResult r = run(track(model(), "--rate-hz 100"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset log = read_rig_log(p("log.csv"));
  const auto& why = log.text("estimate_status");
  EXPECT_EQ(why.size(), 6000u);
  EXPECT_EQ(count(why, "ok"), why.size());
  EXPECT_EQ(r.out.find("safety ticks"), std::string::npos) << r.out;
}

// Watching the pressure with a resolution coarser than anything it does: "frozen" after 2 s;
// shows the options reach the estimator (the default watches the fiber only).
TEST_F(TrackChecks, FrozenOptionsReachTheEstimator) {
  const ToolResult r = run(
      track(model(), "--frozen-inputs pressure_kpa --frozen-resolution 1000 --frozen-after-s 2"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset log = read_rig_log(p("log.csv"), RigLogReadOptions{{"time_s"}});
  const auto& why = log.text("estimate_status");
  EXPECT_EQ(why.front(), "sensor_frozen") << "the 5 s pre-roll already counts";
  EXPECT_EQ(count(why, "sensor_frozen"), why.size());
  EXPECT_EQ(log.text("status").back(), "vented");
}

TEST_F(TrackChecks, EvaluateWarnsAboutRowsOutsideTheRange) {
  write_rig_log(p("test.csv"), simulate_set(ProtocolSet::kTest));
  expect_offline_range_warning(
      "evaluate",
      [&](const std::string& m) {
        return "evaluate --model '" + m + "' --data '" + p("test.csv") + "'";
      },
      model(100.0, "narrow.json"), model(0.0, "full.json"));
}

TEST_F(TrackChecks, PredictWarnsAboutRowsOutsideTheRangeLikeEvaluate) {
  write_rig_log(p("test.csv"), simulate_set(ProtocolSet::kTest));
  expect_offline_range_warning(
      "predict",
      [&](const std::string& m) {
        return "predict --model '" + m + "' --data '" + p("test.csv") + "' --out '" + p("est.csv") +
               "'";
      },
      model(100.0, "narrow.json"), model(0.0, "full.json"));
  // Still written in full, out-of-range rows included.
  EXPECT_EQ(read_rig_log(p("est.csv")).rows(), read_rig_log(p("test.csv")).rows());
}

TEST_F(TrackChecks, BadCheckOptionsNameTheField) {
  const std::string m = model();
  struct Case {
    std::string args, expected;
  };
  for (const Case& c :
       {Case{track(m, "--frozen-after-s -1"), "SensorCheckSettings.frozen_after_s"},
        Case{track(m, "--frozen-resolution -0.5"), "SensorCheckSettings.frozen_resolution"},
        Case{track(m, "--frozen-inputs load_n"), "'load_n' is not an input of this linear model"},
        Case{track("truth", "--no-range-check"), "--no-range-check, --frozen-*"}}) {
    const ToolResult r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.last_err_line().find(c.expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(p("log.csv"))) << c.args;
  }
}

}  // namespace
}  // namespace pamctl::test
