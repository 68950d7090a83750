#pragma once
// What the MPC's Ipopt adapter (mpc.cpp) needs of a nonlinear program, in raw arrays: sizes,
// sparsity, bounds, f, grad f, g, Jacobian and Hessian values, starting points and the plan a
// solution holds. Two programs implement it (MpcSettings::condensed selects):
//   MpcProblem (mpc_problem.hpp): the full program, with pressure, length, creep and slack
//     states as variables and the model as equality rows (5N variables, 6N rows);
//   MpcCondensedProblem (mpc_condensed.hpp): the same optimum over the moves alone, with the
//     model rolled out inside f (N or fewer variables, one rate row per move).
// Not installed; internal to pamctl.

#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/plant_model.hpp>

#include "regulator_stage.hpp"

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

/// One regulator row p_{k+1} = P(p_k, u_old = u_{k-m-1}, u_new = u_{k-m}) and its first and
/// second derivatives (o: u_old, n: u_new).
struct RegulatorRow {
  double value, dp, dold, dnew, hpp, hpo, hpn, hoo, hon, hnn;
};

/// The model on the prediction grid, as both programs step it: the regulator's exact step
/// with the dead time m + phi grid steps (phi > 0: the step holds u_old for phi dt, then
/// u_new), and the first-order-hold weights of the fast length and creep lags.
struct MpcGrid {
  MpcGrid(const PlantModel& model, double dt_s);
  RegulatorRow regulator(double p, double u_old, double u_new) const noexcept;
  /// The model length (1 - cf) l + cf c of the fast length l and the creep state c (or of
  /// their derivatives).
  double output(double l, double c) const noexcept { return (1.0 - cf) * l + cf * c; }
  double k_fill, k_exhaust, blend_kpa;  // regulator rates and blend
  double h_old_s, h_new_s;              // the two stages of a split step
  // Length rows: x_{k+1} = a x_k + w0 l_ss(p_k) + w1 l_ss(p_{k+1}) (first-order hold), for
  // the fast length and the creep state.
  HoldWeights length, creep;
  double cf;    // creep fraction: y = (1 - cf) l + cf c
  int delay_m;  // whole grid steps of dead time
  bool split;   // the dead time has a fractional part: two u's per pressure step
};

/// A program: the model, settings and grid, and the data of the present tick; what differs
/// is virtual.
class MpcProgram {
 public:
  /// Validates both (ConfigError / ModelError).
  MpcProgram(const PlantModel& model, const MpcSettings& s);
  virtual ~MpcProgram() = default;

  virtual int n() const noexcept = 0;  ///< variables
  virtual int m() const noexcept = 0;  ///< constraint rows
  virtual const std::vector<int>& jac_rows() const noexcept = 0;
  virtual const std::vector<int>& jac_cols() const noexcept = 0;
  virtual const std::vector<int>& hess_rows() const noexcept = 0;  ///< lower triangle
  virtual const std::vector<int>& hess_cols() const noexcept = 0;
  int nnz_jac() const noexcept { return static_cast<int>(jac_rows().size()); }
  int nnz_hess() const noexcept { return static_cast<int>(hess_rows().size()); }
  int horizon() const noexcept { return n_; }

  /// Per-tick data; `past` is u_{-1}, u_{-2}, ... (past_needed() values), `reference` the
  /// preview r_1..r_N. Real-time safe (computes u_ss by bisection).
  void set_tick(const MpcTickData& d, const double* past, const double* reference) noexcept;
  /// Commands sent before now that the program needs: m + 1.
  int past_needed() const noexcept { return grid_.delay_m + 1; }

  virtual void bounds(double* x_l, double* x_u, double* g_l, double* g_u) const noexcept = 0;
  virtual double f(const double* x) const noexcept = 0;
  virtual void grad_f(const double* x, double* g) const noexcept = 0;
  virtual void g(const double* x, double* out) const noexcept = 0;
  virtual void jac_values(const double* x, double* values) const noexcept = 0;
  /// Lower triangle of sigma * hess f + sum_i lambda_i hess g_i, in hess_rows()' order.
  virtual void hess_values(const double* x, double sigma, const double* lambda,
                           double* values) const noexcept = 0;

  /// A feasible starting point holding the command at u_prev (clamped).
  virtual void initial_guess(double* x) const noexcept = 0;
  /// The nearest feasible point to x in the command bounds and rate limit from u_prev (and,
  /// for the full program, its states completed by a rollout).
  virtual void make_feasible(double* x) const noexcept = 0;
  /// The warm start of the next tick from this solution: moved one grid step on (its first
  /// move was applied), with the bound multipliers z_l, z_u and the row multipliers lambda.
  virtual void shift(double* x, double* z_l, double* z_u, double* lambda) const noexcept = 0;
  /// The plan x holds, per grid step k = 0 .. N-1: the command u_k, and the model's pressure
  /// p_{k+1} and length y_{k+1} (without disturbance and hysteresis term). Real-time safe.
  virtual void plan(const double* x, double* u_kpa, double* p_kpa, double* y_mm) const noexcept = 0;

  const MpcTickData& tick() const noexcept { return tick_; }
  const PlantModel& model() const noexcept { return model_; }
  const MpcSettings& settings() const noexcept { return s_; }

 protected:
  virtual void on_tick() noexcept {}    ///< set_tick() changed the data
  double past_u(int j) const noexcept;  ///< u_j for j < 0 (older than known: the oldest)
  PlantModel model_;
  MpcSettings s_;
  int n_;
  MpcGrid grid_;
  /// The weight of a command change over one grid step: weight_du (0.1 s / dt_s)^2, the same
  /// cost per unit of command rate on any grid (MpcSettings::weight_du).
  double w_du_;
  MpcTickData tick_;
  std::vector<double> past_;  // u_{-1}, u_{-2}, ...
  std::vector<double> ref_;   // r_1..r_N
  std::vector<double> u_ss_;  // steady-state pressure for r_k - d
};

/// The moves of the condensed program: the command at tick k is u_k = w_k U_{b_k} +
/// (1 - w_k) U_{b_k + 1}, linear between knots t_0 = 0 < t_1 < ... < t_{M-1} and held after
/// the last. M = N puts a knot on every tick (u_k = U_k, the full program's moves); fewer
/// knots block the moves, spaced quadratically (t_b ~ (N - 1) (b / (M - 1))^2) so that the
/// near future, which the next solves revise, keeps fine steps while the far horizon costs
/// few variables. Piecewise linear (not constant) blocks keep the rate limit exact: the
/// command moves at (U_b - U_{b-1}) / (t_b - t_{b-1}) per tick in between.
struct MoveBlocking {
  MoveBlocking(int horizon, int knots);
  int moves() const noexcept { return static_cast<int>(knot.size()); }
  std::vector<int> knot;       ///< t_b, b = 0 .. M-1
  std::vector<int> block;      ///< b_k, k = 0 .. N-1 (the knot at or before k)
  std::vector<double> weight;  ///< w_k (1 on a knot and after the last)
};

}  // namespace pamctl::detail
