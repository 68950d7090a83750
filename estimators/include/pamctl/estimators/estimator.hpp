#pragma once
/// @file
/// The one interface behind which every length estimator (linear, MLP, LSTM, truth) sits.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/sample.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

/// The output of one estimator update.
struct Estimate {
  double length_mm = kNotMeasured;  ///< estimated muscle length [mm] (first target)
  Status status = Status::kNotConfigured;
};

/// A length estimator. Streaming use: call update() once per sample at the control rate; the
/// estimator owns its filter state and lookback window. Offline use: predict() on a dataset.
class Estimator {
 public:
  virtual ~Estimator() = default;

  /// Feeds one sample and returns the estimate for it. Real-time safe: never throws, allocates
  /// or prints. A non-finite input returns Status::kInvalidInput with the last valid length and
  /// does not enter the window.
  virtual Estimate update(const Sample& sample) noexcept = 0;
  /// Forgets all history (filters, window); the next update starts a new run.
  virtual void reset() noexcept = 0;
  /// "linear", "mlp", "lstm", "truth", ...
  virtual std::string_view kind() const noexcept = 0;
  /// Samples of history each estimate uses (1 for a static model).
  virtual std::size_t lookback() const noexcept = 0;
  /// Offline estimates for every row of `data`, run by run (nothing crosses runs). Throws
  /// DataError if `data` lacks an input column.
  virtual std::vector<double> predict(const Dataset& data) const = 0;
  /// Writes the model file (docs/model-format.md) atomically. Throws IoError.
  virtual void save(const std::string& path) const = 0;
};

/// Passes the simulator's true length through (for testing loops without a model). Reports
/// kInvalidInput when the sample carries no finite length.
class TruthEstimator final : public Estimator {
 public:
  Estimate update(const Sample& sample) noexcept override;
  void reset() noexcept override { last_mm_ = kNotMeasured; }
  std::string_view kind() const noexcept override { return "truth"; }
  std::size_t lookback() const noexcept override { return 1; }
  std::vector<double> predict(const Dataset& data) const override;
  void save(const std::string& path) const override;

 private:
  double last_mm_ = kNotMeasured;
};

}  // namespace pamctl
