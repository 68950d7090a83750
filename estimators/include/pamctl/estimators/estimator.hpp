#pragma once
/// @file
/// The one interface behind which every length estimator (linear, MLP, LSTM, truth) sits.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/sample.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

/// The output of one estimator update.
struct Estimate {
  double length_mm = kNotMeasured;  ///< estimated muscle length [mm] (first target)
  Status status = Status::kNotConfigured;

  /// The fields (Python bindings): data of one tick, any value.
  [[nodiscard]] static auto fields() {
    using S = Estimate;
    return field_list<S>(
        "Estimate", RangeNotation::kInterval,
        field("length_mm", &S::length_mm, "mm", "estimated muscle length [mm]").any_value(),
        field("status", &S::status, "", "whether the estimate can be used"));
  }
};

/// A length estimator. Streaming use: call update() once per sample at the control rate; the
/// estimator owns its filter state and lookback window. Offline use: predict() on a dataset.
class Estimator {
 public:
  virtual ~Estimator() = default;

  /// Feeds one sample and returns the estimate for it. Real-time safe: never throws, allocates
  /// or prints. A non-finite input returns Status::kInvalidInput with the last valid length and
  /// does not enter the window.
  [[nodiscard]] virtual Estimate update(const Sample& sample) noexcept = 0;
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

  /// Names of the values update(const double*, ...) takes, in order (rig-log column names).
  virtual std::vector<std::string> input_names() const { return {col::kPressure, col::kFiber}; }
  /// Names of the values the estimator produces, in order; the first is Estimate::length_mm.
  virtual std::vector<std::string> target_names() const { return {col::kLength}; }
  /// Feeds the inputs in the order of input_names() (`n` values) and writes one estimate per
  /// target into `outputs` (if not null; target_names().size() values). Returns the status;
  /// Estimate::length_mm carries the first target. Real-time safe like update(const Sample&).
  /// The default maps the paper's inputs (pressure_kpa, fiber) onto a Sample.
  [[nodiscard]] virtual Estimate update(const double* inputs, std::size_t n,
                                        double* outputs) noexcept {
    if (inputs == nullptr || n != 2) return Estimate{kNotMeasured, Status::kInvalidInput};
    Sample s;
    s.pressure_kpa = inputs[0];
    s.fiber = inputs[1];
    const Estimate e = update(s);
    if (outputs != nullptr) outputs[0] = e.length_mm;
    return e;
  }
  /// Offline estimates for every row and target: `result[t][row]` for target t of
  /// target_names(). The default wraps predict().
  virtual std::vector<std::vector<double>> predict_targets(const Dataset& data) const {
    return {predict(data)};
  }
};

/// Passes the simulator's true length through (for testing loops without a model). Reports
/// kInvalidInput when the sample carries no finite length.
class TruthEstimator final : public Estimator {
 public:
  [[nodiscard]] Estimate update(const Sample& sample) noexcept override;
  void reset() noexcept override { last_mm_ = kNotMeasured; }
  std::string_view kind() const noexcept override { return "truth"; }
  std::size_t lookback() const noexcept override { return 1; }
  std::vector<double> predict(const Dataset& data) const override;
  void save(const std::string& path) const override;
  /// The truth estimator's one input is the ground truth itself.
  std::vector<std::string> input_names() const override { return {col::kLength}; }
  /// Feeds {length_mm}; see Estimator::update(const double*, std::size_t, double*).
  [[nodiscard]] Estimate update(const double* inputs, std::size_t n,
                                double* outputs) noexcept override;

 private:
  double last_mm_ = kNotMeasured;
};

}  // namespace pamctl
