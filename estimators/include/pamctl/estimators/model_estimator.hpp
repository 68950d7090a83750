#pragma once
/// @file
/// What every trained estimator (linear, MLP, LSTM) shares: named inputs and targets, the
/// stored preprocessing (causal moving average, normalisation, lookback window) and the
/// streaming and offline machinery built on it. A subclass only supplies the model that maps
/// one normalised window to normalised targets.

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <pamctl/estimators/estimator.hpp>

namespace pamctl {

/// Version of the model-file format written by this build (docs/model-format.md).
inline constexpr int kModelFormatVersion = 1;
/// The `format` field of every model file.
inline constexpr const char* kModelFormatName = "pamctl-model";

/// A named signal: a rig-log column used as a model input or target.
struct Signal {
  std::string name;  ///< rig-log column name, e.g. "pressure_kpa"
  std::string unit;  ///< unit, e.g. "kPa"; empty when the name carries none
};

/// The unit a column name carries by its suffix: "_mm" -> "mm", "_kpa" -> "kPa", "_n" -> "N",
/// "_s" -> "s", "_v" -> "V", "_deg" -> "deg", "_c" -> "degC"; "" otherwise.
std::string unit_from_name(std::string_view name);

/// Signals named `names`, units taken from their suffixes.
std::vector<Signal> signals_from_names(const std::vector<std::string>& names);

/// The column predict writes for a target: "_est" goes before a unit suffix
/// ("length_mm" -> "length_est_mm"), else at the end ("angle" -> "angle_est").
std::string estimate_column_name(std::string_view target);

/// Preprocessing stored in a model file and applied identically in training, streaming and
/// offline prediction.
struct Preprocessing {
  /// Causal moving-average window [samples] applied to each input within a run (1 = off).
  /// Before a run has `filter_window` samples, its first sample stands in for the missing ones.
  std::size_t filter_window = 1;
  /// Normalisation z = (x - mean) / std of the filtered inputs, fitted on the training set.
  std::vector<double> input_mean;
  std::vector<double> input_std;
  /// Normalisation of the targets, fitted on the training set; the model works in z units.
  std::vector<double> target_mean;
  std::vector<double> target_std;
};

/// Everything about a trained estimator except its model parameters.
struct ModelInfo {
  std::string kind;             ///< "linear", "mlp", "lstm"
  std::vector<Signal> inputs;   ///< in the order update(const double*, ...) takes them
  std::vector<Signal> targets;  ///< in the order the estimator produces them
  Preprocessing preprocessing;  ///< sizes must match inputs and targets
  std::size_t lookback = 1;     ///< rows per window (1 for a static model)
  /// Free-form provenance written to and read from the file's "training" object
  /// (e.g. {"epochs", "120"}); not used for inference.
  std::vector<std::pair<std::string, std::string>> training;

  /// Throws ModelError(file, field, ...) if sizes disagree or a value is non-finite or
  /// non-positive where it must be positive.
  void validate(const std::string& file = {}) const;
};

/// Causal moving average + normalisation + lookback window for one run of one model. It is
/// what makes streaming and offline estimates identical: both push samples through it.
/// All memory is allocated by the constructor; reset() and push() are real-time safe.
class InputPipeline {
 public:
  /// Sizes the buffers for `info` (which must be valid).
  explicit InputPipeline(const ModelInfo& info);

  /// Starts a new run.
  void reset() noexcept;
  /// Adds one sample (input values in model order). Returns false and changes nothing if any
  /// value is non-finite. The first sample of a run fills the filter and window.
  bool push(const double* inputs) noexcept;
  /// The current window, lookback x inputs floats, oldest row first, normalised.
  const float* window() const noexcept { return window_.data() + (pos_ + 1) * n_in_; }
  /// Real samples pushed since reset().
  std::size_t samples() const noexcept { return samples_; }
  /// Samples after which the filter and the window hold real data only
  /// (lookback + filter_window - 1).
  std::size_t warm_up() const noexcept { return lookback_ + filter_window_ - 1; }

 private:
  std::size_t n_in_;
  std::size_t lookback_;
  std::size_t filter_window_;
  std::vector<double> mean_;
  std::vector<double> inv_std_;
  std::vector<double> filter_;  // filter_window x inputs ring of raw samples
  std::size_t filter_pos_ = 0;
  std::vector<float> window_;  // 2 x lookback rows: each row written twice, window contiguous
  std::size_t pos_ = 0;
  std::size_t samples_ = 0;
};

/// Base of the trained estimators. Streaming: update() pushes a sample through the
/// InputPipeline and runs the model on the window; the status is kWarmingUp until the window
/// holds real samples only, kInvalidInput (with the last valid estimate, or the training mean
/// before the first one) for a non-finite input, kNotConfigured for the Sample overload when
/// an input is not a Sample field. Offline: predict() runs every run through its own pipeline
/// and the model in batches, so it equals streaming row by row.
class ModelEstimator : public Estimator {
 public:
  Estimate update(const Sample& sample) noexcept override;
  Estimate update(const double* inputs, std::size_t n, double* outputs) noexcept override;
  void reset() noexcept override;
  std::string_view kind() const noexcept override { return info_.kind; }
  std::size_t lookback() const noexcept override { return info_.lookback; }
  std::vector<double> predict(const Dataset& data) const override;
  std::vector<std::vector<double>> predict_targets(const Dataset& data) const override;
  std::vector<std::string> input_names() const override;
  std::vector<std::string> target_names() const override;

  /// Names, units, preprocessing and lookback.
  const ModelInfo& info() const noexcept { return info_; }
  /// Threads predict() may use (default 2; 0 = all hardware threads).
  void set_threads(int threads) noexcept { threads_ = threads; }

 protected:
  /// Takes a valid `info` (throws ModelError otherwise) and allocates all streaming state.
  explicit ModelEstimator(ModelInfo info);
  /// Maps one normalised window (lookback x inputs, oldest first) to normalised targets.
  /// Called from update(): must not allocate, throw or print.
  virtual void infer(const float* window, float* out) noexcept = 0;
  /// Maps `count` windows (contiguous) to count x targets normalised outputs.
  virtual void infer_batch(const float* windows, std::size_t count, float* out,
                           int threads) const = 0;

 private:
  ModelInfo info_;
  InputPipeline pipeline_;
  std::vector<double> sample_inputs_;  // scratch for the Sample overload
  std::vector<double Sample::*> sample_fields_;
  bool maps_sample_ = false;
  std::vector<float> out_norm_;
  std::vector<double> last_;
  int threads_ = 2;
};

}  // namespace pamctl
