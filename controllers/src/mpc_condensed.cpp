#include "mpc_condensed.hpp"

#include <algorithm>
#include <cmath>

namespace pamctl::detail {

void MpcCondensedProblem::Knots::add(int i, double v) noexcept {
  for (int j = 0; j < count; ++j)
    if (idx[j] == i) {
      w[j] += v;
      return;
    }
  idx[count] = i;
  w[count++] = v;
}

MpcCondensedProblem::Knots MpcCondensedProblem::knots(int k) const noexcept {
  Knots kn;
  if (k < 0) return kn;
  const auto j = static_cast<std::size_t>(k);
  const int b = blocking_.block[j];
  kn.add(b, blocking_.weight[j]);
  if (b + 1 < moves_ && blocking_.weight[j] < 1.0) kn.add(b + 1, 1.0 - blocking_.weight[j]);
  return kn;
}

MpcCondensedProblem::MpcCondensedProblem(const PlantModel& model, const MpcSettings& s)
    : MpcProgram(model, s),
      blocking_(s.horizon, s.move_blocks > 0 ? s.move_blocks : s.horizon),
      moves_(blocking_.moves()) {
  const int N = n_;
  const int M = moves_;
  for (int b = 0; b < M; ++b) {  // rate rows: U_0; U_b - U_{b-1}
    jac_row_.push_back(b);
    jac_col_.push_back(b);
    if (b >= 1) {
      jac_row_.push_back(b);
      jac_col_.push_back(b - 1);
    }
  }
  for (int r = 0; r < M; ++r)
    for (int c = 0; c <= r; ++c) {
      hess_row_.push_back(r);
      hess_col_.push_back(c);
    }
  // The move terms w_du sum (u_k - u_{k-1})^2 + w_u sum (u_k - u_ss,k)^2 are quadratic in U.
  h_moves_.assign(static_cast<std::size_t>(M * M), 0.0);
  auto add_outer = [&](const Knots& a, double c) {
    for (int i = 0; i < a.count; ++i)
      for (int j = 0; j < a.count; ++j)
        h_moves_[static_cast<std::size_t>(a.idx[i] * M + a.idx[j])] += c * a.w[i] * a.w[j];
  };
  for (int k = 0; k < N; ++k) {
    const Knots now = knots(k);
    Knots du = now;
    const Knots before = knots(k - 1);
    for (int i = 0; i < before.count; ++i) du.add(before.idx[i], -before.w[i]);
    add_outer(du, 2.0 * w_du_);
    add_outer(now, 2.0 * s_.weight_u);
  }
  x_cached_.assign(static_cast<std::size_t>(M), 0.0);
  u_.assign(static_cast<std::size_t>(N), 0.0);
  for (std::vector<double>* v : {&p_, &y_, &slope_, &curv_})
    v->assign(static_cast<std::size_t>(N + 1), 0.0);
  row_.assign(static_cast<std::size_t>(N), RegulatorRow{});
  sp_.assign(static_cast<std::size_t>((N + 1) * M), 0.0);
  sy_.assign(static_cast<std::size_t>((N + 1) * M), 0.0);
  nz_.assign(static_cast<std::size_t>(N + 1), 0);
  for (std::vector<double>* v : {&sl_, &sc_, &sl_prev_})
    v->assign(static_cast<std::size_t>(M), 0.0);
  hess_.assign(static_cast<std::size_t>(M * M), 0.0);
}

double MpcCondensedProblem::command(const double* x, int k) const noexcept {
  if (k < 0) return past_u(k);
  const Knots kn = knots(k);
  double u = 0.0;
  for (int i = 0; i < kn.count; ++i) u += kn.w[i] * x[kn.idx[i]];
  return u;
}

void MpcCondensedProblem::add_command_weights(double* v, int k, double c) const noexcept {
  const Knots kn = knots(k);
  for (int i = 0; i < kn.count; ++i) v[kn.idx[i]] += c * kn.w[i];
}

double MpcCondensedProblem::rate_step(int b) const noexcept {
  const int ticks = b == 0 ? 1
                           : blocking_.knot[static_cast<std::size_t>(b)] -
                                 blocking_.knot[static_cast<std::size_t>(b - 1)];
  return s_.rate_kpa_per_s * s_.dt_s * ticks;
}

MpcCondensedProblem::Soft MpcCondensedProblem::soft(double y) const noexcept {
  Soft out;
  const double below = (s_.length_min_mm - tick_.disturbance_mm) - y;
  const double above = y - (s_.length_max_mm - tick_.disturbance_mm);
  const double v = std::max(below, above);
  if (v <= 0.0) return out;
  out.value = s_.weight_slack_l1 * v + s_.weight_slack_l2 * v * v;
  const double dv = s_.weight_slack_l1 + 2.0 * s_.weight_slack_l2 * v;  // d/dv
  out.d1 = below > above ? -dv : dv;
  out.d2 = 2.0 * s_.weight_slack_l2;
  return out;
}

void MpcCondensedProblem::rollout(const double* x) const noexcept {
  const int M = moves_;
  if (cached_ && std::equal(x, x + M, x_cached_.begin())) return;
  std::copy(x, x + M, x_cached_.begin());
  cached_ = true;
  const int N = n_;
  const int m = grid_.delay_m;
  const double load = tick_.load_n;
  for (int k = 0; k < N; ++k) u_[static_cast<std::size_t>(k)] = command(x, k);
  auto u_at = [&](int j) { return j < 0 ? past_u(j) : u_[static_cast<std::size_t>(j)]; };
  double p = tick_.p0_kpa;
  double l = tick_.l0_mm;
  double c = tick_.creep0_mm;
  double lss_prev = model_.static_length_mm(p, load);
  p_[0] = p;
  y_[0] = grid_.output(l, c);
  std::fill(sp_.begin(), sp_.begin() + M, 0.0);
  std::fill(sy_.begin(), sy_.begin() + M, 0.0);
  std::fill(sl_.begin(), sl_.end(), 0.0);
  std::fill(sc_.begin(), sc_.end(), 0.0);
  std::fill(sl_prev_.begin(), sl_prev_.end(), 0.0);
  nz_[0] = 0;
  for (int k = 0; k < N; ++k) {
    const auto j = static_cast<std::size_t>(k);
    const int old_tick = k - m - 1;
    const int new_tick = k - m;
    const RegulatorRow r = grid_.regulator(p, u_at(old_tick), u_at(new_tick));
    row_[j] = r;
    // dp_{k+1}/dU = dp dp_k/dU + dold du_{k-m-1}/dU + dnew du_{k-m}/dU.
    const double* sp_k = &sp_[j * static_cast<std::size_t>(M)];
    double* sp_n = &sp_[(j + 1) * static_cast<std::size_t>(M)];
    for (int i = 0; i < M; ++i) sp_n[i] = r.dp * sp_k[i];
    if (grid_.split) add_command_weights(sp_n, old_tick, r.dold);
    add_command_weights(sp_n, new_tick, r.dnew);
    int nz = nz_[j];
    if (new_tick >= 0)
      nz = std::max(nz, std::min(M, blocking_.block[static_cast<std::size_t>(new_tick)] + 2));
    nz_[j + 1] = nz;
    p = r.value;
    const double lss = model_.static_length_mm(p, load);
    const double s1 = model_.static_slope_mm_per_kpa(p, load);
    p_[j + 1] = p;
    slope_[j + 1] = s1;
    curv_[j + 1] = model_.static_curvature_mm_per_kpa2(p, load);
    l = grid_.length.step(l, lss_prev, lss);
    c = grid_.creep.step(c, lss_prev, lss);
    lss_prev = lss;
    y_[j + 1] = grid_.output(l, c);
    double* sy_n = &sy_[(j + 1) * static_cast<std::size_t>(M)];
    for (int i = 0; i < M; ++i) {
      const double sls = s1 * sp_n[i];  // d l_ss(p_{k+1}) / dU
      sl_[i] = grid_.length.step(sl_[i], sl_prev_[i], sls);
      sc_[i] = grid_.creep.step(sc_[i], sl_prev_[i], sls);
      sl_prev_[i] = sls;
      sy_n[i] = grid_.output(sl_[i], sc_[i]);
    }
  }
}

void MpcCondensedProblem::bounds(double* x_l, double* x_u, double* g_l,
                                 double* g_u) const noexcept {
  for (int b = 0; b < moves_; ++b) {
    x_l[b] = s_.min_kpa;
    x_u[b] = s_.max_kpa;
    const double base = b == 0 ? tick_.u_prev_kpa : 0.0;
    g_l[b] = base - rate_step(b);
    g_u[b] = base + rate_step(b);
  }
}

double MpcCondensedProblem::f(const double* x) const noexcept {
  rollout(x);
  double f = 0.0;
  const double d = tick_.disturbance_mm;
  for (int k = 1; k <= n_; ++k) {
    const auto j = static_cast<std::size_t>(k);
    const double e = y_[j] + d - ref_[j - 1];
    f += s_.weight_tracking * e * e + soft(y_[j]).value;
  }
  double before = tick_.u_prev_kpa;
  for (int k = 0; k < n_; ++k) {
    const auto j = static_cast<std::size_t>(k);
    const double du = u_[j] - before;
    const double eu = u_[j] - u_ss_[j];
    f += w_du_ * du * du + s_.weight_u * eu * eu;
    before = u_[j];
  }
  return f;
}

void MpcCondensedProblem::grad_f(const double* x, double* g) const noexcept {
  rollout(x);
  const int M = moves_;
  std::fill(g, g + M, 0.0);
  const double d = tick_.disturbance_mm;
  for (int k = 1; k <= n_; ++k) {
    const auto j = static_cast<std::size_t>(k);
    const double mu = 2.0 * s_.weight_tracking * (y_[j] + d - ref_[j - 1]) + soft(y_[j]).d1;
    const double* sy = &sy_[j * static_cast<std::size_t>(M)];
    for (int i = 0; i < nz_[j]; ++i) g[i] += mu * sy[i];
  }
  double before = tick_.u_prev_kpa;
  for (int k = 0; k < n_; ++k) {
    const auto j = static_cast<std::size_t>(k);
    const double du = u_[j] - before;
    add_command_weights(g, k, 2.0 * w_du_ * du + 2.0 * s_.weight_u * (u_[j] - u_ss_[j]));
    add_command_weights(g, k - 1, -2.0 * w_du_ * du);
    before = u_[j];
  }
}

void MpcCondensedProblem::g(const double* x, double* out) const noexcept {
  for (int b = 0; b < moves_; ++b) out[b] = x[b] - (b >= 1 ? x[b - 1] : 0.0);
}

void MpcCondensedProblem::jac_values(const double*, double* v) const noexcept {
  int i = 0;
  for (int b = 0; b < moves_; ++b) {
    v[i++] = 1.0;
    if (b >= 1) v[i++] = -1.0;
  }
}

// The Hessian of f(U) = sum_k phi_k(y_k(U)) + (move terms), phi_k the tracking and soft-bound
// terms of y_k:
//   H = sum_k phi_k'' (dy_k/dU)(dy_k/dU)' + sum_k phi_k' d2y_k/dU2 + (move terms).
// The second sum by one backward sweep: y is linear in the static lengths l_ss(p_j), so
//   sum_k phi_k' d2y_k = sum_j beta_j d2 l_ss(p_j),  beta from the adjoint of the length lags;
//   d2 l_ss(p_j) = l_ss''(p_j) dp_j dp_j' + l_ss'(p_j) d2p_j;
//   sum_j gamma_j d2p_j = sum_k a_{k+1} T_k with a_j = gamma_j + (dp_{j+1}/dp_j) a_{j+1},
// T_k the second-order term of regulator row k in (p_k, u_old, u_new). The rate rows are linear:
// lambda does not enter.
void MpcCondensedProblem::hess_values(const double* x, double sigma, const double*,
                                      double* v) const noexcept {
  rollout(x);
  const int N = n_;
  const int M = moves_;
  const int m = grid_.delay_m;
  const double d = tick_.disturbance_mm;
  std::copy(h_moves_.begin(), h_moves_.end(), hess_.begin());
  double* H = hess_.data();
  auto at = [&](int r, int c) -> double& { return H[r * M + c]; };  // lower: r >= c
  double lam_l = 0.0, lam_c = 0.0, a_next = 0.0;
  for (int j = N; j >= 1; --j) {
    const auto js = static_cast<std::size_t>(j);
    const Soft sb = soft(y_[js]);
    const double e = y_[js] + d - ref_[js - 1];
    const double mu = 2.0 * s_.weight_tracking * e + sb.d1;
    const double omega = 2.0 * s_.weight_tracking + sb.d2;
    const double* sy = &sy_[js * static_cast<std::size_t>(M)];
    const double* sp = &sp_[js * static_cast<std::size_t>(M)];
    const int nz = nz_[js];
    // Adjoint of y = (1 - cf) l + cf c with l_j = b l_{j-1} + w0 l_ss(p_{j-1}) + w1 l_ss(p_j).
    const double ll = mu * (1.0 - grid_.cf) + grid_.length.a * lam_l;
    const double lc = mu * grid_.cf + grid_.creep.a * lam_c;
    const double beta = grid_.length.w1 * ll + grid_.length.w0 * lam_l + grid_.creep.w1 * lc +
                        grid_.creep.w0 * lam_c;
    lam_l = ll;
    lam_c = lc;
    const double curv = beta * curv_[js];
    for (int r = 0; r < nz; ++r)
      for (int c = 0; c <= r; ++c) at(r, c) += omega * sy[r] * sy[c] + curv * sp[r] * sp[c];
    const double a = beta * slope_[js] + (j < N ? row_[js].dp * a_next : 0.0);
    a_next = a;
    // a T_{j-1}: regulator row k = j - 1 in (p_k, u_{k-m-1}, u_{k-m}).
    const int k = j - 1;
    const auto ks = static_cast<std::size_t>(k);
    const RegulatorRow& rw = row_[ks];
    const double* spk = &sp_[ks * static_cast<std::size_t>(M)];
    const int nzk = nz_[ks];
    const Knots uo = grid_.split ? knots(k - m - 1) : Knots{};
    const Knots un = knots(k - m);
    // q = hpo du_old/dU + hpn du_new/dU (sparse), for the cross terms with dp_k/dU.
    Knots q;
    for (int i = 0; i < uo.count; ++i) q.add(uo.idx[i], rw.hpo * uo.w[i]);
    for (int i = 0; i < un.count; ++i) q.add(un.idx[i], rw.hpn * un.w[i]);
    for (int r = 0; r < nzk; ++r)
      for (int c = 0; c <= r; ++c) at(r, c) += a * rw.hpp * spk[r] * spk[c];
    for (int i = 0; i < q.count; ++i) {
      const int qi = q.idx[i];
      for (int r = 0; r < nzk; ++r) {  // a (sp q' + q sp'), lower triangle
        const double val = a * spk[r] * q.w[i];
        if (r >= qi) at(r, qi) += val;
        if (qi >= r) at(qi, r) += val;
      }
    }
    // a (hoo uo uo' + hon (uo un' + un uo') + hnn un un').
    auto add_pairs = [&](const Knots& s, const Knots& t, double h) {
      for (int i = 0; i < s.count; ++i)
        for (int jj = 0; jj < t.count; ++jj)
          if (s.idx[i] >= t.idx[jj]) at(s.idx[i], t.idx[jj]) += a * h * s.w[i] * t.w[jj];
    };
    add_pairs(uo, uo, rw.hoo);
    add_pairs(uo, un, rw.hon);
    add_pairs(un, uo, rw.hon);
    add_pairs(un, un, rw.hnn);
  }
  int i = 0;
  for (int r = 0; r < M; ++r)
    for (int c = 0; c <= r; ++c) v[i++] = sigma * at(r, c);
}

void MpcCondensedProblem::initial_guess(double* x) const noexcept {
  std::fill(x, x + moves_, std::clamp(tick_.u_prev_kpa, s_.min_kpa, s_.max_kpa));
}

void MpcCondensedProblem::make_feasible(double* x) const noexcept {
  double before = tick_.u_prev_kpa;
  for (int b = 0; b < moves_; ++b) {
    const double step = rate_step(b);
    x[b] = std::clamp(std::clamp(x[b], before - step, before + step), s_.min_kpa, s_.max_kpa);
    before = x[b];
  }
}

void MpcCondensedProblem::shift(double* x, double* z_l, double* z_u,
                                double* lambda) const noexcept {
  // In place: knot b reads ticks at or after its own, i.e. knots b and later.
  for (int b = 0; b < moves_; ++b) {
    const int t = std::min(blocking_.knot[static_cast<std::size_t>(b)] + 1, n_ - 1);
    const int from = blocking_.block[static_cast<std::size_t>(t)];
    x[b] = command(x, t);
    z_l[b] = z_l[from];
    z_u[b] = z_u[from];
    lambda[b] = lambda[from];
  }
}

void MpcCondensedProblem::plan(const double* x, double* u_kpa, double* p_kpa,
                               double* y_mm) const noexcept {
  rollout(x);
  for (int k = 0; k < n_; ++k) {
    const auto j = static_cast<std::size_t>(k);
    u_kpa[k] = u_[j];
    p_kpa[k] = p_[j + 1];
    y_mm[k] = y_[j + 1];
  }
}

}  // namespace pamctl::detail
