#include "mpc_program.hpp"

#include <algorithm>
#include <cmath>

namespace pamctl::detail {

MpcGrid::MpcGrid(const PlantModel& model, double dt_s) {
  k_fill = 1.0 / model.pressure_lag_s;
  k_exhaust = 1.0 / model.exhaust_lag_s;
  blend_kpa = model.lag_blend_kpa;
  length = first_order_hold(model.length_lag_s, dt_s);
  creep = first_order_hold(model.creep_time_s, dt_s);
  cf = model.creep_fraction;
  const double delay = model.dead_time_s / dt_s;
  delay_m = static_cast<int>(std::floor(delay + 1e-9));
  const double phi = std::max(0.0, delay - delay_m);
  split = phi > 1e-9;
  h_old_s = split ? phi * dt_s : 0.0;
  h_new_s = split ? (1.0 - phi) * dt_s : dt_s;
}

RegulatorRow MpcGrid::regulator(double p, double u_old, double u_new) const noexcept {
  RegulatorRow r{};
  if (!split) {
    const RegulatorStage st = regulator_stage(p, u_new, h_new_s, k_fill, k_exhaust, blend_kpa);
    r.value = st.q;
    r.dp = st.dq_dp;
    r.dnew = st.dq_du;
    r.hpp = st.d2_pp;
    r.hpn = st.d2_pu;
    r.hnn = st.d2_uu;
    return r;
  }
  // Two stages: u_old for the dead time's fraction of the tick, then u_new.
  const RegulatorStage a = regulator_stage(p, u_old, h_old_s, k_fill, k_exhaust, blend_kpa);
  const RegulatorStage b = regulator_stage(a.q, u_new, h_new_s, k_fill, k_exhaust, blend_kpa);
  r.value = b.q;
  r.dp = b.dq_dp * a.dq_dp;
  r.dold = b.dq_dp * a.dq_du;
  r.dnew = b.dq_du;
  r.hpp = b.d2_pp * a.dq_dp * a.dq_dp + b.dq_dp * a.d2_pp;
  r.hpo = b.d2_pp * a.dq_dp * a.dq_du + b.dq_dp * a.d2_pu;
  r.hoo = b.d2_pp * a.dq_du * a.dq_du + b.dq_dp * a.d2_uu;
  r.hpn = b.d2_pu * a.dq_dp;
  r.hon = b.d2_pu * a.dq_du;
  r.hnn = b.d2_uu;
  return r;
}

namespace {
// Checked before the grid is derived from them (a zero dt_s would make its delay infinite).
template <class T>
const T& validated(const T& v) {
  v.validate();
  return v;
}
}  // namespace

MpcProgram::MpcProgram(const PlantModel& model, const MpcSettings& s)
    : model_(validated(model)),
      s_(validated(s)),
      n_(s.horizon),
      grid_(model_, s_.dt_s),
      w_du_(s_.weight_du * std::pow(MpcSettings::kWeightDuStepS / s_.dt_s, 2)) {
  past_.assign(static_cast<std::size_t>(grid_.delay_m + 1), 0.0);
  ref_.assign(static_cast<std::size_t>(n_), 100.0);
  u_ss_.assign(static_cast<std::size_t>(n_), 0.0);
}

double MpcProgram::past_u(int j) const noexcept {
  // j = -1 -> past_[0]; older than the buffer: the oldest known.
  const int idx = std::min(-j - 1, static_cast<int>(past_.size()) - 1);
  return past_[static_cast<std::size_t>(idx)];
}

void MpcProgram::set_tick(const MpcTickData& d, const double* past,
                          const double* reference) noexcept {
  tick_ = d;
  for (std::size_t j = 0; j < past_.size(); ++j) past_[j] = past[j];
  for (int k = 0; k < n_; ++k) {
    ref_[static_cast<std::size_t>(k)] = reference[k];
    u_ss_[static_cast<std::size_t>(k)] = model_.inverse_static_kpa(
        reference[k] - d.disturbance_mm, d.load_n, s_.min_kpa, s_.max_kpa);
  }
  on_tick();
}

MoveBlocking::MoveBlocking(int horizon, int knots) {
  const int N = std::max(horizon, 1);
  const int M = std::clamp(knots, 1, N);
  knot.resize(static_cast<std::size_t>(M));
  for (int b = 0; b < M; ++b) {
    const double r = M > 1 ? static_cast<double>(b) / (M - 1) : 0.0;
    int t = static_cast<int>(std::lround((N - 1) * r * r));
    // Strictly increasing, leaving room for the knots still to come.
    if (b > 0) t = std::max(t, knot[static_cast<std::size_t>(b - 1)] + 1);
    t = std::min(t, N - M + b);
    knot[static_cast<std::size_t>(b)] = t;
  }
  block.resize(static_cast<std::size_t>(N));
  weight.resize(static_cast<std::size_t>(N));
  int b = 0;
  for (int k = 0; k < N; ++k) {
    while (b + 1 < M && knot[static_cast<std::size_t>(b + 1)] <= k) ++b;
    block[static_cast<std::size_t>(k)] = b;
    const int t0 = knot[static_cast<std::size_t>(b)];
    weight[static_cast<std::size_t>(k)] =
        b + 1 < M ? 1.0 - static_cast<double>(k - t0) / (knot[static_cast<std::size_t>(b + 1)] - t0)
                  : 1.0;
  }
}

}  // namespace pamctl::detail
