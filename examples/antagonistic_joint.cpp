// An antagonistic joint on the joint simulator: a flexor and an extensor on a pulley, the link
// following a 0.2 Hz sine over +-30 deg at 150 kPa co-contraction under a payload it was not
// trained at. The joint PID closes the loop on the encoder, then on a linear angle estimator
// trained here on the joint's own protocol runs (both muscles' pressures and fibers).
//
//   antagonistic_joint [duration_s] [payload_n]
#include <cstdio>
#include <cstdlib>
#include <memory>

#include <pamctl/controllers/joint_controller.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/loop/joint_loop.hpp>
#include <pamctl/sim/joint.hpp>
#include <pamctl/sim/joint_protocols.hpp>

int main(int argc, char** argv) {
  const double duration_s = argc > 1 ? std::atof(argv[1]) : 30.0;
  const double payload_n = argc > 2 ? std::atof(argv[2]) : 1.9;

  // The calibration runs: the paper's train set on the joint (payloads 1.2-2.6 N), 100 Hz.
  pamctl::JointSimulateOptions sim;
  sim.rate_hz = 100.0;
  const pamctl::Dataset train = pamctl::simulate_joint_set(pamctl::ProtocolSet::kTrain, sim);
  pamctl::TrainSettings ts = pamctl::TrainSettings::paper();
  ts.inputs = {"pressure_kpa_flexor", "fiber_flexor", "pressure_kpa_extensor", "fiber_extensor"};
  ts.targets = {"angle_deg"};
  const std::unique_ptr<pamctl::ModelEstimator> linear =
      pamctl::train_estimator(pamctl::EstimatorKind::kLinear, train, ts);

  pamctl::JointSimulator joint(pamctl::JointSimulatorParams::paper(), /*seed=*/1);
  pamctl::JointPidController pid(pamctl::JointPidGains::simulated_joint());
  pamctl::JointLoopSettings settings;  // sine 0.2 Hz, +-30 deg, 100 Hz, 150 kPa
  settings.duration_s = duration_s;
  std::printf(
      "joint PID, sine 0.2 Hz over +-30 deg, 150 kPa co-contraction, payload %.1f N, "
      "%.0f s\n",
      payload_n, duration_s);
  std::printf("  feedback   angle RMSE [deg]  estimate RMSE [deg]  co-contraction max error\n");
  double encoder_rmse = 0.0;
  for (pamctl::Estimator* estimator :
       {static_cast<pamctl::Estimator*>(nullptr), static_cast<pamctl::Estimator*>(linear.get())}) {
    pamctl::JointLoop loop(joint, estimator, pid, settings);
    const pamctl::JointLoopSummary r = loop.run(/*seed=*/2, payload_n);
    if (estimator == nullptr) encoder_rmse = r.angle_rmse_deg;
    std::printf("  %-9s  %16.2f  %19.2f  %23.1f %%\n", estimator ? "linear" : "encoder",
                r.angle_rmse_deg, r.estimate_rmse_deg, 100.0 * r.co_contraction_max_error);
  }
  return encoder_rmse < 10.0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
