// Batch forward pass and backpropagation through time, templated on the scalar (float for
// training, double for the finite-difference tests). Equations as in nn.hpp.
#include "nn_internal.hpp"  // first: its diagnostic pragma must precede Eigen

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace pamctl::nn {

namespace {

template <typename S>
RowMap<S> param_matrix(const Network::Impl& net, const S* params, int block) {
  const Block& b = net.layout.params[block];
  return RowMap<S>(params + b.offset, b.rows(), b.cols());
}

template <typename S>
VecMap<S> param_vector(const Network::Impl& net, const S* params, int block) {
  const Block& b = net.layout.params[block];
  return VecMap<S>(params + b.offset, static_cast<Eigen::Index>(b.size));
}

template <typename S>
RowMapMut<S> grad_matrix(const Network::Impl& net, S* grad, int block) {
  const Block& b = net.layout.params[block];
  return RowMapMut<S>(grad + b.offset, b.rows(), b.cols());
}

template <typename S>
VecMapMut<S> grad_vector(const Network::Impl& net, S* grad, int block) {
  const Block& b = net.layout.params[block];
  return VecMapMut<S>(grad + b.offset, static_cast<Eigen::Index>(b.size));
}

// Gate activation and its derivative expressed through the activated value y.
template <typename Block>
void sigmoid_inplace(Block&& z, bool hard) {
  using S = typename std::decay_t<Block>::Scalar;
  if (hard)
    z = (z * S(0.2) + S(0.5)).cwiseMax(S(0)).cwiseMin(S(1));
  else
    z = z.logistic();
}

}  // namespace

template <typename S>
void body_forward(const Network::Impl& net, const S* params, const float* windows,
                  const std::size_t* idx, int n, Tape<S>& tape) {
  const NetworkSpec& spec = net.spec;
  const int steps = spec.lookback;
  const int d0 = spec.inputs;
  const std::size_t layers = spec.hidden.size();
  const bool lstm = spec.arch == Arch::kLstm;
  tape.n = n;
  // Gather: column t * n + b holds step t of window idx[b].
  tape.x0.resize(d0, static_cast<Eigen::Index>(steps) * n);
  for (int b = 0; b < n; ++b) {
    const float* w = windows + idx[b] * static_cast<std::size_t>(steps * d0);
    for (int t = 0; t < steps; ++t)
      for (int k = 0; k < d0; ++k) tape.x0(k, t * n + b) = static_cast<S>(w[t * d0 + k]);
  }
  tape.hout.resize(layers);
  if (lstm) {
    tape.gates.resize(layers);
    tape.cells.resize(layers);
    tape.tanh_c.resize(layers);
  }
  const bool hard = net.hard_sigmoid;
  for (std::size_t l = 0; l < layers; ++l) {
    const Mat<S>& x = l == 0 ? tape.x0 : tape.hout[l - 1];
    const int h = spec.hidden[l];
    const auto w_ih = param_matrix(net, params, net.layout.w_ih[l]);
    const auto bias = param_vector(net, params, net.layout.bias[l]);
    if (!lstm) {
      Mat<S>& y = tape.hout[l];
      y.noalias() = w_ih * x;
      y.colwise() += bias;
      y = y.array().tanh();
      continue;
    }
    const auto w_hh = param_matrix(net, params, net.layout.w_hh[l]);
    Mat<S>& g = tape.gates[l];
    Mat<S>& c = tape.cells[l];
    Mat<S>& tc = tape.tanh_c[l];
    Mat<S>& hs = tape.hout[l];
    const Eigen::Index cols = static_cast<Eigen::Index>(steps) * n;
    // All input projections of the window in one GEMM.
    g.noalias() = w_ih * x;
    g.colwise() += bias;
    c.resize(h, cols);
    tc.resize(h, cols);
    hs.resize(h, cols);
    for (int t = 0; t < steps; ++t) {
      auto z = g.middleCols(t * n, n);
      if (t > 0) z.noalias() += w_hh * hs.middleCols((t - 1) * n, n);
      sigmoid_inplace(z.topRows(2 * h).array(), hard);  // i, f
      z.middleRows(2 * h, h) = z.middleRows(2 * h, h).array().tanh();
      sigmoid_inplace(z.bottomRows(h).array(), hard);  // o
      auto ct = c.middleCols(t * n, n);
      if (t == 0)
        ct = z.topRows(h).cwiseProduct(z.middleRows(2 * h, h));
      else
        ct = z.middleRows(h, h).cwiseProduct(c.middleCols((t - 1) * n, n)) +
             z.topRows(h).cwiseProduct(z.middleRows(2 * h, h));
      tc.middleCols(t * n, n) = ct.array().tanh();
      hs.middleCols(t * n, n) = z.bottomRows(h).cwiseProduct(tc.middleCols(t * n, n));
    }
  }
}

template <typename S>
void body_backward(const Network::Impl& net, const S* params, const Tape<S>& fwd,
                   const Eigen::Ref<const Mat<S>>& dlast, Tape<S>& tape, S* grad) {
  const NetworkSpec& spec = net.spec;
  const int steps = spec.lookback;
  const int n = fwd.n;
  const std::size_t layers = spec.hidden.size();
  const bool lstm = spec.arch == Arch::kLstm;
  const bool hard = net.hard_sigmoid;
  const Eigen::Index cols = static_cast<Eigen::Index>(steps) * n;
  // dh_a: gradient w.r.t. the current layer's outputs (all steps).
  Mat<S>* dh = &tape.dh_a;
  Mat<S>* dh_below = &tape.dh_b;
  dh->setZero(spec.hidden.back(), cols);
  dh->rightCols(n) = dlast;
  for (std::size_t li = layers; li-- > 0;) {
    const int h = spec.hidden[li];
    const Mat<S>& x = li == 0 ? fwd.x0 : fwd.hout[li - 1];
    const auto w_ih = param_matrix(net, params, net.layout.w_ih[li]);
    auto gw_ih = grad_matrix(net, grad, net.layout.w_ih[li]);
    auto gb = grad_vector(net, grad, net.layout.bias[li]);
    Mat<S>& dz = tape.dgates;
    if (!lstm) {
      const Mat<S>& y = fwd.hout[li];
      dz = dh->array() * (S(1) - y.array().square());
      gw_ih.noalias() = dz * x.transpose();
      gb = dz.rowwise().sum();
      if (li > 0) dh_below->noalias() = w_ih.transpose() * dz;
      std::swap(dh, dh_below);
      continue;
    }
    const auto w_hh = param_matrix(net, params, net.layout.w_hh[li]);
    const Mat<S>& g = fwd.gates[li];
    const Mat<S>& c = fwd.cells[li];
    const Mat<S>& tc = fwd.tanh_c[li];
    const Mat<S>& hs = fwd.hout[li];
    dz.resize(4 * h, cols);
    tape.dh_rec.setZero(h, n);
    tape.dc.setZero(h, n);
    for (int t = steps - 1; t >= 0; --t) {
      const Eigen::Index c0 = static_cast<Eigen::Index>(t) * n;
      const auto gi = g.block(0, c0, h, n).array();
      const auto gf = g.block(h, c0, h, n).array();
      const auto gg = g.block(2 * h, c0, h, n).array();
      const auto go = g.block(3 * h, c0, h, n).array();
      const auto tct = tc.block(0, c0, h, n).array();
      auto dht = tape.dh_rec.array();
      dht += dh->block(0, c0, h, n).array();
      auto dct = tape.dc.array();
      dct += dht * go * (S(1) - tct.square());
      // d loss / d pre-activation of each gate.
      auto dzi = dz.block(0, c0, h, n).array();
      auto dzf = dz.block(h, c0, h, n).array();
      auto dzg = dz.block(2 * h, c0, h, n).array();
      auto dzo = dz.block(3 * h, c0, h, n).array();
      if (hard) {
        auto slope = [](const auto& y) {
          return ((y > S(0)) && (y < S(1))).template cast<S>() * S(0.2);
        };
        dzi = dct * gg * slope(gi);
        if (t > 0)
          dzf = dct * c.block(0, c0 - n, h, n).array() * slope(gf);
        else
          dzf.setZero();
        dzo = dht * tct * slope(go);
      } else {
        dzi = dct * gg * gi * (S(1) - gi);
        if (t > 0)
          dzf = dct * c.block(0, c0 - n, h, n).array() * gf * (S(1) - gf);
        else
          dzf.setZero();
        dzo = dht * tct * go * (S(1) - go);
      }
      dzg = dct * gi * (S(1) - gg.square());
      dct *= gf;  // carried to step t - 1
      if (t > 0) tape.dh_rec.noalias() = w_hh.transpose() * dz.middleCols(c0, n);
    }
    // Weight gradients summed over all steps in single GEMMs.
    auto gw_hh = grad_matrix(net, grad, net.layout.w_hh[li]);
    if (steps > 1)
      gw_hh.noalias() = dz.rightCols(cols - n) * hs.leftCols(cols - n).transpose();
    else
      gw_hh.setZero();
    gw_ih.noalias() = dz * x.transpose();
    gb = dz.rowwise().sum();
    if (li > 0) dh_below->noalias() = w_ih.transpose() * dz;
    std::swap(dh, dh_below);
  }
}

template <typename S>
S head_forward_backward(const Network::Impl& net, const S* params, const S* buffers, bool training,
                        const float* targets, const std::size_t* idx, HeadTape<S>& hd, S* grad) {
  const NetworkSpec& spec = net.spec;
  const Layout& lay = net.layout;
  const Eigen::Index n = hd.feat.cols();
  const int h = spec.hidden.back();
  const S eps = static_cast<S>(kBnEps);
  if (spec.batchnorm) {
    const auto gamma = param_vector(net, params, lay.bn_w);
    const auto beta = param_vector(net, params, lay.bn_b);
    if (training) {
      hd.batch_mean = hd.feat.rowwise().mean();
      hd.xhat = hd.feat.colwise() - hd.batch_mean;
      hd.batch_var = hd.xhat.array().square().rowwise().mean();
    } else {
      hd.batch_mean = VecMap<S>(buffers + lay.buffers[lay.bn_mean].offset, h);
      hd.batch_var = VecMap<S>(buffers + lay.buffers[lay.bn_var].offset, h);
      hd.xhat = hd.feat.colwise() - hd.batch_mean;
    }
    hd.inv_std = (hd.batch_var.array() + eps).rsqrt();
    hd.xhat = hd.xhat.array().colwise() * hd.inv_std.array();
    hd.y = (hd.xhat.array().colwise() * gamma.array()).colwise() + beta.array();
  } else {
    hd.y = hd.feat;
  }
  if (spec.prelu) {
    const auto alpha = param_vector(net, params, lay.alpha);
    hd.z = (hd.y.array() > S(0)).select(hd.y.array(), hd.y.array().colwise() * alpha.array());
  } else {
    hd.z = hd.y;
  }
  const auto w_out = param_matrix(net, params, lay.out_w);
  const auto b_out = param_vector(net, params, lay.out_b);
  hd.out.noalias() = w_out * hd.z;
  hd.out.colwise() += b_out;
  if (targets == nullptr) return S(0);

  const int o = spec.outputs;
  Mat<S> diff(o, n);
  for (Eigen::Index b = 0; b < n; ++b)
    for (int k = 0; k < o; ++k)
      diff(k, b) = hd.out(k, b) - static_cast<S>(targets[idx[b] * static_cast<std::size_t>(o) + k]);
  const S scale = S(1) / static_cast<S>(n * o);
  const S loss = diff.squaredNorm() * scale;
  if (grad == nullptr) return loss;

  const Mat<S> dout = diff * (S(2) * scale);
  grad_matrix(net, grad, lay.out_w).noalias() = dout * hd.z.transpose();
  grad_vector(net, grad, lay.out_b) = dout.rowwise().sum();
  Mat<S> dy = w_out.transpose() * dout;  // d loss / d z for now
  if (spec.prelu) {
    const auto alpha = param_vector(net, params, lay.alpha);
    const auto neg = hd.y.array() <= S(0);
    grad_vector(net, grad, lay.alpha) =
        (neg.select(hd.y.array(), S(0)) * dy.array()).rowwise().sum();
    dy = neg.select(dy.array().colwise() * alpha.array(), dy.array());
  }
  if (spec.batchnorm) {
    const auto gamma = param_vector(net, params, lay.bn_w);
    grad_vector(net, grad, lay.bn_w) = (dy.array() * hd.xhat.array()).rowwise().sum();
    grad_vector(net, grad, lay.bn_b) = dy.rowwise().sum();
    const Mat<S> dxhat = dy.array().colwise() * gamma.array();
    if (training) {
      // Batch statistics depend on every sample: the usual BatchNorm backward.
      const Vec<S> sum_dx = dxhat.rowwise().sum();
      const Vec<S> sum_dx_xhat = (dxhat.array() * hd.xhat.array()).rowwise().sum();
      const S inv_n = S(1) / static_cast<S>(n);
      hd.dfeat = ((dxhat.array() * static_cast<S>(n)).colwise() - sum_dx.array() -
                  hd.xhat.array().colwise() * sum_dx_xhat.array())
                     .colwise() *
                 (hd.inv_std.array() * inv_n);
    } else {
      hd.dfeat = dxhat.array().colwise() * hd.inv_std.array();
    }
  } else {
    hd.dfeat = dy;
  }
  return loss;
}

template <typename S>
S reference_loss_and_gradients(const Network::Impl& net, const std::vector<S>& params,
                               const std::vector<S>& buffers, const float* windows,
                               const float* targets, std::size_t count, std::vector<S>* grad) {
  std::vector<std::size_t> idx(count);
  for (std::size_t i = 0; i < count; ++i) idx[i] = i;
  Tape<S> tape;
  body_forward(net, params.data(), windows, idx.data(), static_cast<int>(count), tape);
  HeadTape<S> head;
  head.feat = last_step(net, tape);
  if (grad) grad->assign(net.layout.param_size, S(0));
  const S loss = head_forward_backward(net, params.data(), buffers.data(), true, targets,
                                       idx.data(), head, grad ? grad->data() : nullptr);
  if (grad) {
    Tape<S> scratch;
    body_backward<S>(net, params.data(), tape, head.dfeat, scratch, grad->data());
  }
  return loss;
}

template <typename S>
void reference_forward(const Network::Impl& net, const std::vector<S>& params,
                       const std::vector<S>& buffers, const float* windows, std::size_t count,
                       std::vector<S>* out) {
  std::vector<std::size_t> idx(count);
  for (std::size_t i = 0; i < count; ++i) idx[i] = i;
  Tape<S> tape;
  body_forward(net, params.data(), windows, idx.data(), static_cast<int>(count), tape);
  HeadTape<S> head;
  head.feat = last_step(net, tape);
  head_forward_backward<S>(net, params.data(), buffers.data(), false, nullptr, idx.data(), head,
                           nullptr);
  out->resize(count * static_cast<std::size_t>(net.spec.outputs));
  Eigen::Map<Mat<S>>(out->data(), net.spec.outputs, static_cast<Eigen::Index>(count)) = head.out;
}

template <typename S>
void update_running_stats(const Network::Impl& net, S* buffers, const HeadTape<S>& head, int n) {
  if (!net.spec.batchnorm) return;
  const Layout& lay = net.layout;
  const int h = net.spec.hidden.back();
  VecMapMut<S> rm(buffers + lay.buffers[lay.bn_mean].offset, h);
  VecMapMut<S> rv(buffers + lay.buffers[lay.bn_var].offset, h);
  const S m = static_cast<S>(kBnMomentum);
  const S unbias = n > 1 ? static_cast<S>(n) / static_cast<S>(n - 1) : S(1);
  rm = (S(1) - m) * rm + m * head.batch_mean;
  rv = (S(1) - m) * rv + (m * unbias) * head.batch_var;
}

template <typename S>
S reference_train_step(const Network::Impl& net, std::vector<S>& params, std::vector<S>& buffers,
                       Adam<S>& adam, const float* windows, const float* targets, std::size_t count,
                       double lr, double beta1, double beta2, double eps) {
  std::vector<std::size_t> idx(count);
  for (std::size_t i = 0; i < count; ++i) idx[i] = i;
  Tape<S> tape, scratch;
  body_forward(net, params.data(), windows, idx.data(), static_cast<int>(count), tape);
  HeadTape<S> head;
  head.feat = last_step(net, tape);
  std::vector<S> grad(net.layout.param_size, S(0));
  const S loss = head_forward_backward(net, params.data(), buffers.data(), true, targets,
                                       idx.data(), head, grad.data());
  update_running_stats(net, buffers.data(), head, static_cast<int>(count));
  body_backward<S>(net, params.data(), tape, head.dfeat, scratch, grad.data());
  if (adam.m.size() != params.size()) adam.reset(params.size());
  adam.update(params.data(), grad.data(), params.size(), lr, beta1, beta2, eps);
  return loss;
}

template <typename S>
void Adam<S>::update(S* p, const S* g, std::size_t size, double lr, double beta1, double beta2,
                     double eps) {
  ++step;
  // PyTorch's single-tensor Adam: m = b1 m + (1 - b1) g; v = b2 v + (1 - b2) g^2;
  // p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
  const double bc1 = 1.0 - std::pow(beta1, static_cast<double>(step));
  const double bc2 = 1.0 - std::pow(beta2, static_cast<double>(step));
  const S step_size = static_cast<S>(lr / bc1);
  const S inv_sqrt_bc2 = static_cast<S>(1.0 / std::sqrt(bc2));
  const S b1 = static_cast<S>(beta1), b2 = static_cast<S>(beta2), e = static_cast<S>(eps);
  Eigen::Map<Vec<S>> pm(p, static_cast<Eigen::Index>(size));
  const Eigen::Map<const Vec<S>> gm(g, static_cast<Eigen::Index>(size));
  Eigen::Map<Vec<S>> mm(m.data(), static_cast<Eigen::Index>(size));
  Eigen::Map<Vec<S>> vm(v.data(), static_cast<Eigen::Index>(size));
  mm = b1 * mm + (S(1) - b1) * gm;
  vm = b2 * vm + (S(1) - b2) * gm.cwiseAbs2();
  pm.array() -= step_size * mm.array() / (vm.array().sqrt() * inv_sqrt_bc2 + e);
}

#define PAMCTL_NN_INSTANTIATE(S)                                                                  \
  template void body_forward<S>(const Network::Impl&, const S*, const float*, const std::size_t*, \
                                int, Tape<S>&);                                                   \
  template void body_backward<S>(const Network::Impl&, const S*, const Tape<S>&,                  \
                                 const Eigen::Ref<const Mat<S>>&, Tape<S>&, S*);                  \
  template S head_forward_backward<S>(const Network::Impl&, const S*, const S*, bool,             \
                                      const float*, const std::size_t*, HeadTape<S>&, S*);        \
  template S reference_loss_and_gradients<S>(const Network::Impl&, const std::vector<S>&,         \
                                             const std::vector<S>&, const float*, const float*,   \
                                             std::size_t, std::vector<S>*);                       \
  template void reference_forward<S>(const Network::Impl&, const std::vector<S>&,                 \
                                     const std::vector<S>&, const float*, std::size_t,            \
                                     std::vector<S>*);                                            \
  template void update_running_stats<S>(const Network::Impl&, S*, const HeadTape<S>&, int);       \
  template S reference_train_step<S>(const Network::Impl&, std::vector<S>&, std::vector<S>&,      \
                                     Adam<S>&, const float*, const float*, std::size_t, double,   \
                                     double, double, double);                                     \
  template struct Adam<S>;

PAMCTL_NN_INSTANTIATE(float)
PAMCTL_NN_INSTANTIATE(double)

}  // namespace pamctl::nn
