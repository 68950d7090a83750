#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/error.hpp>

namespace pamctl {
namespace {

PidGains plain(double kp, double ki, double kd = 0.0) {
  PidGains g;
  g.kp_kpa_per_mm = kp;
  g.ki_kpa_per_mm_s = ki;
  g.kd_kpa_s_per_mm = kd;
  g.feedforward = false;
  g.min_kpa = -1000.0;  // unclamped unless a test says otherwise
  g.max_kpa = 300.0;    // the highest limit validate() accepts (kMaxCommandKpa)
  g.integral_min_kpa = -1000.0;
  g.integral_max_kpa = 1000.0;
  return g;
}

ControlInput input(double ref, double y, double dt = 0.1) {
  ControlInput in;
  in.dt_s = dt;
  in.reference_mm = ref;
  in.length_est_mm = y;
  in.load_n = 1.7;
  return in;
}

TEST(PidGains, ValidateNamesTheField) {
  PidGains g;
  g.kp_kpa_per_mm = -1.0;
  try {
    g.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "PidGains.kp_kpa_per_mm");
  }
  g = PidGains{};
  g.setpoint_weight_p = 1.5;
  EXPECT_THROW(g.validate(), ConfigError);
  g = PidGains{};
  g.max_kpa = g.min_kpa;
  EXPECT_THROW(g.validate(), ConfigError);
  g = PidGains{};
  g.creep_compensation = 1.5;
  try {
    g.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "PidGains.creep_compensation");
  }
  EXPECT_NO_THROW(PidGains::simulated_rig().validate());
  // Feedforward without a model is a configuration error, not a silent zero.
  EXPECT_THROW(PidController(PidGains{}), ConfigError);
}

TEST(Pid, SignMoreLengthMeansMorePressure) {
  PidController pid(plain(10.0, 0.0));
  pid.reset(kNotMeasured);
  // Too long (y > r): the muscle must contract, so the command rises above its start.
  const double too_long = pid.update(input(90.0, 95.0)).command_kpa;
  pid.reset(kNotMeasured);
  const double too_short = pid.update(input(90.0, 85.0)).command_kpa;
  EXPECT_GT(too_long, too_short);
}

TEST(Pid, ProportionalAndIntegralMatchHandComputation) {
  PidController pid(plain(10.0, 5.0));
  pid.reset(0.0);  // bumpless from 0 kPa
  // First tick: P = 10 * 2 = 20, integral set so that the output is 0, then integrates.
  EXPECT_NEAR(pid.update(input(90.0, 92.0)).command_kpa, 0.0, 1e-12);
  EXPECT_NEAR(pid.integral_kpa(), -20.0 + 5.0 * 2.0 * 0.1, 1e-12);
  // Same error: the output grows by ki * e * dt per tick.
  EXPECT_NEAR(pid.update(input(90.0, 92.0)).command_kpa, 1.0, 1e-12);
  EXPECT_NEAR(pid.update(input(90.0, 92.0)).command_kpa, 2.0, 1e-12);
}

TEST(Pid, DerivativeOnMeasurementHasNoKickOnSteps) {
  PidController pid(plain(0.0, 0.0, 4.0));
  pid.reset(kNotMeasured);
  (void)pid.update(input(90.0, 92.0));
  const double before = pid.update(input(90.0, 92.0)).command_kpa;
  const double after_step = pid.update(input(80.0, 92.0)).command_kpa;  // reference jumps
  EXPECT_DOUBLE_EQ(before, after_step);
  // A moving measurement does produce a derivative action, filtered: kd * dy / (tf + dt).
  const double moving = pid.update(input(80.0, 93.0)).command_kpa;
  EXPECT_NEAR(moving - after_step, 4.0 * 1.0 / (0.1 + 0.1), 1e-9);
}

TEST(Pid, OutputLimitsAndSlew) {
  PidGains g = plain(100.0, 0.0);
  g.min_kpa = 0.0;
  g.max_kpa = 300.0;
  g.slew_kpa_per_s = 200.0;  // 20 kPa per tick
  PidController pid(g);
  pid.reset(100.0);
  (void)pid.update(input(90.0, 90.0));
  ControlOutput out = pid.update(input(90.0, 99.0));
  EXPECT_DOUBLE_EQ(out.command_kpa, 120.0);
  EXPECT_EQ(out.status, Status::kSaturated);
  for (int k = 0; k < 20; ++k) out = pid.update(input(90.0, 99.0));
  EXPECT_DOUBLE_EQ(out.command_kpa, 300.0);
}

// After a long saturation, an anti-windup PID leaves the limit soon after the error reverses;
// without it (huge tracking time, no conditional stop) it stays stuck much longer.
int ticks_to_leave_saturation(AntiWindup mode, double tracking_time_s) {
  PidGains g = plain(2.0, 20.0);
  g.min_kpa = 0.0;
  g.max_kpa = 300.0;
  g.anti_windup = mode;
  g.tracking_time_s = tracking_time_s;
  PidController pid(g);
  pid.reset(kNotMeasured);
  for (int k = 0; k < 100; ++k) (void)pid.update(input(80.0, 95.0));  // saturates at 300
  for (int k = 0; k < 1000; ++k)
    if (pid.update(input(80.0, 79.0)).command_kpa < 299.0) return k;
  return 1000;
}

TEST(Pid, AntiWindupLeavesSaturationQuickly) {
  const int back_calc = ticks_to_leave_saturation(AntiWindup::kBackCalculation, 0.2);
  const int conditional = ticks_to_leave_saturation(AntiWindup::kConditional, 1e9);
  const int windup = ticks_to_leave_saturation(AntiWindup::kBackCalculation, 1e9);
  EXPECT_LT(back_calc, 5);
  EXPECT_LT(conditional, 5);
  EXPECT_GT(windup, 20 * back_calc);
}

TEST(Pid, IntegralClamp) {
  PidGains g = plain(0.0, 100.0);
  g.integral_max_kpa = 50.0;
  PidController pid(g);
  pid.reset(kNotMeasured);
  for (int k = 0; k < 100; ++k) (void)pid.update(input(80.0, 90.0));
  EXPECT_DOUBLE_EQ(pid.integral_kpa(), 50.0);
}

TEST(Pid, SetpointWeightingScalesTheReferenceChange) {
  PidGains g = plain(10.0, 0.0);
  g.setpoint_weight_p = 0.5;
  PidController pid(g);
  pid.reset(kNotMeasured);
  const double u0 = pid.update(input(90.0, 90.0)).command_kpa;
  const double u1 = pid.update(input(86.0, 90.0)).command_kpa;  // reference down 4 mm
  EXPECT_NEAR(u1 - u0, 10.0 * 0.5 * 4.0, 1e-12);
}

TEST(Pid, BumplessReset) {
  PidController pid(PidGains::simulated_rig(), PlantModel::nominal());
  pid.reset(137.0);
  EXPECT_NEAR(pid.update(input(90.0, 93.0)).command_kpa, 137.0, 1e-9);
}

TEST(Pid, FeedforwardInvertsTheStaticMapAtTheLoad) {
  PidGains g = plain(0.0, 0.0);
  g.feedforward = true;
  g.min_kpa = 0.0;
  g.max_kpa = 300.0;
  const PlantModel m = PlantModel::nominal();
  PidController pid(g, m);
  pid.reset(kNotMeasured);
  ControlInput in = input(90.0, 90.0);
  in.load_n = 2.5;
  const double u = pid.update(in).command_kpa;
  EXPECT_NEAR(m.static_length_mm(u, 2.5), 90.0, 1e-6);
  EXPECT_DOUBLE_EQ(pid.feedforward_kpa(), u);
}

// Two-degree-of-freedom feedforward on the first tick, where the model's creep state is the
// measured length y: u_ff = l_ss^-1(r + a c (r - y) / (1 - c)), by hand, for a share a of the
// creep inverted (0: the static map alone, 1: in full).
TEST(Pid, TwoDofFeedforwardInvertsTheChosenShareOfTheCreep) {
  const PlantModel m = PlantModel::simulated_rig();
  const double c = m.creep_fraction;
  ASSERT_GT(c, 0.1);
  const double r = 88.0, y = 95.0, load = 1.7;
  for (double a : {0.0, 0.85, 1.0}) {
    PidGains g = PidGains::simulated_rig();
    g.creep_compensation = a;
    PidController pid(g, m);
    pid.reset(40.0);
    ControlInput in = input(r, y);  // no preview: the feedforward reads the reference now
    in.pressure_kpa = 40.0;
    in.load_n = load;
    (void)pid.update(in);
    const double expected = m.inverse_static_kpa(r + a * c * (r - y) / (1.0 - c), load);
    EXPECT_NEAR(pid.feedforward_kpa(), expected, 1e-9) << "a = " << a;
  }
  // More of the creep inverted: more pressure for a contraction.
  PidGains lo = PidGains::simulated_rig(), hi = lo;
  lo.creep_compensation = 0.5;
  hi.creep_compensation = 1.0;
  PidController a(lo, m), b(hi, m);
  a.reset(40.0);
  b.reset(40.0);
  ControlInput in = input(r, y);
  in.load_n = load;
  (void)a.update(in);
  (void)b.update(in);
  EXPECT_GT(b.feedforward_kpa(), a.feedforward_kpa() + 5.0);
}

TEST(Pid, NonFiniteInputHoldsAndReports) {
  PidController pid(plain(10.0, 1.0));
  pid.reset(50.0);
  (void)pid.update(input(90.0, 90.0));
  const ControlOutput out = pid.update(input(90.0, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(out.status, Status::kInvalidInput);
  EXPECT_DOUBLE_EQ(out.command_kpa, 50.0);
}

}  // namespace
}  // namespace pamctl

namespace pamctl {
namespace {

TEST(Pid, ReferenceRateLimitTurnsAStepIntoARamp) {
  PidGains g = plain(10.0, 0.0);
  g.reference_rate_mm_per_s = 2.0;  // 0.2 mm per 0.1 s tick
  PidController pid(g);
  pid.reset(kNotMeasured);
  const double u0 = pid.update(input(90.0, 90.0)).command_kpa;
  // The reference drops 5 mm: the P term sees 0.2 mm more per tick, not 5 mm at once.
  for (int k = 1; k <= 5; ++k)
    EXPECT_NEAR(pid.update(input(85.0, 90.0)).command_kpa - u0, 10.0 * 0.2 * k, 1e-9) << k;
  PidGains bad = g;
  bad.reference_rate_mm_per_s = 0.0;
  EXPECT_THROW(bad.validate(), ConfigError);
}

TEST(Pid, ReferenceRateLimitAlsoShapesTheTwoDofFeedforward) {
  // The two-degree-of-freedom preset reads the reference ahead in the preview; with a rate
  // limit it must read the ramp, not the step. Independent reference: a PID without a limit
  // fed the ramp (and its preview) by hand commands the same on every tick.
  PidGains limited = PidGains::simulated_rig();
  limited.reference_rate_mm_per_s = 2.0;  // 0.2 mm per 0.1 s tick
  PidController a(limited, PlantModel::simulated_rig());
  PidController b(PidGains::simulated_rig(), PlantModel::simulated_rig());
  a.reset(40.0);
  b.reset(40.0);
  const int n = 60;
  const int preview = 20;
  std::vector<double> raw(n + preview + 1);
  std::vector<double> ramp(raw.size());
  for (std::size_t k = 0; k < raw.size(); ++k) {
    raw[k] = k < 3 ? 90.0 : 85.0;
    ramp[k] = k == 0 ? raw[0] : std::clamp(raw[k], ramp[k - 1] - 0.2, ramp[k - 1] + 0.2);
  }
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    ControlInput in = input(raw[i], 90.0 - 0.1 * k);
    in.pressure_kpa = 40.0 + k;
    in.preview_mm = raw.data() + i + 1;
    in.preview_size = preview;
    ControlInput by_hand = in;
    by_hand.reference_mm = ramp[i];
    by_hand.preview_mm = ramp.data() + i + 1;
    EXPECT_NEAR(a.update(in).command_kpa, b.update(by_hand).command_kpa, 1e-9) << "tick " << k;
  }
}

}  // namespace
}  // namespace pamctl
