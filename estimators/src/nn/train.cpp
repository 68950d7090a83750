// Training: options, the data-parallel batch step (forward, backprop through time, Adam) and
// the epoch loop with validation, best-weight keeping, early stopping and schedules.
#include "nn_internal.hpp"  // first: its diagnostic pragma must precede Eigen

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <pamctl/error.hpp>
#include <pamctl/estimators/nn.hpp>
#include <random>
#include <thread>

namespace pamctl::nn {

// ---------------------------------------------------------------------------------------------
// TrainOptions

void TrainOptions::validate() const {
  validate_fields(*this);
  if (lr_schedule != "constant" && lr_schedule != "cosine" && lr_schedule != "plateau")
    throw ConfigError("TrainOptions.lr_schedule",
                      "'" + lr_schedule + "'; expected 'constant', 'cosine' or 'plateau'");
}

TrainOptions TrainOptions::paper() {
  TrainOptions o;
  o.epochs = 1000;
  o.batch = 256;
  o.lr = 1e-4;
  o.val_split = 0.1;
  o.lr_schedule = "constant";
  return o;
}

// ---------------------------------------------------------------------------------------------
// The batch step

namespace {

/// Per-thread and per-batch memory of the data-parallel step, reused across batches.
struct Stepper {
  const Network::Impl& net;
  int threads;
  std::vector<Tape<float>> fwd, bwd;
  std::vector<AlignedVector<float>> grads;  // per thread, body blocks only are meaningful
  HeadTape<float> head;
  std::size_t body_size;  // the body's blocks come first in the flat layout

  Stepper(const Network::Impl& n, int t) : net(n), threads(t), fwd(t), bwd(t), grads(t) {
    for (auto& g : grads) g.assign(n.layout.param_size, 0.0f);
    const int first_head = n.layout.bn_w >= 0
                               ? n.layout.bn_w
                               : (n.layout.alpha >= 0 ? n.layout.alpha : n.layout.out_w);
    body_size = n.layout.params[first_head].offset;
  }

  template <typename F>
  void parallel(const F& f) {
    if (threads == 1) {
      f(0);
      return;
    }
    std::vector<std::thread> pool;
    pool.reserve(threads - 1);
    for (int k = 1; k < threads; ++k) pool.emplace_back(f, k);
    f(0);
    for (auto& t : pool) t.join();
  }

  /// Loss of windows idx[0..n) (BN in training mode) and its gradient in `grad`; updates the
  /// BN running statistics in `buffers` when not null.
  double run(const float* params, float* buffers, const float* windows, const float* targets,
             const std::size_t* idx, int n, float* grad) {
    const int k_used = std::max(1, std::min(threads, n / 2));
    std::vector<int> off(k_used + 1);
    for (int k = 0; k <= k_used; ++k) off[k] = static_cast<int>(static_cast<long>(n) * k / k_used);
    const int saved = threads;
    threads = k_used;
    parallel([&](int k) {
      body_forward(net, params, windows, idx + off[k], off[k + 1] - off[k], fwd[k]);
    });
    const int h = net.spec.hidden.back();
    head.feat.resize(h, n);
    for (int k = 0; k < k_used; ++k)
      head.feat.middleCols(off[k], off[k + 1] - off[k]) = last_step(net, fwd[k]);
    const double loss =
        head_forward_backward<float>(net, params, buffers, true, targets, idx, head, grad);
    if (buffers != nullptr) update_running_stats(net, buffers, head, n);
    parallel([&](int k) {
      body_backward<float>(net, params, fwd[k], head.dfeat.middleCols(off[k], off[k + 1] - off[k]),
                           bwd[k], grads[k].data());
    });
    // Deterministic reduction: thread 0 + thread 1 + ... in that order.
    Eigen::Map<Eigen::VectorXf> g(grad, static_cast<Eigen::Index>(body_size));
    g = Eigen::Map<const Eigen::VectorXf>(grads[0].data(), static_cast<Eigen::Index>(body_size));
    for (int k = 1; k < k_used; ++k)
      g += Eigen::Map<const Eigen::VectorXf>(grads[k].data(), static_cast<Eigen::Index>(body_size));
    threads = saved;
    return loss;
  }
};

void check_data(const NetworkSpec& spec, const float* windows, const float* targets,
                std::size_t count) {
  const std::size_t per = static_cast<std::size_t>(spec.lookback) * spec.inputs;
  for (std::size_t i = 0; i < count * per; ++i)
    if (!std::isfinite(windows[i]))
      throw DataError("", 0, "",
                      "training window " + std::to_string(i / per) + ", step " +
                          std::to_string(i % per / spec.inputs) + ", input " +
                          std::to_string(i % spec.inputs) + " is not finite");
  for (std::size_t i = 0; i < count * spec.outputs; ++i)
    if (!std::isfinite(targets[i]))
      throw DataError("", 0, "",
                      "training target " + std::to_string(i / spec.outputs) + ", output " +
                          std::to_string(i % spec.outputs) + " is not finite");
}

// Deterministic Fisher-Yates (std::shuffle's use of the engine is unspecified).
void shuffle(std::vector<std::size_t>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(rng() % i);
    std::swap(v[i - 1], v[j]);
  }
}

}  // namespace

double loss_and_gradients(const Network& net, const float* windows, const float* targets,
                          std::size_t count, std::vector<Tensor>* gradients) {
  const Network::Impl& m = NetworkAccess::impl(net);
  if (count < 1 || (m.spec.batchnorm && count < 2))
    throw DataError("", 0, "",
                    std::to_string(count) + " windows; BatchNorm in training mode needs >= 2");
  std::vector<std::size_t> idx(count);
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  AlignedVector<float> grad(m.layout.param_size, 0.0f);
  Stepper step(m, 1);
  const double loss = step.run(m.params.data(), nullptr, windows, targets, idx.data(),
                               static_cast<int>(count), grad.data());
  if (gradients) {
    gradients->clear();
    for (const Block& b : m.layout.params) {
      Tensor t;
      t.name = b.name;
      t.shape = b.shape;
      t.values.assign(grad.begin() + static_cast<std::ptrdiff_t>(b.offset),
                      grad.begin() + static_cast<std::ptrdiff_t>(b.offset + b.size));
      gradients->push_back(std::move(t));
    }
  }
  return loss;
}

// ---------------------------------------------------------------------------------------------
// The training loop

TrainResult train(Network& network, const float* windows, const float* targets, std::size_t count,
                  const TrainOptions& opt) {
  opt.validate();
  Network::Impl& m = NetworkAccess::impl(network);
  const NetworkSpec& spec = m.spec;
  check_data(spec, windows, targets, count);
  const auto t0 = std::chrono::steady_clock::now();
  std::mt19937_64 rng(opt.seed);

  // Validation windows by a seeded shuffle.
  std::vector<std::size_t> perm(count);
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  shuffle(perm, rng);
  std::size_t n_val =
      opt.val_split > 0.0
          ? std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(opt.val_split * count)))
          : 0;
  if (count < n_val + 2)
    throw DataError("", 0, "",
                    std::to_string(count) + " windows; training needs at least " +
                        std::to_string(n_val + 2) + " (2 to train, " + std::to_string(n_val) +
                        " to validate)");
  std::vector<std::size_t> val_idx(perm.begin(), perm.begin() + static_cast<std::ptrdiff_t>(n_val));
  std::vector<std::size_t> train_idx(perm.begin() + static_cast<std::ptrdiff_t>(n_val), perm.end());
  const std::size_t per_in = static_cast<std::size_t>(spec.lookback) * spec.inputs;
  const std::size_t per_out = static_cast<std::size_t>(spec.outputs);
  std::vector<float> val_windows(n_val * per_in), val_targets(n_val * per_out),
      val_pred(n_val * per_out);
  for (std::size_t i = 0; i < n_val; ++i) {
    std::copy_n(windows + val_idx[i] * per_in, per_in, val_windows.begin() + i * per_in);
    std::copy_n(targets + val_idx[i] * per_out, per_out, val_targets.begin() + i * per_out);
  }

  Stepper step(m, opt.threads);
  Adam<float> adam;
  adam.reset(m.layout.param_size);
  AlignedVector<float> grad(m.layout.param_size, 0.0f);
  AlignedVector<float> best_params = m.params, best_buffers = m.buffers;

  // MSE of the network as it is now on the validation windows (BN in inference mode).
  const auto validation_loss = [&] {
    network.infer_batch(val_windows.data(), n_val, val_pred.data(), opt.threads);
    double s = 0.0;
    for (std::size_t i = 0; i < val_pred.size(); ++i) {
      const double d = static_cast<double>(val_pred[i]) - val_targets[i];
      s += d * d;
    }
    return s / static_cast<double>(val_pred.size());
  };

  TrainResult result;
  result.best_val_loss = std::numeric_limits<double>::infinity();
  if (n_val > 0) result.initial_val_loss = validation_loss();
  if (opt.keep_initial) {
    result.best_epoch = 0;  // the start is the one to beat
    if (n_val > 0 && std::isfinite(result.initial_val_loss))
      result.best_val_loss = result.initial_val_loss;
  }
  double lr = opt.lr;
  int since_best = 0, since_cut = 0;
  bool diverged = false;
  for (int epoch = 0; epoch < opt.epochs; ++epoch) {
    if (opt.lr_schedule == "cosine")
      lr = opt.lr_min + (opt.lr - opt.lr_min) * 0.5 *
                            (1.0 + std::cos(M_PI * static_cast<double>(epoch) / opt.epochs));
    shuffle(train_idx, rng);
    double loss_sum = 0.0;
    std::size_t seen = 0;
    bool interrupted = false;
    for (std::size_t start = 0; start < train_idx.size(); start += opt.batch) {
      const std::size_t n = std::min<std::size_t>(opt.batch, train_idx.size() - start);
      if (n < 2) break;  // a lone last window cannot form BatchNorm statistics; next epoch
      const double loss = step.run(m.params.data(), m.buffers.data(), windows, targets,
                                   train_idx.data() + start, static_cast<int>(n), grad.data());
      if (!std::isfinite(loss)) {
        diverged = true;
        break;
      }
      adam.update(m.params.data(), grad.data(), grad.size(), lr, opt.beta1, opt.beta2, opt.eps);
      loss_sum += loss * static_cast<double>(n);
      seen += n;
      if (opt.stop && opt.stop->load()) {
        interrupted = true;
        break;
      }
    }
    if (diverged || interrupted) {
      result.interrupted = interrupted;
      result.stopped_early = diverged;
      break;
    }
    m.refresh();
    EpochReport rep;
    rep.epoch = epoch + 1;
    rep.lr = lr;
    rep.train_loss = seen ? loss_sum / static_cast<double>(seen) : 0.0;
    double criterion = rep.train_loss;
    rep.val_loss = std::numeric_limits<double>::quiet_NaN();
    if (n_val > 0) {
      rep.val_loss = validation_loss();
      criterion = rep.val_loss;
    }
    if (!std::isfinite(criterion)) {
      result.stopped_early = true;
      break;
    }
    rep.best = criterion < result.best_val_loss;
    if (rep.best) {
      result.best_val_loss = criterion;
      result.best_epoch = rep.epoch;
      best_params = m.params;
      best_buffers = m.buffers;
      since_best = 0;
      since_cut = 0;
    } else {
      ++since_best;
      ++since_cut;
    }
    rep.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.history.push_back(rep);
    if (opt.on_epoch) opt.on_epoch(rep);
    if (opt.lr_schedule == "plateau" && since_cut >= opt.plateau_patience) {
      lr = std::max(opt.lr_min, lr * opt.plateau_factor);
      since_cut = 0;
    }
    if (opt.patience > 0 && since_best >= opt.patience) {
      result.stopped_early = true;
      break;
    }
    if (opt.stop && opt.stop->load()) {
      result.interrupted = true;
      break;
    }
  }
  // The best epoch's weights; the initial ones if no epoch completed (interrupted or diverged
  // during the first) or, with keep_initial, none beat them.
  m.params = std::move(best_params);
  m.buffers = std::move(best_buffers);
  if (result.best_epoch < 0) result.best_val_loss = std::numeric_limits<double>::quiet_NaN();
  if (result.best_epoch == 0) result.best_val_loss = result.initial_val_loss;
  m.refresh();
  return result;
}

}  // namespace pamctl::nn
