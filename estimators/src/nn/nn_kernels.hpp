#pragma once
// Internal: the float inference kernel of one window (real-time path: no allocation).

#include <Eigen/Core>

#include "nn_internal.hpp"

namespace pamctl::nn {

/// In-place gate activation on a segment: the logistic sigmoid (Eigen's vectorised rational
/// approximation, a few ulp) or hard_sigmoid clip(0.2 x + 0.5, 0, 1).
template <typename Seg>
inline void gate_activation(Seg&& z, bool hard) {
  if (hard)
    z = (z * 0.2f + 0.5f).cwiseMax(0.0f).cwiseMin(1.0f);
  else
    z = z.logistic();
}

/// One window through the network. Buffers come from the workspace: proj [4H x T],
/// h_a, h_b [H x T], cell [H], head [H + O]. noexcept and allocation-free.
inline void infer_window(const Network::Impl& m, const float* window, float* out, float* proj,
                         float* h_a, float* h_b, float* cell, float* head) noexcept {
  using Eigen::Map;
  using Eigen::MatrixXf;
  using Eigen::VectorXf;
  const NetworkSpec& spec = m.spec;
  const int steps = spec.lookback;
  const float* x = window;
  int d = spec.inputs;
  float* bufs[2] = {h_a, h_b};
  const std::size_t layers = spec.hidden.size();
  if (spec.arch == Arch::kLstm) {
    for (std::size_t l = 0; l < layers; ++l) {
      const int h = spec.hidden[l];
      const Map<const MatrixXf> xs(x, d, steps);
      Map<MatrixXf> p(proj, 4 * h, steps);
      Map<MatrixXf> hs(bufs[l % 2], h, steps);
      Map<VectorXf> c(cell, h);
      const MatrixXf& w_ih = m.w_ih_cm[l];
      const MatrixXf& w_hh = m.w_hh_cm[l];
      for (int t = 0; t < steps; ++t) {
        p.col(t) = m.bias[l];
        p.col(t).noalias() += w_ih * xs.col(t);
      }
      for (int t = 0; t < steps; ++t) {
        auto z = p.col(t);
        if (t > 0) z.noalias() += w_hh * hs.col(t - 1);
        auto zi = z.segment(0, h).array();
        auto zf = z.segment(h, h).array();
        auto zg = z.segment(2 * h, h).array();
        auto zo = z.segment(3 * h, h).array();
        gate_activation(zi, m.hard_sigmoid);
        gate_activation(zf, m.hard_sigmoid);
        gate_activation(zo, m.hard_sigmoid);
        zg = zg.tanh();
        if (t == 0)
          c.array() = zi * zg;
        else
          c.array() = zf * c.array() + zi * zg;
        hs.col(t).array() = zo * c.array().tanh();
      }
      x = bufs[l % 2];
      d = h;
    }
    // The head sees the last step only.
    x = bufs[(layers - 1) % 2] + static_cast<std::ptrdiff_t>(steps - 1) * d;
  } else {
    for (std::size_t l = 0; l < layers; ++l) {
      const int h = spec.hidden[l];
      const Map<const VectorXf> xs(x, d);
      Map<VectorXf> y(bufs[l % 2], h);
      y = m.bias[l];
      y.noalias() += m.w_ih_cm[l] * xs;
      y = y.array().tanh();
      x = bufs[l % 2];
      d = h;
    }
  }
  Map<VectorXf> z(head, d);
  const Map<const VectorXf> feat(x, d);
  z.array() = feat.array() * m.bn_scale.array() + m.bn_shift.array();
  z.array() = (z.array() > 0.0f).select(z.array(), z.array() * m.alpha.array());
  Map<VectorXf> o(out, spec.outputs);
  o = m.out_b;
  o.noalias() += m.out_w * z;
}

}  // namespace pamctl::nn
