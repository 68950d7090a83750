// PID length tracking on the rig simulator: the muscle follows a 0.05 Hz triangle between 85
// and 99 mm under a 1.7 N load, with feedback from an estimator (truth by default, or a model
// file from `pamctl train`).
//
//   pid_length_tracking [MODEL.json|truth] [duration_s]
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/sim/simulator.hpp>

int main(int argc, char** argv) {
  const std::string model = argc > 1 ? argv[1] : "truth";
  const double duration_s = argc > 2 ? std::atof(argv[2]) : 60.0;
  std::unique_ptr<pamctl::Estimator> estimator =
      model == "truth" ? std::make_unique<pamctl::TruthEstimator>() : pamctl::load_estimator(model);

  pamctl::RigSimulator rig(pamctl::SimulatorParams::paper(), /*seed=*/1);
  pamctl::PidController pid(pamctl::PidGains::simulated_rig(), pamctl::PlantModel::simulated_rig());
  pamctl::TriangleReference reference;  // 85-99 mm, 0.05 Hz
  pamctl::ClosedLoopSettings settings;  // 10 Hz, hold 0.5 s then vent, 0-300 kPa
  settings.duration_s = duration_s;
  pamctl::ClosedLoop loop(rig, *estimator, pid, reference, settings);
  const pamctl::LoopSummary s = loop.run(/*seed=*/1, pamctl::LoadProfile(1.7));

  std::printf("PID, %s feedback, triangle 85-99 mm at 1.7 N, %.0f s:\n",
              std::string(estimator->kind()).c_str(), duration_s);
  std::printf("  tracking RMSE %.3f mm, estimation RMSE %.3f mm, max error %.3f mm\n",
              s.tracking_rmse_mm, s.estimation_rmse_mm, s.max_error_mm);
  std::printf("  t [s]  reference  length  estimate  command [kPa]\n");
  for (std::size_t k = 0; k < loop.log().size(); k += 50) {
    const pamctl::TickRecord& r = loop.log()[k];
    std::printf("  %5.1f  %9.2f  %6.2f  %8.2f  %7.1f\n", r.time_s, r.reference_mm, r.length_mm,
                r.length_est_mm, r.command_kpa);
  }
  return s.tracking_rmse_mm < 5.0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
