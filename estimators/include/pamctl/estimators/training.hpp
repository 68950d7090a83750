#pragma once
/// @file
/// Training an estimator natively (no Python): settings with the paper's preset, and the
/// factory that loads any model file.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/fields.hpp>

namespace pamctl {

/// The estimator kinds that can be trained.
enum class EstimatorKind { kLinear, kMlp, kLstm };

/// "linear", "mlp", "lstm".
const char* to_string(EstimatorKind kind) noexcept;
/// Parses "linear", "mlp" or "lstm"; throws ConfigError("model", ...) otherwise.
[[nodiscard]] EstimatorKind parse_estimator_kind(std::string_view name);

/// Learning-rate schedule over the epochs.
enum class LrSchedule {
  kConstant,  ///< lr throughout (the paper)
  kCosine,    ///< cosine decay from lr to lr_min over the epochs
  kPlateau,   ///< halve lr after 10 epochs without improvement, not below lr_min
};

/// What the training reports after each epoch (neural kinds).
struct EpochProgress {
  int epoch = 0;            ///< 1-based
  int epochs = 0;           ///< planned epochs
  double train_loss = 0.0;  ///< MSE in normalised units
  double val_loss = 0.0;    ///< MSE in normalised units on the validation windows
  double val_rmse = 0.0;    ///< validation RMSE of the first target in its unit (e.g. mm)
  double elapsed_s = 0.0;   ///< since training started
  double lr = 0.0;          ///< learning rate used in this epoch
  bool best = false;        ///< this epoch has the best validation loss so far
};

/// Settings of train_estimator(). Defaults are the paper's (Table 1), see paper().
struct TrainSettings {
  /// Input columns in model order (paper: pressure and fiber sensor).
  std::vector<std::string> inputs = {col::kPressure, col::kFiber};
  /// Target columns (paper: the laser-measured length).
  std::vector<std::string> targets = {col::kLength};
  /// Causal moving-average window [samples] on the inputs (1 = off), >= 1.
  std::size_t filter_window = 3;
  /// Lookback window [samples] of the LSTM (Table 1: 30); linear and MLP use 1. 1..10000.
  std::size_t lookback = 30;
  /// Units per hidden layer (Table 1: three layers of 150). Each 1..4096, 1..16 layers.
  std::vector<int> hidden = {150, 150, 150};
  bool batchnorm = true;   ///< BatchNorm after the last hidden layer (Fig. 7)
  bool prelu = true;       ///< PReLU after the BatchNorm (Fig. 7)
  int epochs = 1000;       ///< Table 1: 1000; >= 1 (>= 0 with init)
  int batch = 256;         ///< Table 1: 256; >= 1
  double lr = 1e-4;        ///< Adam learning rate (Table 1), (0, 1]
  double beta1 = 0.9;      ///< Adam, [0, 1)
  double beta2 = 0.999;    ///< Adam, [0, 1)
  double val_split = 0.1;  ///< Table 1 "data split rate 0.9": shuffled windows held out, [0, 0.5]
  int patience = 0;        ///< stop after this many epochs without improvement (0 = never)
  /// Widening of the plausible input range stored in the model (min and max of the raw
  /// training inputs, each moved out by this fraction of max - min), [0, 100]. Streamed
  /// inputs beyond it are reported as Status::kOutOfRange (docs/model-format.md).
  double range_margin = kDefaultRangeMargin;
  LrSchedule lr_schedule = LrSchedule::kConstant;
  double lr_min = 0.0;     ///< final lr of the cosine schedule, [0, lr]
  std::uint64_t seed = 1;  ///< initialisation, shuffling, split; same seed + threads = same model
  int threads = 2;         ///< worker threads, 1..64
  /// Called after every epoch (from the training thread); may be empty.
  std::function<void(const EpochProgress&)> on_epoch;
  /// When set and it becomes true, training stops after the current batch and the best
  /// weights so far are kept.
  std::atomic<bool>* stop = nullptr;
  /// Fine-tuning (`pamctl train --init`): start from this trained MLP or LSTM instead of from
  /// random weights, e.g. to add closed-loop calibration runs without starting over. The kind
  /// and inputs, targets, filter_window, lookback (LSTM), hidden, batchnorm and prelu must be
  /// the model's (take_architecture_from() copies them; validate() names a mismatch). The
  /// model's normalisation is kept, so the network sees its inputs in the units it learnt; its
  /// plausible input range is widened to also hold the new data (a model without a range stays
  /// without), and the data must come at the model's sample period (within 5%). Adam starts
  /// afresh (model files hold no optimiser state) and the start counts as epoch 0: the result
  /// is never worse on the validation windows than the model it started from, and epochs may
  /// be 0 (the model unchanged, with its validation RMSE on the data). Linear models are
  /// refused: a least-squares fit has no starting point, refit it instead. Null: random start.
  std::shared_ptr<const ModelEstimator> init;

  /// The settings' fields, their ranges and help (validate(), Python bindings). The run-time
  /// hooks on_epoch, stop and init are not settings and are not listed; validate() checks the
  /// column lists, the hidden layers and what an init model fixes itself.
  [[nodiscard]] static auto fields() {
    using S = TrainSettings;
    const auto beta = [](const char* name, double S::*member) {
      return field(name, member, "", "Adam").min(0.0).below(1.0);
    };
    return field_list<S>(
        "TrainSettings", RangeNotation::kInterval,
        field("inputs", &S::inputs, "", "input columns in model order"),
        field("targets", &S::targets, "", "target columns"),
        field("filter_window", &S::filter_window, "samples",
              "causal moving-average window on the inputs (1: off)")
            .min(1.0)
            .max(10000.0),
        field("lookback", &S::lookback, "samples", "lookback window of the LSTM")
            .min(1.0)
            .max(10000.0),
        field("hidden", &S::hidden, "", "units per hidden layer (1..4096 each, 1..16 layers)"),
        field("batchnorm", &S::batchnorm, "", "BatchNorm after the last hidden layer"),
        field("prelu", &S::prelu, "", "PReLU after the BatchNorm"),
        // Fine-tuning may run 0 epochs: the init model, scored on the new data.
        field("epochs", &S::epochs, "", "passes over the training windows")
            .min([](const S& s) { return s.init ? 0.0 : 1.0; }, nullptr)
            .max(1e6),
        field("batch", &S::batch, "", "windows per Adam step").min(2).max(1e6),
        field("lr", &S::lr, "", "Adam learning rate").above(0.0).max(1.0), beta("beta1", &S::beta1),
        beta("beta2", &S::beta2),
        field("val_split", &S::val_split, "", "share of the windows held out for validation")
            .min(0.0)
            .max(0.5),
        field("patience", &S::patience, "", "epochs without improvement before stopping (0: off)")
            .min(0),
        field("range_margin", &S::range_margin, "",
              "widening of the stored plausible input range (fraction of the span)")
            .min(0.0)
            .max(100.0),
        field("lr_schedule", &S::lr_schedule, "", "learning-rate schedule over the epochs"),
        field("lr_min", &S::lr_min, "", "final lr of the cosine schedule")
            .min(0.0)
            .max([](const S& s) { return s.lr; }, "lr"),
        field("seed", &S::seed, "", "initialisation, shuffling, split"),
        field("threads", &S::threads, "", "worker threads").min(1).max(64));
  }

  /// Copies what fine-tuning keeps from `model` (inputs, targets, filter_window, and for an
  /// MLP or LSTM lookback, hidden, batchnorm, prelu) into these settings.
  void take_architecture_from(const ModelEstimator& model);

  /// Table 1 of the paper: 3 x 150 units, 1000 epochs, batch 256, lr 1e-4, split 0.9,
  /// lookback 30, Adam, MSE.
  static TrainSettings paper();
  /// Minutes on two cores: 2 x 64 units, no input filter, 100 epochs, batch 64, lr 2e-3 with
  /// cosine decay to 1e-4, patience 30. LSTM on the simulator's train set: about 110 s of CPU,
  /// 1.5% of paper()'s, and 4x lower RMSE than paper() after 60 epochs (docs/estimators.md).
  static TrainSettings fast();
  /// Throws ConfigError naming the field ("TrainSettings.lr") and its allowed range.
  void validate() const;
};

/// What train_estimator() reports besides the model. Its field list also gives the model
/// file's training record (`"training": {"rows": "4800", ...}`, docs/model-format.md): the
/// fields with a key there, then the training options' (nn::TrainOptions).
struct TrainSummary {
  EstimatorKind kind = EstimatorKind::kLinear;  ///< the kind trained
  std::size_t rows = 0;                         ///< rows of the training data
  std::size_t windows = 0;                      ///< training + validation windows
  std::size_t runs = 0;                         ///< runs of the training data
  int epochs_run = 0;                           ///< 0 for linear
  int best_epoch = 0;                           ///< epoch whose weights were kept (0 for linear)
  double best_val_loss = 0.0;                   ///< normalised MSE
  double best_val_rmse = 0.0;                   ///< first target, its unit
  bool stopped_early = false;                   ///< patience ran out
  bool interrupted = false;                     ///< `stop` was raised
  double elapsed_s = 0.0;
  /// Where training started: "init model (fine-tuned)" after fine-tuning, else empty.
  std::string start;
  /// Fine-tuning: validation RMSE of the init model before the first epoch (first target, its
  /// unit); NaN otherwise.
  double init_val_rmse = std::numeric_limits<double>::quiet_NaN();
  /// Linear: how it was fitted; empty otherwise.
  std::string method;
  /// Linear: the fit's RMSE on its own rows (first target, its unit; a linear fit has no
  /// validation split); NaN otherwise.
  double fit_rmse = std::numeric_limits<double>::quiet_NaN();

  /// The fields and their keys in the model file's training record (written by the trainer,
  /// never read back: on loading the record is text, ModelInfo::training). "_<unit>" stands
  /// for the first target's unit (best_val_rmse_mm). Figures, not settings: not validated.
  [[nodiscard]] static auto fields() {
    using S = TrainSummary;
    const auto neural = [](const S& s) { return s.kind != EstimatorKind::kLinear; };
    return field_list<S>(
        "TrainSummary", RangeNotation::kInterval, field("kind", &S::kind, "", "the kind trained"),
        field("rows", &S::rows, "", "rows of the training data").any_value().json("training.rows"),
        field("windows", &S::windows, "", "training + validation windows")
            .any_value()
            .json("training.windows")
            .json_if(neural),
        field("runs", &S::runs, "", "runs of the training data").any_value().json("training.runs"),
        field("epochs_run", &S::epochs_run, "", "epochs run")
            .any_value()
            .json("training.epochs_run")
            .json_if(neural),
        field("best_epoch", &S::best_epoch, "", "epoch whose weights were kept (0: the start)")
            .any_value()
            .json("training.best_epoch")
            .json_if(neural),
        field("best_val_loss", &S::best_val_loss, "", "its validation loss (normalised MSE)")
            .any_value()
            .json("training.best_val_loss")
            .json_if(neural),
        field("best_val_rmse", &S::best_val_rmse, "", "its validation RMSE (first target)")
            .any_value()
            .json("training.best_val_rmse_<unit>", JsonUse::kWriteOnly)
            .json_if(neural),
        field("stopped_early", &S::stopped_early, "", "patience ran out"),
        field("interrupted", &S::interrupted, "", "stopped by the stop flag (Ctrl-C)")
            .json("training.interrupted")
            .json_if(neural),
        field("elapsed_s", &S::elapsed_s, "s", "wall time").any_value(),
        field("start", &S::start, "", "where training started (fine-tuning)")
            .json("training.start", JsonUse::kWriteOnly),
        field("init_val_rmse", &S::init_val_rmse, "", "fine-tuning: the init model's RMSE")
            .any_value()
            .json("training.init_val_rmse_<unit>", JsonUse::kWriteOnly),
        field("method", &S::method, "", "linear: how it was fitted")
            .json("training.method", JsonUse::kWriteOnly),
        field("fit_rmse", &S::fit_rmse, "", "linear: RMSE on its own rows")
            .any_value()
            .json("training.fit_rmse_<unit>", JsonUse::kWriteOnly));
  }
};

/// Trainable values of the model train_estimator(kind, ..., settings) would fit: weights and
/// biases of the network (BatchNorm running statistics excluded), or the coefficients and
/// intercepts of a linear model ((inputs + 1) x targets).
std::size_t trainable_parameters(EstimatorKind kind, const TrainSettings& settings);

/// The per-epoch training log, CSV with the header
/// `epoch,train_loss,val_loss,val_rmse_<unit>,lr,elapsed_s,best` (`val_rmse` when the target
/// has no unit; `best` is 0 or 1), the file `python3 -m pamctl.plot training` reads. Used by
/// `pamctl train --log` and by the Python TrainSummary.write_log().
class TrainingLog {
 public:
  /// `target`: the first target column, which names the RMSE column (length_mm -> val_rmse_mm).
  /// `metadata`: `# key=value` lines before the header (`pamctl train --log` puts its
  /// provenance there: docs/rig-log.md); keys one word without '=', values without line
  /// breaks (ConfigError otherwise).
  explicit TrainingLog(const std::string& target,
                       const std::vector<std::pair<std::string, std::string>>& metadata = {});
  /// The header line of a log for `target` (with its newline).
  static std::string header(const std::string& target);
  /// One data line (with its newline): loss values to 9 significant digits.
  static std::string row(const EpochProgress& epoch);
  /// Adds one epoch to the text.
  void append(const EpochProgress& epoch);
  /// The whole CSV so far (metadata and header first).
  const std::string& text() const noexcept { return text_; }
  /// Writes the CSV so far to `path` atomically (pamctl::write_output), so that the
  /// file on disk is always complete, also when the process is stopped between two calls.
  /// Throws IoError if it cannot be written.
  void write(const std::string& path) const;

 private:
  std::string text_;
};

/// Trains an estimator of `kind` on `train_data` (every run; windows never cross runs).
/// Rows with a non-finite target are not used as window ends. Throws ConfigError for bad
/// settings and DataError for a missing column or too little data.
std::unique_ptr<ModelEstimator> train_estimator(EstimatorKind kind, const Dataset& train_data,
                                                const TrainSettings& settings,
                                                TrainSummary* summary = nullptr);

/// Reads one or more rig logs for training or scoring: each must have `time_s` and the
/// `columns` (finite in every row); `pattern`, `run` and `load_n` are kept when present, other
/// columns are dropped. Run ids are renumbered so that runs of different files never merge.
/// Throws DataError naming the file, line and column.
/// `rows_per_file`, when given, receives the rows read from each path, in order.
/// When `columns` has command_kpa, each file's commands are brought to the rig-log convention
/// first (align_commands(): its command_timing, plus `command_shift_rows` for logs whose
/// metadata cannot say; <pamctl/command_timing.hpp>), so a model with a command input sees
/// what Plant::step() gives it in the loop.
[[nodiscard]] Dataset read_rig_logs(const std::vector<std::string>& paths,
                                    const std::vector<std::string>& columns,
                                    std::vector<std::size_t>* rows_per_file = nullptr,
                                    int command_shift_rows = 0);

/// Loads any model file (linear, mlp, lstm, truth). Throws ModelError naming the file and the
/// field for a wrong format or version, a missing field, a wrong shape, a non-finite value or
/// a truncated file; nothing is returned half-loaded. IoError if it cannot be read.
[[nodiscard]] std::unique_ptr<Estimator> load_estimator(const std::string& path);

/// Parses model-file text already in memory (`name` is used in messages in place of a path).
[[nodiscard]] std::unique_ptr<Estimator> parse_estimator(const std::string& text,
                                                         const std::string& name);

}  // namespace pamctl
