#pragma once
// The MPC's condensed program (MpcSettings::condensed = true, the default): the full
// program's optimum over the moves alone. The pressures, lengths and creep states are not
// variables but the model's rollout from the moves (single shooting), so the dead time's
// shifted rows and the linear length rows vanish; the soft length bounds' slacks are
// eliminated at their optimum, s_k = max(0, l_min - d - y_k, y_k - (l_max - d)), which the
// full program's slack rows reach at every solution, so both programs have the same minimisers.
// What is left: M <= N moves (MoveBlocking), M linear rate rows, and a dense M x M Hessian,
// exact: the Gauss-Newton part from the first-order sensitivities plus the curvature of the
// rollout by one adjoint sweep (derivation in docs/controllers.md). Not installed.

#include <vector>

#include "mpc_program.hpp"

namespace pamctl::detail {

class MpcCondensedProblem final : public MpcProgram {
 public:
  MpcCondensedProblem(const PlantModel& model, const MpcSettings& s);

  int n() const noexcept override { return moves_; }
  int m() const noexcept override { return moves_; }
  const std::vector<int>& jac_rows() const noexcept override { return jac_row_; }
  const std::vector<int>& jac_cols() const noexcept override { return jac_col_; }
  const std::vector<int>& hess_rows() const noexcept override { return hess_row_; }
  const std::vector<int>& hess_cols() const noexcept override { return hess_col_; }
  const MoveBlocking& blocking() const noexcept { return blocking_; }

  void bounds(double* x_l, double* x_u, double* g_l, double* g_u) const noexcept override;
  double f(const double* x) const noexcept override;
  void grad_f(const double* x, double* g) const noexcept override;
  /// Rate rows: U_0 - u_prev, then U_b - U_{b-1} (the bounds hold u_prev and the limits).
  void g(const double* x, double* out) const noexcept override;
  void jac_values(const double* x, double* values) const noexcept override;
  void hess_values(const double* x, double sigma, const double* lambda,
                   double* values) const noexcept override;
  void initial_guess(double* x) const noexcept override;
  /// Each knot the nearest value reachable from the one before, within the command bounds.
  void make_feasible(double* x) const noexcept override;
  /// Knot b takes the old plan's command and multipliers one tick after it, t_b + 1.
  void shift(double* x, double* z_l, double* z_u, double* lambda) const noexcept override;
  void plan(const double* x, double* u_kpa, double* p_kpa, double* y_mm) const noexcept override;

 private:
  /// The knots one tick's command depends on: u_k = sum_i w[i] U_{idx[i]}.
  struct Knots {
    int count = 0;
    int idx[4] = {0, 0, 0, 0};
    double w[4] = {0.0, 0.0, 0.0, 0.0};
    void add(int i, double v) noexcept;  ///< w of knot i += v (a new entry if absent)
  };
  Knots knots(int k) const noexcept;  ///< of tick k (none for k < 0)
  void on_tick() noexcept override { cached_ = false; }
  /// The rollout of the moves x and its first-order sensitivities, kept for the last x (Ipopt
  /// asks f, grad f and the Hessian at the same point).
  void rollout(const double* x) const noexcept;
  /// u_k from the knots (k < 0: the commands already sent).
  double command(const double* x, int k) const noexcept;
  /// v += c du_k/dU (the one or two knots tick k interpolates).
  void add_command_weights(double* v, int k, double c) const noexcept;
  /// The soft-bound penalty of length y and its first two derivatives.
  struct Soft {
    double value = 0.0, d1 = 0.0, d2 = 0.0;
  };
  Soft soft(double y) const noexcept;
  /// The rate limit over knot b's interval [kPa].
  double rate_step(int b) const noexcept;

  MoveBlocking blocking_;
  int moves_;
  std::vector<int> jac_row_, jac_col_, hess_row_, hess_col_;
  std::vector<double> h_moves_;  // the move terms' constant Hessian, dense M x M
  // Rollout at the cached point: per tick k = 0 .. N, the command u_k (k < N), pressure p_k,
  // length y_k, static slope and curvature at p_k, regulator row k (k < N), and dense rows of
  // dp_k/dU and dy_k/dU with their nonzero prefix length (the knots before the dead time).
  mutable bool cached_ = false;
  mutable std::vector<double> x_cached_;
  mutable std::vector<double> u_, p_, y_, slope_, curv_;
  mutable std::vector<RegulatorRow> row_;
  mutable std::vector<double> sp_, sy_;
  mutable std::vector<int> nz_;
  // Scratch of the sweeps: the length and creep sensitivities, d l_ss / dU a step before, the
  // dense Hessian.
  mutable std::vector<double> sl_, sc_, sl_prev_, hess_;
};

}  // namespace pamctl::detail
