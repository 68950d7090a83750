#include <pamctl/error.hpp>

#include "neural_loader.hpp"

namespace pamctl::detail {

// Until the neural-network engine lands the neural kinds are refused with a clear message.
std::unique_ptr<Estimator> load_neural(const model_file::Json& doc, const model_file::Reader& r) {
  r.fail("kind", "this build has no neural-network engine for kind " + doc.at("kind").dump());
}

std::unique_ptr<ModelEstimator> train_neural(EstimatorKind kind, const Dataset&,
                                             const TrainSettings&, TrainSummary*) {
  throw ConfigError("model", std::string("this build cannot train ") + to_string(kind) +
                                 " models yet (no neural-network engine)");
}

}  // namespace pamctl::detail
