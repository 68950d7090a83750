#pragma once
/// @file
/// The MLP and LSTM estimators of the paper (Section 2.5, Figure 7; MLP: Section 3.1): the
/// stored preprocessing of ModelEstimator in front of an nn::Network.

#include <memory>
#include <string>

#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/nn.hpp>

namespace pamctl {

/// An MLP (kind "mlp", lookback 1) or LSTM (kind "lstm") estimator. The estimate for a row is
/// the network's output for the window of `lookback` filtered, normalised rows ending at it
/// (zero initial state per window), mapped back to target units. update() is real-time safe:
/// the workspace is allocated by the constructor.
class NeuralEstimator final : public ModelEstimator {
 public:
  /// `info` and `network` must agree (inputs, targets, lookback, kind vs architecture);
  /// throws ModelError otherwise.
  NeuralEstimator(ModelInfo info, nn::Network network);

  /// The network (spec and parameters).
  const nn::Network& network() const noexcept { return net_; }
  void save(const std::string& path) const override;

 protected:
  void infer(const float* window, float* out) noexcept override;
  void infer_batch(const float* windows, std::size_t count, float* out, int threads) const override;

 private:
  nn::Network net_;
  std::unique_ptr<nn::Network::Workspace> ws_;
};

}  // namespace pamctl
