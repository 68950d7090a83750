// `pamctl identify --tune-pid` writes the PID gains tune_pid() finds for the identified model
// into the plant file (its "pid" block), and `track --plant` / `node control --plant` close
// the PID with them; a plant file without the block keeps the preset.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/error.hpp>
#include <pamctl/loop/pid_tuning.hpp>

#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

class TunePidTool : public ToolTest {};

TEST_F(TunePidTool, IdentifyWritesTheTunedGainsAndTrackUsesThem) {
  ASSERT_EQ(run("simulate --protocol train --seed 1 --rate-hz 20 --out " + p("train.csv")).code, 0);
  ToolResult r = run("identify --data " + p("train.csv") + " --out " + p("plain.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const PlantModel plain = load_plant_model(p("plain.json"));
  EXPECT_FALSE(nlohmann::json::parse(slurp(p("plain.json"))).contains("pid"));
  r = run("identify --data " + p("train.csv") + " --out " + p("tuned.json") + " --tune-pid");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("  PID         kp "), std::string::npos) << r.out;
  const PlantModel tuned = load_plant_model(p("tuned.json"));
  // The gains are tune_pid()'s on the same model, bit for bit (it is deterministic).
  const PidTuning t = tune_pid(plain);
  EXPECT_EQ(tuned.pid_kp_kpa_per_mm, t.gains.kp_kpa_per_mm);
  EXPECT_EQ(tuned.pid_ki_kpa_per_mm_s, t.gains.ki_kpa_per_mm_s);
  EXPECT_EQ(tuned.pid_kd_kpa_s_per_mm, t.gains.kd_kpa_s_per_mm);
  EXPECT_EQ(tuned.pid_feedforward_lead_s, t.gains.feedforward_lead_s);
  EXPECT_EQ(tuned.pid_rate_hz, 10.0);
  EXPECT_LE(tuned.pid_score_mm, tuned.pid_preset_score_mm);
  const PidGains g = PidGains::for_plant(tuned);
  EXPECT_EQ(g.kp_kpa_per_mm, tuned.pid_kp_kpa_per_mm);
  EXPECT_EQ(g.creep_compensation, PidGains::simulated_rig().creep_compensation);
  EXPECT_EQ(PidGains::for_plant(plain).kp_kpa_per_mm, PidGains::simulated_rig().kp_kpa_per_mm);
  // track --plant closes the PID with them, and says so; without the block, the preset.
  const std::string track =
      "track --controller pid --estimator truth --reference triangle "
      "--load-n 1.2 --duration-s 20 --format json --plant ";
  r = run(track + p("tuned.json") + " --out " + p("t.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("PID gains tuned for " + p("tuned.json") + " at 10 Hz"), std::string::npos)
      << r.err;
  const double tuned_rmse = nlohmann::json::parse(r.out)["tracking_rmse_mm"].get<double>();
  r = run(track + p("plain.json") + " --out " + p("p.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("PID gains tuned"), std::string::npos) << r.err;
  const double preset_rmse = nlohmann::json::parse(r.out)["tracking_rmse_mm"].get<double>();
  EXPECT_NE(tuned_rmse, preset_rmse);  // other gains, another run
}

TEST_F(TunePidTool, BadPidBlocksAndOptionsAreRefusedNamingTheField) {
  auto j = nlohmann::json::parse(to_json(PlantModel::simulated_rig()));
  j["pid"] = {{"kp_kpa_per_mm", 20.0},
              {"kd_kpa_s_per_mm", 1.0},
              {"feedforward_lead_s", 0.4},
              {"rate_hz", 10.0}};
  try {
    (void)parse_plant_model(j.dump(), "p.json");
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "pid.ki_kpa_per_mm_s");
  }
  j["pid"]["ki_kpa_per_mm_s"] = -3.0;
  try {
    (void)parse_plant_model(j.dump(), "p.json");
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "pid.ki_kpa_per_mm_s");
    EXPECT_NE(std::string(e.what()).find("expected a finite gain >= 0"), std::string::npos)
        << e.what();
  }
  write_text(p("d.csv"), "time_s,command_kpa,pressure_kpa,load_n,length_mm\n0,0,0,1,100\n");
  const ToolResult r =
      run("identify --data " + p("d.csv") + " --out " + p("o.json") + " --pid-rate-hz 20");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.last_err_line().find("--pid-rate-hz: only used with --tune-pid"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(p("o.json")));
}

}  // namespace
}  // namespace pamctl::test
