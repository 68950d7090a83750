#pragma once
// Internal: the float inference kernel of one window (real-time path: no allocation).

#include <Eigen/Core>

#include "nn_internal.hpp"

namespace pamctl::nn {

namespace simd {

using Packet = Eigen::internal::packet_traits<float>::type;
inline constexpr int kLanes = Eigen::internal::packet_traits<float>::size;
// Packets per panel: the GEMV keeps one accumulator per packet (8 hide the FMA latency on two
// FMA ports); the GEMM keeps kGemmPanel x kGemmCols accumulators in registers.
inline constexpr int kGemvPanel = 8;
inline constexpr int kGemmPanel = kLanes >= 16 ? 4 : 2;
inline constexpr int kGemmCols = 6;

inline int padded(int rows) { return (rows + kLanes - 1) / kLanes * kLanes; }

/// z[0..rows) += W h for one panel of NP packets (k-major panel data). Aligned z.
template <int NP>
inline void gemv_panel(const float* w, int k_count, const float* h, float* z) noexcept {
  using namespace Eigen::internal;
  Packet acc[NP];
  for (int i = 0; i < NP; ++i) acc[i] = pload<Packet>(z + i * kLanes);
  for (int k = 0; k < k_count; ++k) {
    const Packet hk = pset1<Packet>(h[k]);
    const float* wk = w + static_cast<std::ptrdiff_t>(k) * NP * kLanes;
    for (int i = 0; i < NP; ++i) acc[i] = pmadd(pload<Packet>(wk + i * kLanes), hk, acc[i]);
  }
  for (int i = 0; i < NP; ++i) pstore(z + i * kLanes, acc[i]);
}

/// z (padded_rows, aligned) += W h.
inline void gemv(const PackedMatrix& w, const float* h, float* z) noexcept {
  const float* data = w.data.data();
  for (int r0 = 0; r0 < w.padded_rows; r0 += w.panel * kLanes) {
    const int np = std::min(w.panel, (w.padded_rows - r0) / kLanes);
    const float* panel = data + static_cast<std::ptrdiff_t>(r0) * w.cols;
    switch (np) {
#define PAMCTL_GEMV_CASE(n)                  \
  case n:                                    \
    gemv_panel<n>(panel, w.cols, h, z + r0); \
    break;
      PAMCTL_GEMV_CASE(1)
      PAMCTL_GEMV_CASE(2)
      PAMCTL_GEMV_CASE(3)
      PAMCTL_GEMV_CASE(4)
      PAMCTL_GEMV_CASE(5)
      PAMCTL_GEMV_CASE(6)
      PAMCTL_GEMV_CASE(7)
      PAMCTL_GEMV_CASE(8)
#undef PAMCTL_GEMV_CASE
      default:
        break;
    }
  }
}

/// Columns t0..t0+NC of P (leading dimension ldp, aligned) = bias + W X for one panel of NP
/// packets; X column-major [k_count x T] with leading dimension ldx.
template <int NP, int NC>
inline void gemm_block(const float* w, int k_count, const float* x, int ldx, const float* bias,
                       float* p, int ldp) noexcept {
  using namespace Eigen::internal;
  Packet acc[NP][NC];
  for (int i = 0; i < NP; ++i) {
    const Packet b = pload<Packet>(bias + i * kLanes);
    for (int j = 0; j < NC; ++j) acc[i][j] = b;
  }
  for (int k = 0; k < k_count; ++k) {
    Packet wk[NP];
    for (int i = 0; i < NP; ++i)
      wk[i] = pload<Packet>(w + static_cast<std::ptrdiff_t>(k) * NP * kLanes + i * kLanes);
    for (int j = 0; j < NC; ++j) {
      const Packet xj = pset1<Packet>(x[static_cast<std::ptrdiff_t>(j) * ldx + k]);
      for (int i = 0; i < NP; ++i) acc[i][j] = pmadd(wk[i], xj, acc[i][j]);
    }
  }
  for (int j = 0; j < NC; ++j)
    for (int i = 0; i < NP; ++i)
      pstore(p + static_cast<std::ptrdiff_t>(j) * ldp + i * kLanes, acc[i][j]);
}

template <int NP>
inline void gemm_panel(const float* w, int k_count, const float* x, int ldx, int cols,
                       const float* bias, float* p, int ldp) noexcept {
  int t = 0;
  for (; t + kGemmCols <= cols; t += kGemmCols)
    gemm_block<NP, kGemmCols>(w, k_count, x + static_cast<std::ptrdiff_t>(t) * ldx, ldx, bias,
                              p + static_cast<std::ptrdiff_t>(t) * ldp, ldp);
  for (; t < cols; ++t)
    gemm_block<NP, 1>(w, k_count, x + static_cast<std::ptrdiff_t>(t) * ldx, ldx, bias,
                      p + static_cast<std::ptrdiff_t>(t) * ldp, ldp);
}

/// P [padded_rows x cols] (leading dimension ldp, aligned) = bias + W X. `w` must be packed in
/// whole panels of kGemmPanel packets.
inline void gemm(const PackedMatrix& w, const float* x, int ldx, int cols, const float* bias,
                 float* p, int ldp) noexcept {
  const float* data = w.data.data();
  for (int r0 = 0; r0 < w.padded_rows; r0 += kGemmPanel * kLanes)
    gemm_panel<kGemmPanel>(data + static_cast<std::ptrdiff_t>(r0) * w.cols, w.cols, x, ldx, cols,
                           bias + r0, p + r0, ldp);
}

}  // namespace simd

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
      const PackedMatrix& w_ih = m.w_ih_packed[l];
      const int ldp = w_ih.padded_rows;
      float* hs = bufs[l % 2];
      Map<VectorXf> c(cell, h);
      // All input projections of the window in one GEMM (bias included).
      simd::gemm(w_ih, x, d, steps, m.bias_padded[l].data(), proj, ldp);
      for (int t = 0; t < steps; ++t) {
        float* zt = proj + static_cast<std::ptrdiff_t>(t) * ldp;
        if (t > 0) simd::gemv(m.w_hh_packed[l], hs + static_cast<std::ptrdiff_t>(t - 1) * h, zt);
        Map<Eigen::ArrayXf> z(zt, 4 * h);
        auto zi = z.segment(0, h);
        auto zf = z.segment(h, h);
        auto zg = z.segment(2 * h, h);
        auto zo = z.segment(3 * h, h);
        gate_activation(zi, m.hard_sigmoid);
        gate_activation(zf, m.hard_sigmoid);
        gate_activation(zo, m.hard_sigmoid);
        zg = zg.tanh();
        if (t == 0)
          c.array() = zi * zg;
        else
          c.array() = zf * c.array() + zi * zg;
        Map<Eigen::ArrayXf>(hs + static_cast<std::ptrdiff_t>(t) * h, h) = zo * c.array().tanh();
      }
      x = hs;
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
