// One timing convention for command_kpa (docs/rig-log.md, "Command timing"), end to end: the
// logs `pamctl track` writes identify to the simulator's own regulator dead time; the same run
// written the old way (each row the command of the following interval) identifies the same,
// from its metadata or with --command-shift; left unshifted it gains a row of dead time, and
// the loops built on that model track worse.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>
#include <pamctl/command_timing.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/simulator.hpp>

#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

// The simulator's true regulator dead time and its internal step [s] (docs/simulator.md).
const double kTrueDeadS = SimulatorParams::paper().regulator.dead_time_s;
const double kInternalStepS = 1.0 / SimulatorParams::paper().internal_rate_hz;

// `log` rewritten the way the loop logs were before command_timing: each row holds the command
// its tick decided (the next row's command in the convention); the last row, whose decision
// the log does not have, goes. `keep_metadata`: the old writer's metadata (its provenance tells
// it), else none (a log of another tool).
Dataset old_convention(const Dataset& log, bool keep_metadata) {
  Dataset d = log;
  shift_commands(d, -1);  // row k takes row k + 1's command
  d = d.slice(0, d.rows() - 1);
  d.metadata.clear();
  if (keep_metadata)
    for (const auto& kv : log.metadata)
      if (kv.first != kCommandTimingKey) d.metadata.push_back(kv);
  return d;
}

class CommandTimingTool : public ToolTest {
 protected:
  // identify on `data` (with `extra` options); the plant file's model, and the run's stdout
  // (the summary) and stderr in `text`.
  PlantModel identify(const std::string& data, const std::string& extra, std::string* text) {
    const std::string out = p(data + ".plant.json");
    const ToolResult r = run("identify --data " + p(data) + " --out " + out + " " + extra);
    EXPECT_EQ(r.code, 0) << r.err;
    if (text != nullptr) *text = r.out + r.err;
    return load_plant_model(out);
  }
  // A `pamctl track` log of the PID on random steps at 1.5 N (the truth in the loop), written
  // to new.csv and read back.
  Dataset track_log(const std::string& options) {
    const ToolResult r =
        run("track --controller pid --estimator truth --reference random --load-n 1.5 --seed 3 " +
            options + " --out " + p("new.csv"));
    EXPECT_EQ(r.code, 0) << r.err;
    return read_rig_log(p("new.csv"), RigLogReadOptions::requiring({}));
  }
  double track_rmse_mm(const std::string& plant) {
    const ToolResult r =
        run("track --controller pid --estimator truth --reference triangle --load-n 1.5 "
            "--duration-s 120 --format json --out " +
            p("loop.csv") + (plant.empty() ? "" : " --plant " + p(plant)));
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out).at("tracking_rmse_mm").get<double>();
  }
};

TEST_F(CommandTimingTool, TrackLogsIdentifyTheSimulatorsDeadTimeInEitherConvention) {
  // 100 Hz: the dead-time grid (quarter rows, 2.5 ms) holds the simulator's 80 ms.
  const Dataset log = track_log("--duration-s 120 --rate-hz 100");
  EXPECT_EQ(log.meta("command_timing"), "ending");
  write_rig_log(p("old.csv"), old_convention(log, true));
  write_rig_log(p("other.csv"), old_convention(log, false));

  std::string err;
  const PlantModel from_new = identify("new.csv", "", &err);
  EXPECT_NEAR(from_new.dead_time_s, kTrueDeadS, kInternalStepS);
  EXPECT_EQ(err.find("warning: " + p("new.csv") + ": the pressure moves"), std::string::npos);
  // The old writer's log is read as it meant it (its provenance says pamctl track).
  const PlantModel from_old = identify("old.csv", "", &err);
  EXPECT_NEAR(from_old.dead_time_s, kTrueDeadS, kInternalStepS);
  EXPECT_NEAR(from_old.pressure_lag_s, from_new.pressure_lag_s, 0.01 * from_new.pressure_lag_s);
  EXPECT_NEAR(from_old.exhaust_lag_s, from_new.exhaust_lag_s, 0.01 * from_new.exhaust_lag_s);
  // Another tool's log of the following interval says nothing: --command-shift 1.
  const PlantModel shifted = identify("other.csv", "--command-shift 1", &err);
  EXPECT_NEAR(shifted.dead_time_s, kTrueDeadS, kInternalStepS);
  EXPECT_EQ(shifted.dead_time_s, from_old.dead_time_s);
  // Unshifted, the row becomes dead time (one row, 10 ms, more), and the note says what to do.
  const PlantModel unshifted = identify("other.csv", "", &err);
  EXPECT_NEAR(unshifted.dead_time_s, kTrueDeadS + 0.01, kInternalStepS);
  EXPECT_NE(err.find("identify: note: " + p("other.csv") + " records no command_timing"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("give --command-shift 1"), std::string::npos) << err;
}

TEST_F(CommandTimingTool, ALoopOnAModelOfATrackLogTracksAsOnTheBuiltInModel) {
  // 10 Hz, the case: a row more of dead time is 0.1 s.
  const Dataset log = track_log("--duration-s 300");
  write_rig_log(p("other.csv"), old_convention(log, false));
  std::string right_text, wrong_text;
  const PlantModel right = identify("new.csv", "", &right_text);
  const PlantModel wrong = identify("other.csv", "", &wrong_text);
  const double ts = 0.1;
  EXPECT_NEAR(right.dead_time_s, kTrueDeadS, ts / 4);  // within the 10 Hz grid's quarter row
  EXPECT_NEAR(wrong.dead_time_s, right.dead_time_s + ts, 1e-9);
  // A dead time under a row shows a log shifted the other way (commands a row late): the
  // pressure then answers before its command; the warning gives the shift that undoes it.
  std::string err;
  (void)identify("new.csv", "--command-shift 1", &err);
  EXPECT_NE(err.find("alignment   the pressure follows the commands by -1 ... 0 rows"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("identify: warning: " + p("new.csv") +
                     ": the pressure moves up to 1 row(s) before the command_kpa"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("give --command-shift 0"), std::string::npos) << err;
  // The convention: the pressure answers within the row; one row later with the other.
  EXPECT_NE(right_text.find("follows the commands by 0 ... 1 rows"), std::string::npos)
      << right_text;
  EXPECT_NE(wrong_text.find("follows the commands by 1 ... 2 rows"), std::string::npos)
      << wrong_text;
  const double rmse_right = track_rmse_mm("new.csv.plant.json");
  const double rmse_wrong = track_rmse_mm("other.csv.plant.json");
  const double rmse_builtin = track_rmse_mm("");
  // The extra row cost about 30 % (0.37 against 0.27 mm); on the track log's model the PID
  // tracks as on the built-in model (identified on simulate's log of the convention).
  EXPECT_LT(rmse_right, 0.85 * rmse_wrong) << rmse_right << " vs " << rmse_wrong;
  EXPECT_LT(rmse_right, 1.1 * rmse_builtin) << rmse_right << " vs " << rmse_builtin;
}

// train reads a command input in the convention too: an old track log and another tool's log
// with --command-shift 1 give the same model, from the same rows (each run's first row, which
// has no command once shifted, goes).
TEST_F(CommandTimingTool, TrainReadsCommandInputsInTheConvention) {
  const Dataset log = track_log("--duration-s 30");
  write_rig_log(p("old.csv"), old_convention(log, true));
  write_rig_log(p("other.csv"), old_convention(log, false));
  const auto train = [this](const std::string& data, const std::string& extra) {
    const ToolResult r =
        run("train --model linear --inputs pressure_kpa,fiber,command_kpa --data " + p(data) +
            " --out " + p(data + ".json") + " " + extra);
    EXPECT_EQ(r.code, 0) << r.err;
    nlohmann::json j = nlohmann::json::parse(slurp(p(data + ".json")));
    j.erase("provenance");
    return std::make_pair(r.err, j);
  };
  const auto [new_err, new_model] = train("new.csv", "");
  EXPECT_NE(new_err.find("train: linear on 300 rows"), std::string::npos) << new_err;
  const auto [old_err, old_model] = train("old.csv", "");
  EXPECT_NE(old_err.find("train: linear on 298 rows"), std::string::npos) << old_err;
  const auto [other_err, other_model] = train("other.csv", "--command-shift 1");
  EXPECT_NE(other_err.find("train: linear on 298 rows"), std::string::npos) << other_err;
  EXPECT_EQ(old_model, other_model);
  const auto [raw_err, raw_model] = train("other.csv", "");  // unshifted: other commands
  EXPECT_NE(raw_err.find("train: linear on 299 rows"), std::string::npos) << raw_err;
  EXPECT_NE(raw_model, old_model);
}

}  // namespace
}  // namespace pamctl::test
