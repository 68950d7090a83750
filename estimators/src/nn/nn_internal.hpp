#pragma once
// Internal to the NN engine (not installed): parameter layout, the network's implementation
// struct and the batch kernels (forward and backpropagation through time) templated on the
// scalar so that tests can run them in double precision against finite differences.

// GCC 12 reports a false -Wmaybe-uninitialized inside avx512fintrin.h for Eigen's AVX-512
// packets (a GCC bug, the intrinsic's undefined source operand); it fires at the end of the
// translation unit, so it is silenced for every file that includes the kernels.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <pamctl/estimators/nn.hpp>

namespace pamctl::nn {

/// Flat arrays whose every block starts on a 64-byte boundary: Eigen's vectorised loops then
/// split them the same way on every run, which keeps training bit-reproducible (its scalar
/// and packet paths round differently).
template <typename S>
using AlignedVector = std::vector<S, Eigen::aligned_allocator<S>>;
inline constexpr std::size_t kBlockAlign = 16;  // floats; block offsets are multiples of this

/// One named block of the flat parameter (or buffer) array; values row-major.
struct Block {
  std::string name;
  std::vector<int> shape;
  std::size_t offset = 0;
  std::size_t size = 0;
  int rows() const { return shape[0]; }
  int cols() const { return shape.size() > 1 ? shape[1] : 1; }
};

/// Where every tensor lives in the flat arrays. Trainable parameters come first in
/// Network::parameters() order, then the buffers.
struct Layout {
  std::vector<Block> params;    // trainable
  std::vector<Block> buffers;   // BN running statistics
  std::size_t param_size = 0;   // flat size including alignment padding
  std::size_t buffer_size = 0;  // flat size including alignment padding
  std::size_t param_count = 0;  // trainable values
  // Block indices into params (-1 when absent). MLP layers use w_ih for the dense weight.
  std::vector<int> w_ih, w_hh, bias;
  int bn_w = -1, bn_b = -1, alpha = -1, out_w = -1, out_b = -1;
  // Block indices into buffers.
  int bn_mean = -1, bn_var = -1;
};

Layout make_layout(const NetworkSpec& spec);

inline constexpr double kBnEps = kBatchNormEps;  // PyTorch BatchNorm1d default
inline constexpr double kBnMomentum = 0.1;       // PyTorch convention: new = (1-m) old + m batch

/// Input width of layer l.
inline int layer_input(const NetworkSpec& spec, std::size_t l) {
  return l == 0 ? spec.inputs : spec.hidden[l - 1];
}

/// Weights packed for the inference kernels: rows padded to whole SIMD packets and cut into
/// panels of `panel` packets; inside a panel, column k's rows are contiguous (k-major), so that
/// a kernel streams each panel sequentially.
struct PackedMatrix {
  int rows = 0, cols = 0;  // logical
  int padded_rows = 0;     // rows rounded up to whole packets (zero rows added)
  int panel = 0;           // packets per panel
  std::vector<float, Eigen::aligned_allocator<float>> data;
  /// Packs a row-major [rows x cols] matrix. whole_panels: pad the rows to whole panels (the
  /// GEMM needs that); otherwise the last panel holds the remaining packets.
  void pack(const float* row_major, int rows, int cols, int panel_packets, bool whole_panels);
};

struct Network::Impl {
  NetworkSpec spec;
  Layout layout;
  AlignedVector<float> params;   // flat, layout.params (padding zero)
  AlignedVector<float> buffers;  // flat, layout.buffers
  bool hard_sigmoid = false;

  // Inference caches, rebuilt by refresh() whenever params/buffers change.
  std::vector<Eigen::MatrixXf> w_ih_cm;                // [4H x D] (MLP: [H x D]) column-major
  std::vector<PackedMatrix> w_ih_packed, w_hh_packed;  // LSTM only
  std::vector<std::vector<float, Eigen::aligned_allocator<float>>> bias_padded;  // LSTM
  std::vector<Eigen::VectorXf> bias;
  Eigen::VectorXf bn_scale, bn_shift;  // BN folded: y = scale * h + shift
  Eigen::VectorXf alpha;
  Eigen::MatrixXf out_w;  // [O x H]
  Eigen::VectorXf out_b;
  std::size_t scratch_floats = 0;  // Workspace size

  void refresh();
};

/// Friend of Network: gives the training code the implementation.
struct NetworkAccess {
  static Network::Impl& impl(Network& n) { return *n.impl_; }
  static const Network::Impl& impl(const Network& n) { return *n.impl_; }
};

// ---------------------------------------------------------------------------------------------
// Batch kernels (training, gradients, reference forward). Column-major activations: the column
// of window b at step t is t * n + b.

template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using RowMap = Eigen::Map<const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <typename S>
using RowMapMut = Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <typename S>
using VecMap = Eigen::Map<const Vec<S>>;
template <typename S>
using VecMapMut = Eigen::Map<Vec<S>>;

/// Everything one thread's forward pass keeps for its backward pass.
template <typename S>
struct Tape {
  int n = 0;                   // windows in this sub-batch
  Mat<S> x0;                   // [D0 x T n]
  std::vector<Mat<S>> gates;   // LSTM: activated i, f, g, o [4H x T n]
  std::vector<Mat<S>> cells;   // LSTM: c [H x T n]
  std::vector<Mat<S>> tanh_c;  // LSTM: tanh(c) [H x T n]
  std::vector<Mat<S>> hout;    // layer outputs [H x T n] (MLP: [H x n])
  // Backward scratch.
  Mat<S> dh_a, dh_b;  // gradient w.r.t. a layer's output [H x T n]
  Mat<S> dgates;      // [4H x T n] (MLP: [H x n])
  Mat<S> dh_rec, dc;  // [H x n]
};

/// Everything the head (BN, PReLU, dense) computed on the whole batch.
template <typename S>
struct HeadTape {
  Mat<S> feat;  // last-step features [H x N]
  Mat<S> xhat;  // BN normalised
  Vec<S> inv_std;
  Mat<S> y;                      // after BN
  Mat<S> z;                      // after PReLU
  Mat<S> out;                    // [O x N]
  Mat<S> dfeat;                  // d loss / d feat
  Vec<S> batch_mean, batch_var;  // biased batch variance
};

/// Forward pass of the body (LSTM or dense layers) for windows idx[0..n) of `windows`.
template <typename S>
void body_forward(const Network::Impl& net, const S* params, const float* windows,
                  const std::size_t* idx, int n, Tape<S>& tape);
/// Backpropagation (through time) of the body. `dlast` [H x n]: d loss / d last-step output.
/// Writes the body's parameter gradients into `grad` (flat, layout.params; other blocks
/// untouched).
template <typename S>
void body_backward(const Network::Impl& net, const S* params, const Tape<S>& fwd,
                   const Eigen::Ref<const Mat<S>>& dlast, Tape<S>& tape, S* grad);
/// Head on `head.feat`: training mode uses batch statistics, otherwise the running ones. With
/// targets: returns the MSE and, if grad is not null, writes the head's gradients and head.dfeat.
template <typename S>
S head_forward_backward(const Network::Impl& net, const S* params, const S* buffers, bool training,
                        const float* targets, const std::size_t* idx, HeadTape<S>& head, S* grad);

/// The last-step block of a layer's output in a tape.
template <typename S>
Eigen::Block<const Mat<S>> last_step(const Network::Impl& net, const Tape<S>& tape) {
  const Mat<S>& h = tape.hout.back();
  const int steps = net.spec.arch == Arch::kLstm ? net.spec.lookback : 1;
  return Eigen::Block<const Mat<S>>(h, 0, (steps - 1) * tape.n, h.rows(), tape.n);
}

/// Single-threaded loss and gradients in precision S (params/buffers converted from the
/// network); the reference for tests. `grad` is resized to layout.param_size.
template <typename S>
S reference_loss_and_gradients(const Network::Impl& net, const std::vector<S>& params,
                               const std::vector<S>& buffers, const float* windows,
                               const float* targets, std::size_t count, std::vector<S>* grad);
/// Forward pass in precision S with BN in inference mode; out: count x outputs.
template <typename S>
void reference_forward(const Network::Impl& net, const std::vector<S>& params,
                       const std::vector<S>& buffers, const float* windows, std::size_t count,
                       std::vector<S>* out);

template <typename S>
struct Adam;

/// One training step in precision S on windows 0..count as one batch: loss and gradients with
/// BN in training mode, BN running statistics updated (momentum 0.1, unbiased variance), then
/// one Adam step. The single-threaded reference of train()'s batch step. Returns the loss.
template <typename S>
S reference_train_step(const Network::Impl& net, std::vector<S>& params, std::vector<S>& buffers,
                       Adam<S>& adam, const float* windows, const float* targets, std::size_t count,
                       double lr, double beta1, double beta2, double eps);

/// BN running statistics after a training-mode batch of n windows (PyTorch's rule).
template <typename S>
void update_running_stats(const Network::Impl& net, S* buffers, const HeadTape<S>& head, int n);

/// PyTorch's Adam (no weight decay, no amsgrad) over a flat array.
template <typename S>
struct Adam {
  AlignedVector<S> m, v;
  long step = 0;
  void reset(std::size_t size) {
    m.assign(size, S(0));
    v.assign(size, S(0));
    step = 0;
  }
  void update(S* p, const S* g, std::size_t size, double lr, double beta1, double beta2,
              double eps);
};

}  // namespace pamctl::nn
