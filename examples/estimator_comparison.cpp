// The paper's point, closed-loop: the same controller fed by the true length, the LSTM
// estimate and the linear-regression estimate (Eq. 2). Prints one table row per
// (controller, feedback, reference) with the tracking RMSE of the true length, averaged over
// loads 1.2, 1.7, 2.1 and 2.6 N.
//
//   estimator_comparison [--lstm LSTM.json] [--linear LINEAR.json] [--duration-s S]
//                        [--controllers pid,mpc]
// Without --linear the linear model is fitted here on the simulated training set (instant);
// without --lstm the LSTM rows are skipped (train one with `pamctl train --model lstm`).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

namespace {

struct Feedback {
  std::string name;
  std::string model;  // "truth", a path, or "" for the in-process linear fit
};

std::unique_ptr<pamctl::Estimator> make_estimator(const Feedback& f) {
  if (f.model == "truth") return std::make_unique<pamctl::TruthEstimator>();
  if (!f.model.empty()) return pamctl::load_estimator(f.model);
  const pamctl::Dataset train = pamctl::simulate_set(pamctl::ProtocolSet::kTrain);
  return pamctl::train_estimator(pamctl::EstimatorKind::kLinear, train,
                                 pamctl::TrainSettings::fast());
}

}  // namespace

int main(int argc, char** argv) {
  std::string lstm;
  std::string linear;
  std::string controllers = "pid,mpc";
  double duration_s = 60.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--lstm"))
      lstm = argv[i + 1];
    else if (!std::strcmp(argv[i], "--linear"))
      linear = argv[i + 1];
    else if (!std::strcmp(argv[i], "--duration-s"))
      duration_s = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--controllers"))
      controllers = argv[i + 1];
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  std::vector<Feedback> feedbacks = {{"truth", "truth"}};
  if (!lstm.empty()) feedbacks.push_back({"lstm", lstm});
  feedbacks.push_back({"linear", linear});
  const double loads[] = {1.2, 1.7, 2.1, 2.6};
  const char* references[] = {"triangle", "smooth-random"};

  std::printf("%-4s %-7s %-14s %12s %12s %10s\n", "ctl", "feedback", "reference", "track_rmse",
              "est_rmse", "max_err");
  for (const Feedback& f : feedbacks) {
    std::unique_ptr<pamctl::Estimator> estimator = make_estimator(f);
    for (const char* ref_name : references) {
      for (const std::string ctl : {"pid", "mpc"}) {
        if (controllers.find(ctl) == std::string::npos) continue;
        double track = 0.0, est = 0.0, max_err = 0.0;
        for (double load : loads) {
          pamctl::RigSimulator rig(pamctl::SimulatorParams::paper(), 1);
          std::unique_ptr<pamctl::Controller> c;
          if (ctl == "pid")
            c = std::make_unique<pamctl::PidController>(pamctl::PidGains::simulated_rig(),
                                                        pamctl::PlantModel::simulated_rig());
          else
            c = std::make_unique<pamctl::MpcController>(pamctl::PlantModel::simulated_rig(),
                                                        pamctl::MpcSettings::simulated_rig());
          std::unique_ptr<pamctl::ReferenceSource> ref = pamctl::make_reference(ref_name);
          pamctl::ClosedLoopSettings cs;
          cs.duration_s = duration_s;
          pamctl::ClosedLoop loop(rig, *estimator, *c, *ref, cs);
          const pamctl::LoopSummary s = loop.run(1, pamctl::LoadProfile(load));
          track += s.tracking_rmse_mm / 4.0;
          est += s.estimation_rmse_mm / 4.0;
          max_err = std::max(max_err, s.max_error_mm);
        }
        std::printf("%-4s %-8s %-14s %9.3f mm %9.3f mm %7.2f mm\n", ctl.c_str(), f.name.c_str(),
                    ref_name, track, est, max_err);
      }
    }
  }
  return EXIT_SUCCESS;
}
