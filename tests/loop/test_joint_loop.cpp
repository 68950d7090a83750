// The joint PID baseline (its control law written out again here) and the joint's closed loop
// on the joint simulator, with the encoder and with a trained estimator.
#include <pamctl/controllers/joint_controller.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/loop/joint_loop.hpp>
#include <pamctl/sim/joint.hpp>
#include <pamctl/sim/joint_protocols.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <pamctl/error.hpp>

namespace pamctl {
namespace {

JointControlInput at(double reference, double angle, double mean = 150.0) {
  JointControlInput in;
  in.dt_s = 0.01;
  in.reference_deg = reference;
  in.angle_est_deg = angle;
  in.mean_pressure_kpa = mean;
  return in;
}

JointPidGains proportional(double kp) {
  JointPidGains g;
  g.kp_kpa_per_deg = kp;
  g.ki_kpa_per_deg_s = 0.0;
  g.kd_kpa_s_per_deg = 0.0;
  return g;
}

TEST(JointPid, SplitsTheDifferenceAroundTheWantedCoContraction) {
  JointPidController pid(proportional(4.0));
  pid.reset({std::nan(""), std::nan("")});
  const JointControlOutput o = pid.update(at(10.0, 2.5));  // error 7.5 deg: 30 kPa
  EXPECT_EQ(o.status, Status::kOk);
  EXPECT_DOUBLE_EQ(o.command_kpa[0], 165.0);
  EXPECT_DOUBLE_EQ(o.command_kpa[1], 135.0);
  // Near the top the pair shifts down together: the difference is kept, the mean given up.
  const JointControlOutput high = pid.update(at(10.0, -15.0, 280.0));  // 100 kPa
  EXPECT_DOUBLE_EQ(high.command_kpa[0], 300.0);
  EXPECT_DOUBLE_EQ(high.command_kpa[1], 200.0);
  const JointControlOutput low = pid.update(at(-10.0, 15.0, 20.0));  // -100 kPa
  EXPECT_DOUBLE_EQ(low.command_kpa[0], 0.0);
  EXPECT_DOUBLE_EQ(low.command_kpa[1], 100.0);
  // Wider than the range: saturated at the range's ends.
  const JointControlOutput sat = pid.update(at(100.0, 0.0));
  EXPECT_EQ(sat.status, Status::kSaturated);
  EXPECT_DOUBLE_EQ(sat.command_kpa[0], 300.0);
  EXPECT_DOUBLE_EQ(sat.command_kpa[1], 0.0);
}

TEST(JointPid, IntegratesConditionallyAndDifferentiatesTheMeasurement) {
  JointPidGains g = proportional(2.0);
  g.ki_kpa_per_deg_s = 10.0;
  JointPidController pid(g);
  pid.reset({std::nan(""), std::nan("")});
  // A constant error of 1 deg: the integral grows by ki * e * dt each tick.
  double d = 0.0;
  for (int k = 1; k <= 50; ++k) {
    const JointControlOutput o = pid.update(at(1.0, 0.0));
    d = o.command_kpa[0] - o.command_kpa[1];
    EXPECT_NEAR(d, 2.0 + 10.0 * 0.01 * k, 1e-9);
  }
  // Saturated for a long time: the integral stops where the difference met the range, so the
  // reversed error leaves saturation at once (no wind-up).
  for (int k = 0; k < 2000; ++k) (void)pid.update(at(60.0, 0.0));
  const JointControlOutput back = pid.update(at(0.0, 10.0));
  EXPECT_EQ(back.status, Status::kOk);
  EXPECT_LT(back.command_kpa[0] - back.command_kpa[1], 300.0);
  // The derivative acts on the measured angle: a reference step gives no kick.
  JointPidGains dg = proportional(0.0);
  dg.kd_kpa_s_per_deg = 1.0;
  dg.derivative_filter_s = 0.0;
  JointPidController dpid(dg);
  dpid.reset({std::nan(""), std::nan("")});
  (void)dpid.update(at(0.0, 0.0));
  const JointControlOutput step = dpid.update(at(20.0, 0.0));
  EXPECT_DOUBLE_EQ(step.command_kpa[0], step.command_kpa[1]);
  const JointControlOutput moving = dpid.update(at(20.0, 0.1));  // 10 deg/s: -10 kPa
  EXPECT_NEAR(moving.command_kpa[0] - moving.command_kpa[1], -10.0, 1e-9);
}

TEST(JointPid, HoldsOnAnUnusableEstimateAndStartsBumplessly) {
  JointPidController pid(proportional(4.0));
  pid.reset({200.0, 100.0});
  JointControlOutput o = pid.update(at(5.0, 5.0));  // no error: the carried difference
  EXPECT_DOUBLE_EQ(o.command_kpa[0] - o.command_kpa[1], 100.0);
  JointControlInput bad = at(5.0, std::nan(""));
  o = pid.update(bad);
  EXPECT_EQ(o.status, Status::kHolding);
  EXPECT_DOUBLE_EQ(o.command_kpa[0], 200.0);
  bad = at(5.0, 5.0);
  bad.estimate_status = Status::kInvalidInput;
  EXPECT_EQ(pid.update(bad).status, Status::kHolding);
  JointPidGains wrong;
  wrong.max_kpa = wrong.min_kpa;
  EXPECT_THROW(JointPidController{wrong}, ConfigError);
}

TEST(JointLoop, ThePidTracksASineOnTheEncoderAndHoldsTheCoContraction) {
  JointSimulator joint;
  JointPidController pid;
  JointLoopSettings s;  // sine 0.2 Hz over +-30 deg at 100 Hz, 150 kPa
  JointLoop loop(joint, nullptr, pid, s);
  const JointLoopSummary r = loop.run(1, 1.6);
  EXPECT_EQ(r.ticks, 3000u);
  // The reference's RMS is 21 deg; the loop follows it within a few degrees.
  EXPECT_LT(r.angle_rmse_deg, 3.5);
  EXPECT_LT(r.co_contraction_max_error, 0.06);
  EXPECT_EQ(r.estimate_rmse_deg, 0.0);
  const Dataset& log = loop.log();
  EXPECT_EQ(log.rows(), 3500u);
  for (const char* c : {"reference_deg", "angle_deg", "angle_est_deg", "command_kpa_flexor",
                        "fiber_extensor", "load_n_flexor", "payload_n", "mean_pressure_ref_kpa"})
    EXPECT_TRUE(log.has_numeric(c)) << c;
  EXPECT_EQ(log.meta("command_timing"), "ending");
  // Deterministic: the same seed gives the same log.
  const std::vector<double> first = log.numeric("angle_deg");
  (void)loop.run(1, 1.6);
  EXPECT_EQ(loop.log().numeric("angle_deg"), first);
}

TEST(JointLoop, ClosesOnATrainedAngleEstimatorAndRefusesOneOfTheWrongChannels) {
  JointSimulateOptions o;
  o.rate_hz = 100.0;
  o.rest_s = 1.0;
  const Dataset train = simulate_joint_set(ProtocolSet::kTrain, o);
  TrainSettings ts = TrainSettings::paper();
  ts.inputs = {"pressure_kpa_flexor", "fiber_flexor", "pressure_kpa_extensor", "fiber_extensor"};
  ts.targets = {"angle_deg"};
  const std::unique_ptr<ModelEstimator> linear = train_estimator(EstimatorKind::kLinear, train, ts);
  JointSimulator joint;
  JointPidController pid;
  JointLoopSettings s;
  s.duration_s = 20.0;
  JointLoop loop(joint, linear.get(), pid, s);
  const JointLoopSummary r = loop.run(3, 1.9);
  // The loop follows its estimate; the estimate is a few degrees off the encoder.
  EXPECT_GT(r.estimate_rmse_deg, 0.1);
  EXPECT_LT(r.estimate_rmse_deg, 8.0);
  EXPECT_LT(r.angle_rmse_deg, 10.0);
  EXPECT_EQ(r.held_ticks, 0u);

  // A model fed a column the joint's sensors do not give (here a copy of the encoder).
  Dataset with_extra = train;
  with_extra.set_numeric("encoder_copy", train.numeric("angle_deg"));
  TrainSettings wrong_inputs = ts;
  wrong_inputs.inputs = {"pressure_kpa_flexor", "encoder_copy"};
  const std::unique_ptr<ModelEstimator> cheat =
      train_estimator(EstimatorKind::kLinear, with_extra, wrong_inputs);
  try {
    JointLoop bad(joint, cheat.get(), pid, s);
    FAIL() << "an estimator of a column the joint has not is refused";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'encoder_copy' is not a joint channel"),
              std::string::npos)
        << e.what();
  }
  TrainSettings wrong_target = ts;
  wrong_target.targets = {"length_mm_flexor"};
  const std::unique_ptr<ModelEstimator> lengths =
      train_estimator(EstimatorKind::kLinear, train, wrong_target);
  EXPECT_THROW(JointLoop(joint, lengths.get(), pid, s), ConfigError);
  JointLoopSettings bad_ref = s;
  bad_ref.reference = "sinus";
  EXPECT_THROW(JointLoop(joint, nullptr, pid, bad_ref), ConfigError);
}

}  // namespace
}  // namespace pamctl
