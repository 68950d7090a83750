#include "mpc_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace pamctl::detail {
namespace {
constexpr double kInf = 1e20;  // Ipopt's default nlp_upper_bound_inf is 1e19
}

MpcProblem::MpcProblem(const PlantModel& model, const MpcSettings& s) : MpcProgram(model, s) {
  const int delay_m = grid_.delay_m;
  const bool split = grid_.split;

  auto add = [&](int row, int col) {
    jac_row_.push_back(row);
    jac_col_.push_back(col);
  };
  const int N = n_;
  for (int k = 0; k < N; ++k) {  // regulator rows 0..N-1: g = p_{k+1} - P(p_k, u_old, u_new)
    add(k, ip(k + 1));
    if (k >= 1) add(k, ip(k));
    if (split && k - delay_m - 1 >= 0) add(k, iu(k - delay_m - 1));
    if (k - delay_m >= 0) add(k, iu(k - delay_m));
  }
  for (int k = 0; k < N; ++k) {  // fast rows N..2N-1: g = l_{k+1} - b l_k - (1-b) l_ss(p_{k+1})
    add(N + k, il(k + 1));
    if (k >= 1) add(N + k, il(k));
    add(N + k, ip(k + 1));
    if (k >= 1) add(N + k, ip(k));
  }
  for (int k = 0; k < N; ++k) {  // creep rows 2N..3N-1: same with c and b_c
    add(2 * N + k, ic(k + 1));
    if (k >= 1) add(2 * N + k, ic(k));
    add(2 * N + k, ip(k + 1));
    if (k >= 1) add(2 * N + k, ip(k));
  }
  for (int k = 0; k < N; ++k) {  // rate rows 3N..4N-1: g = u_k - u_{k-1}
    add(3 * N + k, iu(k));
    if (k >= 1) add(3 * N + k, iu(k - 1));
  }
  for (int k = 1; k <= N; ++k) {  // soft lower 4N..5N-1: len_k + s_k; soft upper 5N..6N-1
    add(4 * N + k - 1, il(k));
    add(4 * N + k - 1, ic(k));
    add(4 * N + k - 1, is(k));
    add(5 * N + k - 1, il(k));
    add(5 * N + k - 1, ic(k));
    add(5 * N + k - 1, is(k));
  }
  // Hessian, lower triangle: every pair once, positions looked up by (row, col).
  std::map<std::pair<int, int>, int> pos;
  auto addh = [&](int r, int c) {
    const std::pair<int, int> key{std::max(r, c), std::min(r, c)};
    if (pos.count(key)) return;
    pos[key] = static_cast<int>(hess_row_.size());
    hess_row_.push_back(key.first);
    hess_col_.push_back(key.second);
  };
  for (int k = 0; k < N; ++k) {
    addh(iu(k), iu(k));
    if (k >= 1) addh(iu(k), iu(k - 1));
  }
  for (int k = 1; k <= N; ++k) addh(ip(k), ip(k));
  for (int k = 1; k <= N; ++k) {
    addh(il(k), il(k));
    addh(ic(k), il(k));
    addh(ic(k), ic(k));
  }
  for (int k = 1; k <= N; ++k) addh(is(k), is(k));
  // Regulator rows: every pair of their variables (p_k, u_{k-m-1}, u_{k-m}), in the order of
  // RegulatorRow's second derivatives pp, po, pn, oo, on, nn; -1 where one is not a variable.
  auto regulator_pairs = [&](int k) {
    const int vp = k >= 1 ? ip(k) : -1;
    const int vo = (split && k - delay_m - 1 >= 0) ? iu(k - delay_m - 1) : -1;
    const int vn = k - delay_m >= 0 ? iu(k - delay_m) : -1;
    return std::array<std::array<int, 2>, 6>{
        {{vp, vp}, {vp, vo}, {vp, vn}, {vo, vo}, {vo, vn}, {vn, vn}}};
  };
  for (int k = 0; k < N; ++k)
    for (const auto& pr : regulator_pairs(k))
      if (pr[0] >= 0 && pr[1] >= 0) addh(pr[0], pr[1]);
  auto at = [&](int r, int c) { return pos.at({std::max(r, c), std::min(r, c)}); };
  for (int k = 0; k < N; ++k) {
    h_uu_.push_back(at(iu(k), iu(k)));
    h_uu1_.push_back(k >= 1 ? at(iu(k), iu(k - 1)) : -1);
  }
  for (int k = 1; k <= N; ++k) {
    h_pp_.push_back(at(ip(k), ip(k)));
    h_ll_.push_back(at(il(k), il(k)));
    h_cl_.push_back(at(ic(k), il(k)));
    h_cc_.push_back(at(ic(k), ic(k)));
    h_ss_.push_back(at(is(k), is(k)));
  }
  h_reg_.assign(static_cast<std::size_t>(N), {-1, -1, -1, -1, -1, -1});
  for (int k = 0; k < N; ++k) {
    const auto pairs = regulator_pairs(k);
    for (std::size_t q = 0; q < pairs.size(); ++q)
      if (pairs[q][0] >= 0 && pairs[q][1] >= 0)
        h_reg_[static_cast<std::size_t>(k)][q] = at(pairs[q][0], pairs[q][1]);
  }
}

RegulatorRow MpcProblem::regulator_row_at(const double* x, int k) const noexcept {
  auto u_at = [&](int j) { return j < 0 ? past_u(j) : x[iu(j)]; };
  const double p = k >= 1 ? x[ip(k)] : tick_.p0_kpa;
  return grid_.regulator(p, u_at(k - grid_.delay_m - 1), u_at(k - grid_.delay_m));
}

void MpcProblem::bounds(double* x_l, double* x_u, double* g_l, double* g_u) const noexcept {
  const int N = n_;
  for (int k = 0; k < N; ++k) {
    x_l[iu(k)] = s_.min_kpa;
    x_u[iu(k)] = s_.max_kpa;
  }
  for (int k = 1; k <= N; ++k) {
    for (int i : {ip(k), il(k), ic(k)}) {
      x_l[i] = -kInf;
      x_u[i] = kInf;
    }
    x_l[is(k)] = 0.0;
    x_u[is(k)] = kInf;
  }
  for (int k = 0; k < N; ++k) {
    g_l[k] = g_u[k] = 0.0;  // the known pressure and past commands enter g itself
    const double lss0 = model_.static_length_mm(tick_.p0_kpa, tick_.load_n);
    const double lrhs = k == 0 ? grid_.length.a * tick_.l0_mm + grid_.length.w0 * lss0 : 0.0;
    g_l[N + k] = g_u[N + k] = lrhs;
    const double crhs = k == 0 ? grid_.creep.a * tick_.creep0_mm + grid_.creep.w0 * lss0 : 0.0;
    g_l[2 * N + k] = g_u[2 * N + k] = crhs;
    const double r = s_.rate_kpa_per_s * s_.dt_s;
    const double base = k == 0 ? tick_.u_prev_kpa : 0.0;
    g_l[3 * N + k] = base - r;
    g_u[3 * N + k] = base + r;
    g_l[4 * N + k] = s_.length_min_mm - tick_.disturbance_mm;
    g_u[4 * N + k] = kInf;
    g_l[5 * N + k] = -kInf;
    g_u[5 * N + k] = s_.length_max_mm - tick_.disturbance_mm;
  }
}

double MpcProblem::f(const double* x) const noexcept {
  double f = 0.0;
  const double d = tick_.disturbance_mm;
  for (int k = 1; k <= n_; ++k) {
    const double e = length(x, k) + d - ref_[static_cast<std::size_t>(k - 1)];
    const double sk = x[is(k)];
    f += s_.weight_tracking * e * e + s_.weight_slack_l1 * sk + s_.weight_slack_l2 * sk * sk;
  }
  for (int k = 0; k < n_; ++k) {
    const double du = x[iu(k)] - (k == 0 ? tick_.u_prev_kpa : x[iu(k - 1)]);
    const double eu = x[iu(k)] - u_ss_[static_cast<std::size_t>(k)];
    f += w_du_ * du * du + s_.weight_u * eu * eu;
  }
  return f;
}

void MpcProblem::grad_f(const double* x, double* g) const noexcept {
  std::fill(g, g + n(), 0.0);
  const double d = tick_.disturbance_mm;
  for (int k = 1; k <= n_; ++k) {
    const double e = length(x, k) + d - ref_[static_cast<std::size_t>(k - 1)];
    g[il(k)] = 2.0 * s_.weight_tracking * e * (1.0 - grid_.cf);
    g[ic(k)] = 2.0 * s_.weight_tracking * e * grid_.cf;
    g[is(k)] = s_.weight_slack_l1 + 2.0 * s_.weight_slack_l2 * x[is(k)];
  }
  for (int k = 0; k < n_; ++k) {
    const double du = x[iu(k)] - (k == 0 ? tick_.u_prev_kpa : x[iu(k - 1)]);
    g[iu(k)] +=
        2.0 * w_du_ * du + 2.0 * s_.weight_u * (x[iu(k)] - u_ss_[static_cast<std::size_t>(k)]);
    if (k >= 1) g[iu(k - 1)] -= 2.0 * w_du_ * du;
  }
}

void MpcProblem::g(const double* x, double* out) const noexcept {
  const int N = n_;
  for (int k = 0; k < N; ++k) {
    out[k] = x[ip(k + 1)] - regulator_row_at(x, k).value;
    const double lss = model_.static_length_mm(x[ip(k + 1)], tick_.load_n);
    const double lss_start = k >= 1 ? model_.static_length_mm(x[ip(k)], tick_.load_n) : 0.0;
    double w = x[il(k + 1)] - grid_.length.w1 * lss;
    if (k >= 1) w -= grid_.length.a * x[il(k)] + grid_.length.w0 * lss_start;
    out[N + k] = w;
    double c = x[ic(k + 1)] - grid_.creep.w1 * lss;
    if (k >= 1) c -= grid_.creep.a * x[ic(k)] + grid_.creep.w0 * lss_start;
    out[2 * N + k] = c;
    out[3 * N + k] = x[iu(k)] - (k >= 1 ? x[iu(k - 1)] : 0.0);
    out[4 * N + k] = length(x, k + 1) + x[is(k + 1)];
    out[5 * N + k] = length(x, k + 1) - x[is(k + 1)];
  }
}

void MpcProblem::jac_values(const double* x, double* v) const noexcept {
  // Same order as the structure built in the constructor.
  int i = 0;
  const int N = n_;
  for (int k = 0; k < N; ++k) {
    const RegulatorRow r = regulator_row_at(x, k);
    v[i++] = 1.0;
    if (k >= 1) v[i++] = -r.dp;
    if (grid_.split && k - grid_.delay_m - 1 >= 0) v[i++] = -r.dold;
    if (k - grid_.delay_m >= 0) v[i++] = -r.dnew;
  }
  for (int k = 0; k < N; ++k) {
    v[i++] = 1.0;
    if (k >= 1) v[i++] = -grid_.length.a;
    v[i++] = -grid_.length.w1 * model_.static_slope_mm_per_kpa(x[ip(k + 1)], tick_.load_n);
    if (k >= 1) v[i++] = -grid_.length.w0 * model_.static_slope_mm_per_kpa(x[ip(k)], tick_.load_n);
  }
  for (int k = 0; k < N; ++k) {
    v[i++] = 1.0;
    if (k >= 1) v[i++] = -grid_.creep.a;
    v[i++] = -grid_.creep.w1 * model_.static_slope_mm_per_kpa(x[ip(k + 1)], tick_.load_n);
    if (k >= 1) v[i++] = -grid_.creep.w0 * model_.static_slope_mm_per_kpa(x[ip(k)], tick_.load_n);
  }
  for (int k = 0; k < N; ++k) {
    v[i++] = 1.0;
    if (k >= 1) v[i++] = -1.0;
  }
  for (int k = 1; k <= N; ++k) {
    v[i++] = 1.0 - grid_.cf;
    v[i++] = grid_.cf;
    v[i++] = 1.0;
    v[i++] = 1.0 - grid_.cf;
    v[i++] = grid_.cf;
    v[i++] = -1.0;
  }
}

void MpcProblem::hess_values(const double* x, double sigma, const double* lambda,
                             double* v) const noexcept {
  const int N = n_;
  std::fill(v, v + nnz_hess(), 0.0);
  for (int k = 0; k < N; ++k) {
    const double dd = (k + 1 < N) ? 2.0 : 1.0;  // u_k appears in du_k and du_{k+1}
    v[h_uu_[static_cast<std::size_t>(k)]] += sigma * (2.0 * w_du_ * dd + 2.0 * s_.weight_u);
    if (k >= 1) v[h_uu1_[static_cast<std::size_t>(k)]] += sigma * (-2.0 * w_du_);
  }
  const double q2 = sigma * 2.0 * s_.weight_tracking;
  for (int k = 1; k <= N; ++k) {
    const auto j = static_cast<std::size_t>(k - 1);
    // p_k ends length rows k-1 and starts rows k (k < N).
    double weight = lambda[N + k - 1] * grid_.length.w1 + lambda[2 * N + k - 1] * grid_.creep.w1;
    if (k < N) weight += lambda[N + k] * grid_.length.w0 + lambda[2 * N + k] * grid_.creep.w0;
    v[h_pp_[j]] += -weight * model_.static_curvature_mm_per_kpa2(x[ip(k)], tick_.load_n);
    v[h_ll_[j]] += q2 * (1.0 - grid_.cf) * (1.0 - grid_.cf);
    v[h_cl_[j]] += q2 * (1.0 - grid_.cf) * grid_.cf;
    v[h_cc_[j]] += q2 * grid_.cf * grid_.cf;
    v[h_ss_[j]] += sigma * 2.0 * s_.weight_slack_l2;
  }
  // Regulator rows g_k = p_{k+1} - P(...): the Lagrangian gets -lambda_k d2P.
  for (int k = 0; k < N; ++k) {
    const RegulatorRow r = regulator_row_at(x, k);
    const double lk = -lambda[k];
    const double h[6] = {r.hpp, r.hpo, r.hpn, r.hoo, r.hon, r.hnn};
    const std::array<int, 6>& at = h_reg_[static_cast<std::size_t>(k)];
    for (std::size_t q = 0; q < 6; ++q)
      if (at[q] >= 0) v[at[q]] += lk * h[q];
  }
}

void MpcProblem::complete_from_u(double* x) const noexcept {
  double p = tick_.p0_kpa;
  double l = tick_.l0_mm;
  double c = tick_.creep0_mm;
  double lss_prev = model_.static_length_mm(p, tick_.load_n);
  auto u_at = [&](int j) { return j < 0 ? past_u(j) : x[iu(j)]; };
  const double d = tick_.disturbance_mm;
  for (int k = 0; k < n_; ++k) {
    p = grid_.regulator(p, u_at(k - grid_.delay_m - 1), u_at(k - grid_.delay_m)).value;
    const double lss = model_.static_length_mm(p, tick_.load_n);
    l = grid_.length.step(l, lss_prev, lss);
    c = grid_.creep.step(c, lss_prev, lss);
    lss_prev = lss;
    x[ip(k + 1)] = p;
    x[il(k + 1)] = l;
    x[ic(k + 1)] = c;
    const double len = grid_.output(l, c);
    const double lo = (s_.length_min_mm - d) - len;
    const double hi = len - (s_.length_max_mm - d);
    x[is(k + 1)] = std::max({0.0, lo, hi}) + 1e-3;
  }
}

void MpcProblem::make_feasible(double* x) const noexcept {
  const double r = s_.rate_kpa_per_s * s_.dt_s;
  double prev = tick_.u_prev_kpa;
  for (int k = 0; k < n_; ++k) {
    double u = std::clamp(x[iu(k)], prev - r, prev + r);
    u = std::clamp(u, s_.min_kpa, s_.max_kpa);
    x[iu(k)] = u;
    prev = u;
  }
  complete_from_u(x);
}

void MpcProblem::shift(double* x, double* z_l, double* z_u, double* lambda) const noexcept {
  auto shift_block = [](double* v, int n) {
    for (int k = 0; k + 1 < n; ++k) v[k] = v[k + 1];
  };
  for (int b = 0; b < 5; ++b) {
    shift_block(x + b * n_, n_);
    shift_block(z_l + b * n_, n_);
    shift_block(z_u + b * n_, n_);
  }
  for (int b = 0; b < 6; ++b) shift_block(lambda + b * n_, n_);
}

void MpcProblem::plan(const double* x, double* u_kpa, double* p_kpa, double* y_mm) const noexcept {
  for (int k = 0; k < n_; ++k) {
    u_kpa[k] = x[iu(k)];
    p_kpa[k] = x[ip(k + 1)];
    y_mm[k] = length(x, k + 1);
  }
}

void MpcProblem::initial_guess(double* x) const noexcept {
  const double u = std::clamp(tick_.u_prev_kpa, s_.min_kpa, s_.max_kpa);
  for (int k = 0; k < n_; ++k) x[iu(k)] = u;
  complete_from_u(x);
}

void hysteresis_over_horizon(const PlantModel& model, const double* play_mm, double h_now_mm,
                             const double* plan_pressure_kpa, int plan_age, double load_n,
                             int horizon, double* h_mm) noexcept {
  double z[PlantModel::kMaxHysteresisElements];
  std::copy(play_mm, play_mm + PlantModel::kMaxHysteresisElements, z);
  for (int k = 0; k < horizon; ++k) {
    double h = h_now_mm;
    if (plan_pressure_kpa) {
      const double pk = plan_pressure_kpa[std::min(k + 1 + std::max(plan_age, 0), horizon - 1)];
      h = model.hysteresis_step_mm(z, model.static_length_mm(pk, load_n), pk);
    }
    h_mm[k] = h;
  }
}

}  // namespace pamctl::detail
