#include <cmath>

#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/file_io.hpp>

namespace pamctl {

Estimate TruthEstimator::update(const Sample& sample) noexcept {
  if (!std::isfinite(sample.length_mm)) return Estimate{last_mm_, Status::kInvalidInput};
  last_mm_ = sample.length_mm;
  return Estimate{last_mm_, Status::kOk};
}

Estimate TruthEstimator::update(const double* inputs, std::size_t n, double* outputs) noexcept {
  Sample s;
  if (inputs != nullptr && n == 1) s.length_mm = inputs[0];
  const Estimate e = update(s);
  if (outputs != nullptr) outputs[0] = e.length_mm;
  return e;
}

std::vector<double> TruthEstimator::predict(const Dataset& data) const {
  // As update(): a row without a finite length holds the last one of its run.
  std::vector<double> out = data.numeric(col::kLength);
  for (const RunRange& run : data.runs()) {
    double last = kNotMeasured;
    for (std::size_t r = run.begin; r < run.end; ++r) {
      if (std::isfinite(out[r]))
        last = out[r];
      else
        out[r] = last;
    }
  }
  return out;
}

void TruthEstimator::save(const std::string& path) const {
  const nlohmann::ordered_json j = {{"format", "pamctl-model"}, {"version", 1}, {"kind", "truth"}};
  write_output(path, j.dump(2) + "\n");
}

}  // namespace pamctl
