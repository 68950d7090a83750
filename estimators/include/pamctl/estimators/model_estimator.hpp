#pragma once
/// @file
/// What every trained estimator (linear, MLP, LSTM) shares: named inputs and targets, the
/// stored preprocessing (causal moving average, normalisation, lookback window) and the
/// streaming and offline machinery built on it. A subclass only supplies the model that maps
/// one normalised window to normalised targets.

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <pamctl/estimators/estimator.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/provenance.hpp>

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
  /// Plausible range of each raw input (before filtering), in physical units: the training
  /// data's min and max, each widened by `range_margin` x (max - min). A finite input outside
  /// [input_min, input_max] is reported as Status::kOutOfRange. Both empty: no range known
  /// (model files written before the range existed, or imported without one); no check.
  std::vector<double> input_min;
  std::vector<double> input_max;
  /// The widening used for input_min / input_max, as a fraction of the training span
  /// (provenance only; the bounds are stored already widened).
  double range_margin = 0.0;
};

/// Everything about a trained estimator except its model parameters.
struct ModelInfo {
  std::string kind;             ///< "linear", "mlp", "lstm"
  std::vector<Signal> inputs;   ///< in the order update(const double*, ...) takes them
  std::vector<Signal> targets;  ///< in the order the estimator produces them
  Preprocessing preprocessing;  ///< sizes must match inputs and targets
  std::size_t lookback = 1;     ///< rows per window (1 for a static model)
  /// Sample period of the training data [s] (the median time_s step within its runs): the
  /// clock the lookback window and the moving average are counted in. NaN when unknown (data
  /// without time_s, files written before it existed, imports without it). A stream or a log
  /// with time_s that comes faster is decimated to it (SampleDecimator).
  double sample_period_s = std::numeric_limits<double>::quiet_NaN();
  /// Free-form provenance written to and read from the file's "training" object
  /// (e.g. {"epochs", "120"}); not used for inference.
  std::vector<std::pair<std::string, std::string>> training;
  /// Where the file came from (pamctl version, command line, input files): the file's
  /// optional "provenance" object. Empty (not written) unless set, e.g. by `pamctl train`
  /// through ModelEstimator::set_provenance().
  Provenance provenance;

  /// Throws ModelError(file, field, ...) if sizes disagree or a value is non-finite or
  /// non-positive where it must be positive, or input_min > input_max.
  void validate(const std::string& file = {}) const;
};

/// Default widening of the trained input range, as a fraction of the training data's span on
/// each side (TrainSettings::range_margin). 0.25 leaves a quarter of the span for operation
/// beyond the training protocols (closed loop, other loads) while refusing what no healthy
/// sensor of the rig reads (docs/model-format.md, "input_range").
inline constexpr double kDefaultRangeMargin = 0.25;

/// The plausibility checks a trained estimator applies to every streamed sample before it
/// enters the pipeline (docs/errors.md, "Faults at run time"). Plain settings; validate().
struct SensorCheckSettings {
  /// Report finite inputs outside the model's stored plausible range as kOutOfRange (models
  /// without a stored range are never checked).
  bool check_range = true;
  /// An input whose value has stayed within `frozen_resolution` of the same value for longer
  /// than this [s] is reported as kSensorFrozen until it changes; 0 turns the check off.
  /// [0, 3600]. The default (5 s) is 50 samples at the paper's 10 Hz: the simulated fiber
  /// signal (0.6 mV detector noise on a 0.8 mV ADC step) repeats a value at most 11 samples
  /// (1.1 s) in the 10 Hz training set and 17 ms at 1 kHz (docs/errors.md).
  double frozen_after_s = 5.0;
  /// Largest change that still counts as "the same value" [input units], >= 0 (0: only an
  /// exact repeat, what a stalled acquisition produces).
  double frozen_resolution = 0.0;
  /// Inputs the frozen check watches (model input names). Default: the fiber signal only.
  /// The pressure is left out on purpose: a vented muscle reads exactly 0 kPa (or the sensor's
  /// clamp) for as long as it rests, which is healthy, and would trip the check.
  /// Names the model lacks are ignored for the default list and refused otherwise.
  std::vector<std::string> frozen_inputs = {"fiber"};
  /// Sample period assumed for the frozen check when a sample carries no finite time_s
  /// (update(const double*, ...) has none) [s], (0, 60]. Default: the paper's 10 Hz.
  double fallback_dt_s = 0.1;

  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = SensorCheckSettings;
    return field_list<S>(
        "SensorCheckSettings", RangeNotation::kInterval,
        field("check_range", &S::check_range, "",
              "report inputs outside the model's plausible range as OUT_OF_RANGE"),
        field("frozen_after_s", &S::frozen_after_s, "s",
              "an input unchanged for longer is SENSOR_FROZEN (0: off)")
            .min(0.0)
            .max(3600.0),
        field("frozen_resolution", &S::frozen_resolution, "",
              "largest change that counts as the same value [input units]")
            .min(0.0),
        field("frozen_inputs", &S::frozen_inputs, "", "inputs the frozen check watches"),
        field("fallback_dt_s", &S::fallback_dt_s, "s",
              "sample period assumed when a sample has no time")
            .above(0.0)
            .max(60.0));
  }
  /// Throws ConfigError naming the field ("SensorCheckSettings.frozen_after_s") and range.
  void validate() const;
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
  [[nodiscard]] bool push(const double* inputs) noexcept;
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

/// Which samples of a stream enter a model's pipeline, so that a model trained at one rate
/// sees its own rate from a faster one (a 10 Hz model in a 100 Hz loop still looks 3 s back
/// over its 30 rows). Every sample enters without a period or without a finite time; else a
/// sample enters once the time since the last one that entered, plus half the spacing of the
/// last two samples, reaches the period (the sample nearest each period; at the training rate,
/// every sample). A time that goes back (a new run) starts over. Streaming and offline
/// prediction apply the same rule, so they stay equal. Real-time safe.
class SampleDecimator {
 public:
  explicit SampleDecimator(double period_s = std::numeric_limits<double>::quiet_NaN()) noexcept
      : period_s_(period_s) {}
  /// Forgets the samples seen (a new run).
  void reset() noexcept;
  /// Sees the time of the next sample (every sample, valid or not, in order).
  void observe(double time_s) noexcept;
  /// Whether a sample at `time_s` (the one just observed) is due to enter.
  bool due(double time_s) const noexcept;
  /// Records that the sample at `time_s` entered.
  void entered(double time_s) noexcept { last_s_ = time_s; }

 private:
  double period_s_;
  double last_s_ = std::numeric_limits<double>::quiet_NaN();  // last sample that entered
  double prev_s_ = std::numeric_limits<double>::quiet_NaN();  // sample before the current
  double spacing_s_ = 0.0;                                    // current minus previous
};

/// Base of the trained estimators. Streaming: update() checks the sample, pushes it through the
/// InputPipeline and runs the model on the window; the status is kWarmingUp until the window
/// holds real samples only. A rejected sample does not enter the window and returns the last
/// valid estimate (or the training mean before the first one) with, in this order of
/// precedence: kInvalidInput for a non-finite input, kOutOfRange for a finite input outside
/// the stored plausible range, kSensorFrozen for a watched input that has not changed for
/// longer than SensorCheckSettings::frozen_after_s. kNotConfigured for the Sample overload when
/// an input is not a Sample field. Offline: predict() runs every run through its own pipeline
/// and the model in batches, so it equals streaming row by row with the sensor checks off
/// (non-finite rows hold the estimate as in streaming). The range and frozen checks are
/// real-time safety policies and streaming only: offline, on recordings from another rig or
/// other loads, predict() gives what the model says (extrapolating) and rows_out_of_range()
/// counts the rows a stream would have refused.
class ModelEstimator : public Estimator {
 public:
  [[nodiscard]] Estimate update(const Sample& sample) noexcept override;
  [[nodiscard]] Estimate update(const double* inputs, std::size_t n,
                                double* outputs) noexcept override;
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
  /// Replaces the plausibility checks (validated; throws ConfigError, e.g. for a frozen input
  /// the model does not have) and forgets the frozen-check history. Not real-time safe.
  void set_sensor_checks(const SensorCheckSettings& settings);
  /// Rows of `data` whose inputs are finite but outside the stored plausible range (0 without
  /// a range or with check_range off): the rows predict() holds over besides non-finite ones.
  /// Throws DataError if an input column is missing.
  std::size_t rows_out_of_range(const Dataset& data) const;
  /// The plausibility checks in use.
  const SensorCheckSettings& sensor_checks() const noexcept { return checks_; }
  /// Replaces the provenance save() writes (the file's "provenance" object; an empty one is
  /// left out). Not real-time safe.
  void set_provenance(Provenance provenance) { info_.provenance = std::move(provenance); }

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

  [[nodiscard]] Estimate update_at(const double* inputs, std::size_t n, double* outputs,
                                   double time_s) noexcept;
  bool in_range(const double* inputs) const noexcept;
  // Frozen check: per input, whether it is watched, the value its current constant stretch
  // started with and when; the check's clock (sample time or counted fallback periods).
  SensorCheckSettings checks_;
  SampleDecimator decimator_;
  Status last_status_ = Status::kWarmingUp;  // of the last sample that entered the pipeline
  bool range_on_ = false;
  std::vector<char> frozen_watch_;
  std::vector<double> frozen_value_;
  std::vector<double> frozen_since_s_;
  bool frozen_started_ = false;
  double clock_s_ = 0.0;
};

}  // namespace pamctl
