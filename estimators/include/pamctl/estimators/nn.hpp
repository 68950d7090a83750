#pragma once
/// @file
/// The neural-network engine behind the MLP and LSTM estimators: network description,
/// PyTorch-compatible parameters, real-time inference, backpropagation through time and Adam
/// training. Float32, Eigen; this header needs only the standard library.
///
/// Architecture (paper Section 2.5, Figure 7):
///   - LSTM: input -> stacked LSTM layers, all returning sequences -> at the LAST step of the
///     window: BatchNorm1d -> PReLU -> dense output.
///   - MLP (paper Section 3.1): input -> dense tanh layers -> BatchNorm1d -> PReLU -> dense.
/// BatchNorm, PReLU and the dense output act on each step independently, so evaluating them only
/// at the last step gives exactly the last row of Keras' "return sequences, then take the last
/// step" output (and of PyTorch's `head(lstm(x)[0][:, -1])`). Training computes the loss on that
/// last step only, as the paper's models do.
///
/// LSTM step (PyTorch convention, gate order i, f, g, o):
///   z = W_ih x_t + W_hh h_{t-1} + b,   i = s(z_i), f = s(z_f), g = tanh(z_g), o = s(z_o),
///   c_t = f * c_{t-1} + i * g,   h_t = o * tanh(c_t),   h_{-1} = c_{-1} = 0,
/// where s is the logistic sigmoid or, for old Keras models, hard_sigmoid(x) = clip(0.2 x + 0.5,
/// 0, 1). Every window starts from a zero state.
///
/// Parameter and buffer names (row-major values, shapes in brackets; H_l units of layer l, D_l its
/// input width, H the last layer's units, O the outputs):
///   - "lstm.<l>.weight_ih" [4 H_l x D_l], "lstm.<l>.weight_hh" [4 H_l x H_l] (rows: i, f, g, o
///     blocks of H_l), "lstm.<l>.bias" [4 H_l] (PyTorch's bias_ih + bias_hh, Keras' bias);
///   - MLP: "dense.<l>.weight" [H_l x D_l], "dense.<l>.bias" [H_l];
///   - if batchnorm: "bn.weight" [H], "bn.bias" [H], buffers "bn.running_mean" [H] and
///     "bn.running_var" [H] (unbiased running variance, PyTorch convention; eps 1e-5);
///   - if prelu: "prelu.alpha" [H] (one slope per unit);
///   - "out.weight" [O x H], "out.bias" [O].
/// parameters() lists them in this order; the buffers are not trained.

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <pamctl/fields.hpp>

namespace pamctl::nn {

/// The network family.
enum class Arch { kMlp, kLstm };

/// The BatchNorm epsilon the engine computes with: PyTorch's BatchNorm1d default. Importers fold
/// another (Keras' 1e-3) into the running variance (docs/model-format.md).
inline constexpr double kBatchNormEps = 1e-5;

/// Sizes and options of a network. Plain settings struct; validate() before use. Its field list
/// also gives the model file's "architecture" block (docs/model-format.md): the keys of the
/// fields that have one; the family, sizes and lookback are the file's kind, inputs, targets and
/// lookback.
struct NetworkSpec {
  Arch arch = Arch::kLstm;  ///< LSTM (windowed) or MLP (one row)
  int inputs = 2;           ///< input features per step (paper: pressure, fiber signal), >= 1
  int outputs = 1;          ///< outputs (paper: length), >= 1
  /// LSTM: units of each stacked LSTM layer, all returning sequences (paper: LSTM(1) + LSTM(2)
  /// = 3 layers of 150). MLP: units of each dense tanh layer (paper: 3 x 150). 1..8 layers,
  /// 1..4096 units each.
  std::vector<int> hidden = {150, 150, 150};
  int lookback = 30;      ///< steps per window (paper: 30), 1..10000; MLP: must be 1
  bool batchnorm = true;  ///< BatchNorm1d over the features of the last step
  /// The BatchNorm epsilon: the engine's kBatchNormEps is the only one allowed (a file's other
  /// value is a converter's bug).
  double batchnorm_eps = kBatchNormEps;
  bool prelu = true;  ///< PReLU with one learnable slope per unit
  /// Gate activation of the LSTM: "sigmoid" (PyTorch, Keras >= 2.? default) or "hard_sigmoid"
  /// (clip(0.2 x + 0.5, 0, 1); Keras before TF 2.0).
  std::string recurrent_activation = "sigmoid";

  /// The fields, their ranges and their keys in a model file (validate(), the model file's
  /// architecture block). validate() checks hidden and recurrent_activation itself.
  [[nodiscard]] static auto fields() {
    using S = NetworkSpec;
    const auto size = [](const char* name, int S::*member, const char* help) {
      return field(name, member, "", help).min(1).max(4096);
    };
    return field_list<S>(
        "NetworkSpec", RangeNotation::kInterval,
        field("arch", &S::arch, "", "LSTM or MLP (the model file's kind)"),
        size("inputs", &S::inputs, "input features per step"),
        size("outputs", &S::outputs, "outputs"),
        field("hidden", &S::hidden, "", "units of each layer (1..8 layers of 1..4096)")
            .json("architecture.hidden"),
        field("lookback", &S::lookback, "", "steps per window (MLP: 1)").min(1).max(10000),
        field("batchnorm", &S::batchnorm, "", "BatchNorm1d over the last step")
            .json("architecture.batchnorm"),
        field("batchnorm_eps", &S::batchnorm_eps, "", "BatchNorm epsilon")
            .check([](const S& s) { return std::abs(s.batchnorm_eps - kBatchNormEps) <= 1e-12; },
                   "1e-05 (fold other epsilons into bn.running_var)")
            .json("architecture.batchnorm_eps")
            .json_if([](const S& s) { return s.batchnorm; }),
        field("prelu", &S::prelu, "", "PReLU, one slope per unit").json("architecture.prelu"),
        field("recurrent_activation", &S::recurrent_activation, "",
              "LSTM gate activation: sigmoid or hard_sigmoid")
            .json("architecture.recurrent_activation")
            .json_if([](const S& s) { return s.arch == Arch::kLstm; }));
  }
  /// Throws pamctl::ConfigError naming the field ("NetworkSpec.hidden", ...) and the allowed
  /// range.
  void validate() const;
  /// Paper Figure 7 / Table 1: 3 LSTM layers of 150 units, lookback 30, BN, PReLU.
  static NetworkSpec paper_lstm(int inputs = 2, int outputs = 1);
  /// Paper Section 3.1: 3 dense tanh layers of 150 units, no lookback (1), BN, PReLU.
  static NetworkSpec paper_mlp(int inputs = 2, int outputs = 1);
};

/// A named array of values, row-major, e.g. a weight matrix [rows, cols].
struct Tensor {
  std::string name;           ///< e.g. "lstm.0.weight_ih"
  std::vector<int> shape;     ///< e.g. {600, 2}
  std::vector<float> values;  ///< product(shape) values, row-major
};

/// A network: its spec, parameters and buffers. Copyable; inference is const and thread-safe
/// given one Workspace per thread.
class Network {
 public:
  /// Scratch memory for one forward pass. Make it with make_workspace() of the network (or of a
  /// network with the same spec) once per thread or stream and reuse it; treat it as opaque.
  struct Workspace {
    std::vector<float> scratch;  ///< all buffers of a forward pass, sized by make_workspace()
  };

  /// A network with PyTorch's default initialisation drawn from `seed`: LSTM weights and both
  /// biases U(-1/sqrt(H), 1/sqrt(H)) (the fused bias is their sum), dense layers
  /// U(-1/sqrt(fan_in), 1/sqrt(fan_in)), BN weight 1, bias 0, running mean 0, var 1, PReLU 0.25.
  /// Throws ConfigError if the spec is invalid.
  Network(const NetworkSpec& spec, std::uint64_t seed);
  Network(const Network& other);
  Network& operator=(const Network& other);
  Network(Network&& other) noexcept;
  Network& operator=(Network&& other) noexcept;
  ~Network();

  /// The spec the network was built with.
  const NetworkSpec& spec() const noexcept;

  /// All parameters and buffers with the names documented in this file's header, in order.
  std::vector<Tensor> parameters() const;
  /// Replaces every parameter and buffer. Every documented name must be present exactly once with
  /// its exact shape and finite values; unknown names are errors too. Throws pamctl::ModelError
  /// (field = tensor name) otherwise, leaving the network unchanged.
  void set_parameters(const std::vector<Tensor>& tensors);
  /// Number of trainable values (buffers excluded).
  std::size_t parameter_count() const noexcept;

  /// Scratch memory sized for this network's spec.
  std::unique_ptr<Workspace> make_workspace() const;

  /// Runs one window `window` [lookback x inputs] row-major (oldest step first, already
  /// normalised) and writes `out` [outputs]. BatchNorm uses its running statistics.
  /// Real-time safe: noexcept, no allocation, no I/O. `ws` must come from make_workspace() of a
  /// network with the same spec (otherwise `out` is set to NaN).
  void infer(const float* window, float* out, Workspace& ws) const noexcept;

  /// Runs `count` windows stored back to back (count x lookback x inputs) into `out`
  /// (count x outputs), using up to `threads` threads. Same results as infer() per window.
  void infer_batch(const float* windows, std::size_t count, float* out, int threads = 1) const;

  /// Internal: weights in their compute layouts (estimators/src/nn). Not part of the API.
  struct Impl;

 private:
  friend struct NetworkAccess;  // the training code in estimators/src/nn
  std::unique_ptr<Impl> impl_;
};

/// Progress after one epoch.
struct EpochReport {
  int epoch = 0;            ///< 1-based
  double train_loss = 0.0;  ///< mean training MSE over the epoch's batches (normalised units)
  double val_loss = 0.0;    ///< validation MSE with BN in inference mode (NaN without validation)
  double elapsed_s = 0.0;   ///< wall time since train() started [s]
  double lr = 0.0;          ///< learning rate used in this epoch
  bool best = false;        ///< this epoch's weights are the best so far (and are kept)
};

/// Training settings. Plain struct; validate() before use.
struct TrainOptions {
  int epochs = 1000;  ///< passes over the training windows, >= 1 (>= 0 with keep_initial)
  int batch = 256;    ///< windows per Adam step, >= 2 (BatchNorm needs two)
  double lr = 1e-4;   ///< Adam learning rate (initial), > 0
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;  ///< Adam constants (PyTorch's formula)
  /// Fraction of the windows held out for validation, chosen by a seeded shuffle, in [0, 0.9].
  /// 0: no validation; the best epoch is then the one with the lowest training loss.
  double val_split = 0.1;
  int patience = 0;  ///< stop after this many epochs without a better val loss; 0 = off
  /// "constant": lr throughout. "cosine": lr_min + (lr - lr_min) (1 + cos(pi e / epochs)) / 2 at
  /// 0-based epoch e. "plateau": multiply by plateau_factor after plateau_patience epochs
  /// without improvement, not below lr_min.
  std::string lr_schedule = "constant";
  double lr_min = 0.0;          ///< floor of "cosine" and "plateau", in [0, lr]
  int plateau_patience = 10;    ///< "plateau": epochs without improvement before a cut, >= 1
  double plateau_factor = 0.5;  ///< "plateau": lr multiplier at a cut, in (0, 1)
  std::uint64_t seed = 1;       ///< split, shuffles; same seed + threads -> same result
  int threads = 2;              ///< worker threads splitting each batch, 1..64
  std::function<void(const EpochReport&)> on_epoch;  ///< called after each epoch (may be empty)
  /// Polled after every batch: when it becomes true, training stops and the best weights so far
  /// are kept (Ctrl-C handling).
  const std::atomic<bool>* stop = nullptr;
  /// Fine-tuning: the weights `net` starts with count as epoch 0 of the best-weight keeping, so
  /// training never returns weights worse on validation than those it started from (an epoch
  /// replaces them only with a lower validation loss); epochs may be 0 (the start is returned
  /// unchanged, with its validation loss). Off: the best completed epoch is kept.
  bool keep_initial = false;

  /// The options' fields and ranges (validate(); the fields TrainSettings shares by name are
  /// copied from it) and the keys of those a model file's training record holds (after
  /// TrainSummary's). on_epoch and stop are hooks, not listed; validate() checks lr_schedule.
  [[nodiscard]] static auto fields() {
    using S = TrainOptions;
    const auto fraction = [](const char* name, double S::*member, const char* help) {
      return field(name, member, "", help).above(0.0).below(1.0);
    };
    return field_list<S>(
        "TrainOptions", RangeNotation::kInterval,
        field("epochs", &S::epochs, "", "passes over the training windows")
            .min([](const S& s) { return s.keep_initial ? 0.0 : 1.0; }, nullptr)
            .max(1e6)
            .json("training.epochs"),
        field("batch", &S::batch, "", "windows per Adam step (BatchNorm needs 2)")
            .min(2)
            .max(1e6)
            .json("training.batch"),
        field("lr", &S::lr, "", "Adam learning rate (initial)")
            .above(0.0)
            .max(10.0)
            .json("training.lr"),
        field("beta1", &S::beta1, "", "Adam").min(0.0).below(1.0),
        field("beta2", &S::beta2, "", "Adam").min(0.0).below(1.0), fraction("eps", &S::eps, "Adam"),
        field("val_split", &S::val_split, "", "share of the windows held out for validation")
            .min(0.0)
            .max(0.9)
            .json("training.val_split"),
        field("patience", &S::patience, "", "epochs without improvement before stopping").min(0),
        field("lr_schedule", &S::lr_schedule, "", "constant, cosine or plateau")
            .json("training.lr_schedule"),
        field("lr_min", &S::lr_min, "", "floor of cosine and plateau")
            .min(0.0)
            .max([](const S& s) { return s.lr; }, "lr"),
        field("plateau_patience", &S::plateau_patience, "", "epochs before a cut").min(1),
        fraction("plateau_factor", &S::plateau_factor, "lr multiplier at a cut"),
        field("seed", &S::seed, "", "split, shuffles").json("training.seed"),
        field("threads", &S::threads, "", "worker threads").min(1).max(64),
        field("keep_initial", &S::keep_initial, "", "the start counts as epoch 0"));
  }
  /// Throws pamctl::ConfigError naming the field ("TrainOptions.lr", ...) and allowed range.
  void validate() const;
  /// Paper Table 1: Adam lr 1e-4, batch 256, 1000 epochs, split 0.9 (val_split 0.1).
  static TrainOptions paper();
};

/// What train() did.
struct TrainResult {
  std::vector<EpochReport> history;  ///< one entry per completed epoch
  /// 1-based epoch whose weights `net` holds; 0: the initial weights (keep_initial); -1 if none
  int best_epoch = -1;
  /// Validation loss of the weights before the first epoch (NaN without validation).
  double initial_val_loss = std::numeric_limits<double>::quiet_NaN();
  double best_val_loss = 0.0;  ///< its val loss (train loss without validation)
  bool stopped_early = false;  ///< patience ran out
  bool interrupted = false;    ///< `stop` was raised
};

/// Trains `net` with Adam on an MSE loss. `windows`: count x lookback x inputs (row-major,
/// normalised); `targets`: count x outputs (normalised). Keeps the best-on-validation weights in
/// `net` at return. Deterministic for a seed and thread count. Throws ConfigError on bad options,
/// DataError if there are too few windows (fewer than 2 for training) or a non-finite value.
TrainResult train(Network& net, const float* windows, const float* targets, std::size_t count,
                  const TrainOptions& options);

/// MSE loss of `count` windows as one batch with BatchNorm in training mode (batch statistics;
/// running statistics are not changed) and, if `gradients` is not null, d loss / d parameter for
/// every trainable parameter, named as in parameters() (buffers excluded). For tests and golden
/// files. Requires count >= 2 when the network has BatchNorm.
double loss_and_gradients(const Network& net, const float* windows, const float* targets,
                          std::size_t count, std::vector<Tensor>* gradients);

}  // namespace pamctl::nn
