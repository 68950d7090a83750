// MPC length tracking on the rig simulator: Ipopt MPC (horizon 20 = 2 s at 10 Hz) on the
// model identified from the simulator, following a smooth random reference in 85-99 mm at
// 2.1 N. Prints the tracking figures and the solve times.
//
//   mpc_length_tracking [MODEL.json|truth] [duration_s] [PLANT.json]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/sim/simulator.hpp>

int main(int argc, char** argv) {
  const std::string model = argc > 1 ? argv[1] : "truth";
  const double duration_s = argc > 2 ? std::atof(argv[2]) : 60.0;
  const pamctl::PlantModel plant =
      argc > 3 ? pamctl::load_plant_model(argv[3]) : pamctl::PlantModel::simulated_rig();
  std::unique_ptr<pamctl::Estimator> estimator =
      model == "truth" ? std::make_unique<pamctl::TruthEstimator>() : pamctl::load_estimator(model);

  pamctl::RigSimulator rig(pamctl::SimulatorParams::paper(), /*seed=*/2);
  pamctl::MpcSettings ms = pamctl::MpcSettings::simulated_rig();
  // The whole period as the budget: on a loaded machine a solve can take tens of ms, and a
  // missed deadline falls back to the shifted previous plan (counted below).
  ms.deadline_ms = 100.0;
  pamctl::MpcController mpc(plant, ms);
  pamctl::ReferenceSettings rs;
  rs.seed = 2;
  pamctl::RandomReference reference(rs, /*smooth=*/true);
  pamctl::ClosedLoopSettings settings;
  settings.duration_s = duration_s;
  // The loop hands the MPC the reference over its whole horizon (2 s ahead): it asks the
  // controller (Controller::preview_ticks), at any loop rate.
  pamctl::ClosedLoop loop(rig, *estimator, mpc, reference, settings);
  const pamctl::LoopSummary s = loop.run(/*seed=*/2, pamctl::LoadProfile(2.1));

  std::printf("MPC, %s feedback, smooth random 85-99 mm at 2.1 N, %.0f s:\n",
              std::string(estimator->kind()).c_str(), duration_s);
  std::printf("  tracking RMSE %.3f mm, estimation RMSE %.3f mm, max error %.3f mm\n",
              s.tracking_rmse_mm, s.estimation_rmse_mm, s.max_error_mm);
  std::printf("  solve time median %.2f ms, p99 %.2f ms; %zu fallback ticks\n", s.solve_ms_median,
              s.solve_ms_p99, s.fallback_ticks);
  // Smoke test: the loop ran and produced finite figures (timing depends on the machine).
  return std::isfinite(s.tracking_rmse_mm) ? EXIT_SUCCESS : EXIT_FAILURE;
}
