#pragma once
/// @file
/// The multiple linear regression of the paper (Eq. 2), l_est = a s + b p + c, generalised to
/// any inputs and one independent least-squares fit per target.

#include <Eigen/Core>
#include <memory>
#include <string>

#include <pamctl/dataset.hpp>
#include <pamctl/estimators/model_estimator.hpp>

namespace pamctl {

/// y_t = sum_i coefficients(t, i) x_i + intercept(t), with x the filtered inputs in their own
/// units (Eq. 2 for inputs {fiber, pressure_kpa}). Lookback 1. update() is real-time safe.
class LinearEstimator final : public ModelEstimator {
 public:
  /// @param info         names, preprocessing (lookback must be 1)
  /// @param coefficients targets x inputs, in target units per input unit
  /// @param intercept    one per target, in target units
  /// Throws ModelError if sizes disagree or a value is non-finite.
  LinearEstimator(ModelInfo info, Eigen::MatrixXd coefficients, Eigen::VectorXd intercept);

  /// Fits one least-squares problem per target (Eigen column-pivoting QR) on the rows of
  /// `data` whose filtered inputs and target are finite. `info` supplies names and the filter
  /// window; the normalisation is fitted here. Throws DataError for a missing column or too
  /// few usable rows.
  static std::unique_ptr<LinearEstimator> fit(const Dataset& data, ModelInfo info);

  const Eigen::MatrixXd& coefficients() const noexcept { return coef_; }
  const Eigen::VectorXd& intercept() const noexcept { return intercept_; }
  void save(const std::string& path) const override;

 protected:
  void infer(const float* window, float* out) noexcept override;
  void infer_batch(const float* windows, std::size_t count, float* out, int threads) const override;

 private:
  void eval(const float* z, float* out) const noexcept;

  Eigen::MatrixXd coef_;
  Eigen::VectorXd intercept_;
  // The same map in normalised units: out_z = coef_z_ * z + bias_z_.
  Eigen::MatrixXd coef_z_;
  Eigen::VectorXd bias_z_;
};

}  // namespace pamctl
