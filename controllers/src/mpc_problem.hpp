#pragma once
// The MPC's full nonlinear program (MpcSettings::condensed = false): the moves, pressures,
// length, creep and slack states as variables, the model as equality rows. Dimensions,
// sparsity, bounds, f, grad f, g, Jacobian and Hessian values in raw arrays (mpc_program.hpp);
// the tests check its derivatives by finite differences. Not installed; internal to pamctl.

#include <array>
#include <cstddef>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/plant_model.hpp>

#include "mpc_program.hpp"

namespace pamctl::detail {

/// The model's hysteresis term over the horizon, h[k] for l_{k+1} (k = 0 .. N-1), from the
/// play states `play_mm` now (copied, not changed) along the pressures of the last good plan:
/// `plan_pressure_kpa[j]` is that plan's p_{j+1}, solved `plan_age + 1` ticks ago (0: the last
/// tick), so l_{k+1} takes index k + 1 + plan_age, held at the plan's last pressure beyond its
/// end. Without a plan (nullptr) the term is held at `h_now_mm`. Real-time safe.
void hysteresis_over_horizon(const PlantModel& model, const double* play_mm, double h_now_mm,
                             const double* plan_pressure_kpa, int plan_age, double load_n,
                             int horizon, double* h_mm) noexcept;

class MpcProblem final : public MpcProgram {
 public:
  MpcProblem(const PlantModel& model, const MpcSettings& s);

  int n() const noexcept override { return 5 * n_; }
  int m() const noexcept override { return 6 * n_; }
  const std::vector<int>& jac_rows() const noexcept override { return jac_row_; }
  const std::vector<int>& jac_cols() const noexcept override { return jac_col_; }
  const std::vector<int>& hess_rows() const noexcept override { return hess_row_; }
  const std::vector<int>& hess_cols() const noexcept override { return hess_col_; }

  // Variable indices (k = 0 .. N-1 for u; 1 .. N for p, the fast length state l, the creep
  // state c and the slack s). Constraint blocks of N rows: regulator, fast length, creep,
  // rate, soft lower, soft upper.
  int iu(int k) const noexcept { return k; }
  int ip(int k) const noexcept { return n_ + k - 1; }
  int il(int k) const noexcept { return 2 * n_ + k - 1; }
  int ic(int k) const noexcept { return 3 * n_ + k - 1; }
  int is(int k) const noexcept { return 4 * n_ + k - 1; }
  /// The model length (1 - creep_fraction) l_k + creep_fraction c_k of x, k = 1 .. N.
  double length(const double* x, int k) const noexcept { return grid_.output(x[il(k)], x[ic(k)]); }

  void bounds(double* x_l, double* x_u, double* g_l, double* g_u) const noexcept override;
  double f(const double* x) const noexcept override;
  void grad_f(const double* x, double* g) const noexcept override;
  void g(const double* x, double* out) const noexcept override;
  void jac_values(const double* x, double* values) const noexcept override;
  void hess_values(const double* x, double sigma, const double* lambda,
                   double* values) const noexcept override;
  /// A feasible starting point: holds u = u_prev (clamped) and simulates p, l; s from bounds.
  void initial_guess(double* x) const noexcept override;
  /// Fills p and l from the u block of x (model rollout) and sets s to the violations.
  void complete_from_u(double* x) const noexcept;
  /// Moves the u block of x into the command bounds and the rate limit from u_prev (each u_k
  /// the nearest value reachable from u_{k-1}), then complete_from_u: a feasible point next to
  /// x. For a warm start whose plan was not applied.
  void make_feasible(double* x) const noexcept override;
  /// Every block of x and the multipliers one tick on, the last entry repeated.
  void shift(double* x, double* z_l, double* z_u, double* lambda) const noexcept override;
  void plan(const double* x, double* u_kpa, double* p_kpa, double* y_mm) const noexcept override;

 private:
  RegulatorRow regulator_row_at(const double* x, int k) const noexcept;
  // Hessian value positions: of (u_k, u_k), (u_k, u_{k-1}), (p_k, p_k), the length block, s_k
  // and, per regulator row, of its pairs pp, po, pn, oo, on, nn (-1: not a variable pair).
  std::vector<int> h_uu_, h_uu1_, h_pp_, h_ll_, h_cl_, h_cc_, h_ss_;
  std::vector<std::array<int, 6>> h_reg_;
  std::vector<int> jac_row_, jac_col_, hess_row_, hess_col_;
};

}  // namespace pamctl::detail
