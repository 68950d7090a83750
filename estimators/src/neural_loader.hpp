#pragma once
// Entry points of the neural estimators used by the factory and the trainer. Private.

#include <memory>

#include <pamctl/dataset.hpp>
#include <pamctl/estimators/training.hpp>

#include "model_file.hpp"

namespace pamctl::detail {

/// Builds an MLP or LSTM estimator from a parsed model file.
std::unique_ptr<Estimator> load_neural(const model_file::Json& doc, const model_file::Reader& r);

/// Trains an MLP or LSTM estimator.
std::unique_ptr<ModelEstimator> train_neural(EstimatorKind kind, const Dataset& data,
                                             const TrainSettings& settings, TrainSummary* summary);

}  // namespace pamctl::detail
