#include <cerrno>
#include <cstring>
#include <fstream>
#include <pamctl/error.hpp>
#include <pamctl/estimators/linear_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/names.hpp>
#include <sstream>

#include "model_file.hpp"
#include "neural_loader.hpp"

namespace pamctl {
namespace {

// Errors raised while building an estimator (constructors know no file name) get the file.
[[noreturn]] void rethrow_with_file(const ModelError& e, const std::string& file) {
  std::string detail = e.what();
  const std::string prefix = (e.file().empty() ? std::string("<model>") : e.file()) +
                             (e.field().empty() ? std::string() : ": field '" + e.field() + "'") +
                             ": ";
  if (detail.compare(0, prefix.size(), prefix) == 0) detail = detail.substr(prefix.size());
  throw ModelError(file, e.field(), detail);
}

std::unique_ptr<Estimator> load_linear(const model_file::Json& doc, const model_file::Reader& r) {
  ModelInfo info = model_file::info_from_json(doc, r);
  if (info.lookback != 1) r.fail("lookback", "a linear model has lookback 1");
  json::check_fixed_keys(r, doc, model_file::linear_architecture());
  const auto tensors = model_file::tensors_from_json(doc, r);
  const auto n_in = static_cast<int>(info.inputs.size());
  const auto n_out = static_cast<int>(info.targets.size());
  const model_file::TensorData* w = nullptr;
  const model_file::TensorData* b = nullptr;
  for (const auto& t : tensors) {
    if (t.name == "linear.weight")
      w = &t;
    else if (t.name == "linear.bias")
      b = &t;
    else
      r.fail("weights", "unexpected tensor '" + t.name + "' in a linear model");
  }
  if (w == nullptr) r.fail("weights.linear.weight", "missing tensor");
  if (b == nullptr) r.fail("weights.linear.bias", "missing tensor");
  if (w->shape != std::vector<int>{n_out, n_in})
    r.fail("weights.linear.weight.shape", "expected [" + std::to_string(n_out) + ", " +
                                              std::to_string(n_in) + "] (targets x inputs)");
  if (b->shape != std::vector<int>{n_out})
    r.fail("weights.linear.bias.shape", "expected [" + std::to_string(n_out) + "] (targets)");
  Eigen::MatrixXd coef(n_out, n_in);
  Eigen::VectorXd bias(n_out);
  for (int t = 0; t < n_out; ++t) {
    for (int k = 0; k < n_in; ++k) coef(t, k) = w->values[static_cast<std::size_t>(t * n_in + k)];
    bias(t) = b->values[static_cast<std::size_t>(t)];
  }
  return std::make_unique<LinearEstimator>(std::move(info), std::move(coef), std::move(bias));
}

}  // namespace

std::unique_ptr<Estimator> parse_estimator(const std::string& text, const std::string& name) {
  const model_file::Reader r(name);
  const model_file::Json doc = model_file::parse_document(text, r);
  const std::string kind = doc.at("kind").get<std::string>();
  try {
    if (kind == "linear") return load_linear(doc, r);
    if (kind == "mlp" || kind == "lstm") return detail::load_neural(doc, r);
    if (kind == "truth") return std::make_unique<TruthEstimator>();
  } catch (const ModelError& e) {
    if (!e.file().empty()) throw;
    rethrow_with_file(e, name);
  }
  r.fail("kind", "expected \"linear\", \"mlp\", \"lstm\" or \"truth\", found \"" + kind + "\"" +
                     did_you_mean(kind, {"linear", "mlp", "lstm", "truth"}, "\""));
}

std::unique_ptr<Estimator> load_estimator(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read model file '" + path + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_estimator(ss.str(), path);
}

}  // namespace pamctl
