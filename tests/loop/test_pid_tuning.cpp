// tune_pid: PID gains for a rig from its identified model (an optimisation on closed loops
// around the model and its variants). Checked on plants it was not scored on.
#include <gtest/gtest.h>

#include <memory>

#include <pamctl/controllers/reference.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/loop/closed_loop.hpp>
#include <pamctl/loop/pid_tuning.hpp>

namespace pamctl {
namespace {

// The built-in model with its regulator and length dynamics `f` times slower.
PlantModel slowed(double f) {
  PlantModel m = PlantModel::simulated_rig();
  m.dead_time_s *= f;
  m.pressure_lag_s *= f;
  m.exhaust_lag_s *= f;
  m.length_lag_s *= f;
  return m;
}

double tracking_rmse(const PidGains& g, const PlantModel& controller_model, const PlantModel& plant,
                     const char* reference, double load_n) {
  ModelPlant p(plant);
  TruthEstimator truth;
  PidController pid(g, controller_model);
  const std::unique_ptr<ReferenceSource> ref = make_reference(reference);
  ClosedLoopSettings cs;
  cs.duration_s = 60.0;
  ClosedLoop loop(p, truth, pid, *ref, cs);
  return loop.run(3, LoadProfile(load_n)).tracking_rmse_mm;
}

TEST(PidTuning, ALongerDeadTimeAndLagGetALongerLeadAndBeatThePresetOnAPlantNotScored) {
  PidTuningSettings s;
  s.iterations = 40;
  const PidTuning slow = tune_pid(slowed(2.0), PidGains::simulated_rig(), s);
  const PidTuning fast = tune_pid(slowed(0.5), PidGains::simulated_rig(), s);
  EXPECT_LE(slow.score_mm, slow.start_score_mm);
  EXPECT_GT(slow.runs, 8u * 40u);  // every score is 8 loops, at least one score per iteration
  // The feedforward leads by about the dead time and the regulator's lag.
  EXPECT_GT(slow.gains.feedforward_lead_s, fast.gains.feedforward_lead_s);
  // Only kp, ki, kd and the lead change.
  EXPECT_EQ(slow.gains.creep_compensation, PidGains::simulated_rig().creep_compensation);
  EXPECT_EQ(slow.gains.reference_model, PidGains::simulated_rig().reference_model);
  // A plant the tuning never scored: the slow model 15 % slower still, its map 0.4 mm long,
  // tracking a smooth random reference (not one of the tuning references) at another load.
  PlantModel plant = slowed(2.3);
  plant.offset_mm += 0.4;
  const double preset =
      tracking_rmse(PidGains::simulated_rig(), slowed(2.0), plant, "smooth-random", 1.2);
  const double tuned = tracking_rmse(slow.gains, slowed(2.0), plant, "smooth-random", 1.2);
  std::printf(
      "slow plant, smooth random: preset %.3f mm, tuned %.3f mm (kp %.1f ki %.1f kd %.2f "
      "lead %.2f s)\n",
      preset, tuned, slow.gains.kp_kpa_per_mm, slow.gains.ki_kpa_per_mm_s,
      slow.gains.kd_kpa_s_per_mm, slow.gains.feedforward_lead_s);
  EXPECT_LT(tuned, 0.8 * preset);
}

TEST(PidTuning, BadSettingsAndModelsAreRefusedNamingTheField) {
  PidTuningSettings s;
  s.rate_hz = 0.0;
  try {
    (void)tune_pid(PlantModel::simulated_rig(), PidGains::simulated_rig(), s);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "PidTuningSettings.rate_hz");
  }
  PlantModel bad = PlantModel::simulated_rig();
  bad.dead_time_s = -1.0;
  EXPECT_THROW((void)tune_pid(bad), ModelError);
  // No iterations: the start comes back, scored.
  s = PidTuningSettings{};
  s.iterations = 0;
  const PidTuning t = tune_pid(PlantModel::simulated_rig(), PidGains::simulated_rig(), s);
  EXPECT_EQ(t.gains.kp_kpa_per_mm, PidGains::simulated_rig().kp_kpa_per_mm);
  EXPECT_EQ(t.score_mm, t.start_score_mm);
  EXPECT_GT(t.score_mm, 0.0);
}

}  // namespace
}  // namespace pamctl
