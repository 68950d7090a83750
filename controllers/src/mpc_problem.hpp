#pragma once
// The MPC's nonlinear program without Ipopt: dimensions, sparsity, bounds, f, grad f, g,
// Jacobian and Hessian values in raw arrays. The Ipopt adapter (mpc.cpp) forwards to it; the
// tests check its derivatives by finite differences. Not installed; internal to pamctl.

#include <array>
#include <cstddef>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/plant_model.hpp>

namespace pamctl::detail {

/// The per-tick data of the program.
struct MpcTickData {
  double p0_kpa = 0.0;          ///< measured pressure now
  double l0_mm = 100.0;         ///< model fast length state now (without disturbance)
  double creep0_mm = 100.0;     ///< model creep length state now
  double disturbance_mm = 0.0;  ///< d
  double load_n = 1.9;          ///< F
  double u_prev_kpa = 0.0;      ///< last command sent (u_{-1})
};

/// The model's hysteresis term over the horizon, h[k] for l_{k+1} (k = 0 .. N-1), from the
/// play states `play_mm` now (copied, not changed) along the pressures of the last good plan:
/// `plan_pressure_kpa[j]` is that plan's p_{j+1}, solved `plan_age + 1` ticks ago (0: the last
/// tick), so l_{k+1} takes index k + 1 + plan_age, held at the plan's last pressure beyond its
/// end. Without a plan (nullptr) the term is held at `h_now_mm`. Real-time safe.
void hysteresis_over_horizon(const PlantModel& model, const double* play_mm, double h_now_mm,
                             const double* plan_pressure_kpa, int plan_age, double load_n,
                             int horizon, double* h_mm) noexcept;

class MpcProblem {
 public:
  MpcProblem(const PlantModel& model, const MpcSettings& s);

  int n() const noexcept { return 5 * n_; }
  int m() const noexcept { return 6 * n_; }
  int horizon() const noexcept { return n_; }
  int nnz_jac() const noexcept { return static_cast<int>(jac_row_.size()); }
  int nnz_hess() const noexcept { return static_cast<int>(hess_row_.size()); }
  const std::vector<int>& jac_rows() const noexcept { return jac_row_; }
  const std::vector<int>& jac_cols() const noexcept { return jac_col_; }
  const std::vector<int>& hess_rows() const noexcept { return hess_row_; }
  const std::vector<int>& hess_cols() const noexcept { return hess_col_; }

  // Variable indices (k = 0 .. N-1 for u; 1 .. N for p, the fast length state l, the creep
  // state c and the slack s). Constraint blocks of N rows: regulator, fast length, creep,
  // rate, soft lower, soft upper.
  int iu(int k) const noexcept { return k; }
  int ip(int k) const noexcept { return n_ + k - 1; }
  int il(int k) const noexcept { return 2 * n_ + k - 1; }
  int ic(int k) const noexcept { return 3 * n_ + k - 1; }
  int is(int k) const noexcept { return 4 * n_ + k - 1; }
  /// The model length (1 - creep_fraction) l_k + creep_fraction c_k of x, k = 1 .. N.
  double length(const double* x, int k) const noexcept {
    return (1.0 - cf_) * x[il(k)] + cf_ * x[ic(k)];
  }

  /// Per-tick data; `past` is u_{-1}, u_{-2}, ... (delay_ticks() + 1 values), `reference` the
  /// preview r_1..r_N. Real-time safe (computes u_ss by bisection).
  void set_tick(const MpcTickData& d, const double* past, const double* reference) noexcept;
  /// Commands sent before now that the program needs: m + 1.
  int past_needed() const noexcept { return delay_m_ + 1; }

  void bounds(double* x_l, double* x_u, double* g_l, double* g_u) const noexcept;
  double f(const double* x) const noexcept;
  void grad_f(const double* x, double* g) const noexcept;
  void g(const double* x, double* out) const noexcept;
  void jac_values(const double* x, double* values) const noexcept;
  void hess_values(const double* x, double sigma, const double* lambda,
                   double* values) const noexcept;
  /// A feasible starting point: holds u = u_prev (clamped) and simulates p, l; s from bounds.
  void initial_guess(double* x) const noexcept;
  /// Fills p and l from the u block of x (model rollout) and sets s to the violations.
  void complete_from_u(double* x) const noexcept;
  /// Moves the u block of x into the command bounds and the rate limit from u_prev (each u_k
  /// the nearest value reachable from u_{k-1}), then complete_from_u: a feasible point next to
  /// x. For a warm start whose plan was not applied.
  void make_feasible(double* x) const noexcept;

  const MpcTickData& tick() const noexcept { return tick_; }
  const PlantModel& model() const noexcept { return model_; }
  const MpcSettings& settings() const noexcept { return s_; }

 private:
  // Regulator row k: p_{k+1} = P(p_k, u_old = u_{k-m-1}, u_new = u_{k-m}) and its first and
  // second derivatives (o: u_old, n: u_new).
  struct RegulatorRow {
    double value, dp, dold, dnew, hpp, hpo, hpn, hoo, hon, hnn;
  };
  RegulatorRow regulator_row(double p, double u_old, double u_new) const noexcept;
  RegulatorRow regulator_row_at(const double* x, int k) const noexcept;
  double past_u(int j) const noexcept;  // u_j for j < 0
  PlantModel model_;
  MpcSettings s_;
  int n_;
  double k_fill_, k_exhaust_, blend_kpa_, h_old_s_, h_new_s_;  // regulator
  // Length rows: x_{k+1} = b x_k + w0 l_ss(p_k) + w1 l_ss(p_{k+1}) (first-order hold).
  double b_l_, b_c_, cf_, w0_l_, w1_l_, w0_c_, w1_c_;
  int delay_m_;
  bool split_;  // the dead time has a fractional part: two u's per pressure step
  // Hessian value positions: of (u_k, u_k), (u_k, u_{k-1}), (p_k, p_k), the length block, s_k
  // and, per regulator row, of its pairs pp, po, pn, oo, on, nn (-1: not a variable pair).
  std::vector<int> h_uu_, h_uu1_, h_pp_, h_ll_, h_cl_, h_cc_, h_ss_;
  std::vector<std::array<int, 6>> h_reg_;
  MpcTickData tick_;
  std::vector<double> past_;  // u_{-1}, u_{-2}, ...
  std::vector<double> ref_;   // r_1..r_N
  std::vector<double> u_ss_;  // steady-state pressure for r_k - d
  std::vector<int> jac_row_, jac_col_, hess_row_, hess_col_;
};

}  // namespace pamctl::detail
