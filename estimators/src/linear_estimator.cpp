// GCC 12's AVX-512 intrinsics headers trip -Wmaybe-uninitialized inside Eigen's QR (a known
// false positive, GCC bug 105593); it is silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/QR>
#include <cmath>
#include <pamctl/error.hpp>
#include <pamctl/estimators/linear_estimator.hpp>

#include "model_file.hpp"
#include "training_data.hpp"

namespace pamctl {
namespace {

// Parameters are kept at float precision, the precision of the model file, so that a saved
// and reloaded model gives bit-identical estimates.
Eigen::MatrixXd to_float_precision(Eigen::MatrixXd m) { return m.cast<float>().cast<double>(); }

}  // namespace

LinearEstimator::LinearEstimator(ModelInfo info, Eigen::MatrixXd coefficients,
                                 Eigen::VectorXd intercept)
    : ModelEstimator(std::move(info)),
      coef_(to_float_precision(std::move(coefficients))),
      intercept_(to_float_precision(std::move(intercept))) {
  const ModelInfo& i = this->info();
  const auto n_in = static_cast<Eigen::Index>(i.inputs.size());
  const auto n_out = static_cast<Eigen::Index>(i.targets.size());
  if (i.lookback != 1) throw ModelError("", "lookback", "a linear model has lookback 1");
  if (coef_.rows() != n_out || coef_.cols() != n_in)
    throw ModelError("", "weights.linear.weight",
                     "expected shape [" + std::to_string(n_out) + ", " + std::to_string(n_in) +
                         "] (targets x inputs)");
  if (intercept_.size() != n_out)
    throw ModelError("", "weights.linear.bias", "expected " + std::to_string(n_out) + " values");
  if (!coef_.allFinite() || !intercept_.allFinite())
    throw ModelError("", "weights", "non-finite coefficient");
  const Preprocessing& p = i.preprocessing;
  coef_z_.resize(n_out, n_in);
  bias_z_.resize(n_out);
  for (Eigen::Index t = 0; t < n_out; ++t) {
    const auto ts = static_cast<std::size_t>(t);
    double b = intercept_(t) - p.target_mean[ts];
    for (Eigen::Index k = 0; k < n_in; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      coef_z_(t, k) = coef_(t, k) * p.input_std[ks] / p.target_std[ts];
      b += coef_(t, k) * p.input_mean[ks];
    }
    bias_z_(t) = b / p.target_std[ts];
  }
}

std::unique_ptr<LinearEstimator> LinearEstimator::fit(const Dataset& data, ModelInfo info) {
  std::vector<std::string> in_names, out_names;
  for (const auto& s : info.inputs) in_names.push_back(s.name);
  for (const auto& s : info.targets) out_names.push_back(s.name);
  info.lookback = 1;
  const Eigen::MatrixXd x =
      detail::filtered_inputs(data, in_names, info.preprocessing.filter_window);
  const Eigen::MatrixXd y = detail::columns(data, out_names);
  detail::fit_normalisation(x, info.preprocessing.input_mean, info.preprocessing.input_std);
  detail::fit_normalisation(y, info.preprocessing.target_mean, info.preprocessing.target_std);
  const Eigen::Index n_in = x.cols();
  Eigen::MatrixXd coef(y.cols(), n_in);
  Eigen::VectorXd intercept(y.cols());
  for (Eigen::Index t = 0; t < y.cols(); ++t) {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index r = 0; r < x.rows(); ++r)
      if (x.row(r).allFinite() && std::isfinite(y(r, t))) rows.push_back(r);
    if (rows.size() < static_cast<std::size_t>(n_in + 1))
      throw DataError("", 0, out_names[static_cast<std::size_t>(t)],
                      "too few rows with finite inputs and target to fit a linear model (" +
                          std::to_string(rows.size()) + ", need " + std::to_string(n_in + 1) + ")");
    // Least squares in normalised units (well conditioned), mapped back to physical units.
    const Preprocessing& p = info.preprocessing;
    Eigen::MatrixXd a(static_cast<Eigen::Index>(rows.size()), n_in + 1);
    Eigen::VectorXd b(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const auto kk = static_cast<Eigen::Index>(k);
      for (Eigen::Index j = 0; j < n_in; ++j) {
        const auto js = static_cast<std::size_t>(j);
        a(kk, j) = (x(rows[k], j) - p.input_mean[js]) / p.input_std[js];
      }
      a(kk, n_in) = 1.0;
      b(kk) = y(rows[k], t);
    }
    const Eigen::VectorXd sol = a.colPivHouseholderQr().solve(b);
    double c = sol(n_in);
    for (Eigen::Index j = 0; j < n_in; ++j) {
      const auto js = static_cast<std::size_t>(j);
      coef(t, j) = sol(j) / p.input_std[js];
      c -= coef(t, j) * p.input_mean[js];
    }
    intercept(t) = c;
  }
  info.kind = "linear";
  return std::make_unique<LinearEstimator>(std::move(info), std::move(coef), std::move(intercept));
}

void LinearEstimator::eval(const float* z, float* out) const noexcept {
  for (Eigen::Index t = 0; t < coef_z_.rows(); ++t) {
    double y = bias_z_(t);
    for (Eigen::Index k = 0; k < coef_z_.cols(); ++k)
      y += coef_z_(t, k) * static_cast<double>(z[k]);
    out[t] = static_cast<float>(y);
  }
}

void LinearEstimator::infer(const float* window, float* out) noexcept { eval(window, out); }

void LinearEstimator::infer_batch(const float* windows, std::size_t count, float* out,
                                  int /*threads*/) const {
  const auto n_in = static_cast<std::size_t>(coef_z_.cols());
  const auto n_out = static_cast<std::size_t>(coef_z_.rows());
  for (std::size_t w = 0; w < count; ++w) eval(windows + w * n_in, out + w * n_out);
}

void LinearEstimator::save(const std::string& path) const {
  model_file::Json header = model_file::info_to_json(info());
  json::write_fixed_keys(header, model_file::linear_architecture());
  std::vector<model_file::TensorData> tensors(2);
  tensors[0].name = "linear.weight";
  tensors[0].shape = {static_cast<int>(coef_.rows()), static_cast<int>(coef_.cols())};
  for (Eigen::Index t = 0; t < coef_.rows(); ++t)
    for (Eigen::Index k = 0; k < coef_.cols(); ++k)
      tensors[0].values.push_back(static_cast<float>(coef_(t, k)));
  tensors[1].name = "linear.bias";
  tensors[1].shape = {static_cast<int>(intercept_.size())};
  for (Eigen::Index t = 0; t < intercept_.size(); ++t)
    tensors[1].values.push_back(static_cast<float>(intercept_(t)));
  model_file::write_model(path, header, tensors);
}

}  // namespace pamctl
