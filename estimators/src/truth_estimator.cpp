#include <cmath>

#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/rig_log.hpp>

namespace pamctl {

Estimate TruthEstimator::update(const Sample& sample) noexcept {
  if (!std::isfinite(sample.length_mm)) return Estimate{last_mm_, Status::kInvalidInput};
  last_mm_ = sample.length_mm;
  return Estimate{last_mm_, Status::kOk};
}

std::vector<double> TruthEstimator::predict(const Dataset& data) const {
  return data.numeric(col::kLength);
}

void TruthEstimator::save(const std::string& path) const {
  const nlohmann::json j = {{"format", "pamctl-model"}, {"version", 1}, {"kind", "truth"}};
  write_file_atomically(path, j.dump(2) + "\n");
}

}  // namespace pamctl
