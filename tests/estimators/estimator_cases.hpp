#pragma once
// The estimator kinds the shared suite runs over, each with the data it is trained and
// tested on. Small sizes keep the whole suite fast.

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <pamctl/estimators/estimator.hpp>
#include <pamctl/estimators/training.hpp>

#include "synthetic.hpp"

namespace pamctl::test {

struct EstimatorCase {
  std::string name;   ///< kind()
  std::string label;  ///< test name suffix
  std::vector<std::string> inputs;
  std::vector<std::string> targets;
  std::size_t lookback = 1;
  std::size_t warm_up = 1;       ///< samples until Status::kOk
  bool has_model_fields = true;  ///< has preprocessing and weights in its file
  std::function<std::unique_ptr<Estimator>(const Dataset&)> make;
  std::function<Dataset()> train_data;
  std::function<Dataset()> test_data;
};

/// Names the case in test output (instead of a byte dump).
inline void PrintTo(const EstimatorCase& c, std::ostream* os) { *os << c.label; }

inline TrainSettings tiny_settings() {
  TrainSettings s = TrainSettings::fast();
  s.hidden = {6, 6};
  s.lookback = 5;
  s.filter_window = 3;
  s.epochs = 2;
  s.batch = 32;
  s.patience = 0;
  s.threads = 1;
  return s;
}

inline std::vector<EstimatorCase> all_cases() {
  std::vector<EstimatorCase> cases;
  const std::vector<std::string> paper_in = {col::kPressure, col::kFiber};
  const std::vector<std::string> paper_out = {col::kLength};
  auto muscle_train = [] { return muscle_data({1.2, 2.6}, 80, 1); };
  auto muscle_test = [] { return muscle_data({1.9}, 60, 2); };
  auto synth_train = [] { return play_system_data(3, 80, 3); };
  auto synth_test = [] { return play_system_data(2, 60, 4); };
  auto trained = [](EstimatorKind kind, TrainSettings s) {
    return [kind, s](const Dataset& d) -> std::unique_ptr<Estimator> {
      return train_estimator(kind, d, s);
    };
  };
  {
    TrainSettings s = tiny_settings();
    cases.push_back({"linear", "linear", paper_in, paper_out, 1, 3, true,
                     trained(EstimatorKind::kLinear, s), muscle_train, muscle_test});
    TrainSettings m = s;
    m.inputs = kSynthInputs;
    m.targets = kSynthTargets;
    m.filter_window = 1;
    cases.push_back({"linear", "linear_3in_2out", kSynthInputs, kSynthTargets, 1, 1, true,
                     trained(EstimatorKind::kLinear, m), synth_train, synth_test});
  }
  {
    const TrainSettings s = tiny_settings();
    cases.push_back({"mlp", "mlp", paper_in, paper_out, 1, 3, true, trained(EstimatorKind::kMlp, s),
                     muscle_train, muscle_test});
    cases.push_back({"lstm", "lstm", paper_in, paper_out, 5, 7, true,
                     trained(EstimatorKind::kLstm, s), muscle_train, muscle_test});
    TrainSettings m = s;
    m.inputs = kSynthInputs;
    m.targets = kSynthTargets;
    m.filter_window = 1;
    cases.push_back({"lstm", "lstm_3in_2out", kSynthInputs, kSynthTargets, 5, 5, true,
                     trained(EstimatorKind::kLstm, m), synth_train, synth_test});
  }
  cases.push_back({"truth",
                   "truth",
                   {col::kLength},
                   paper_out,
                   1,
                   1,
                   false,
                   [](const Dataset&) { return std::make_unique<TruthEstimator>(); },
                   muscle_train,
                   muscle_test});
  return cases;
}

}  // namespace pamctl::test
