#pragma once
/// @file
/// Model predictive length control with Ipopt (3.11, MUMPS), on the identified grey-box model
/// (plant_model.hpp). Ipopt stays behind a pimpl: this header needs only the standard library.
///
/// Problem at each tick (horizon N, period dt):
///   min  sum_k q (y_k + d - r_k)^2 + w_du (0.1 s/dt)^2 sum_k (u_k - u_{k-1})^2
///        + w_u sum_k (u_k - u_ss,k)^2
///        + sum_k (rho1 s_k + rho2 s_k^2)
///   s.t. p_{k+1} = a p_k + (a1 - a) u_{k-m-1} + (1 - a1) u_{k-m}   (regulator, exact ZOH with
///                                                  dead time (m + phi) dt, a1 = a^(1 - phi))
///        l_{k+1} = b l_k + (1 - b) l_ss(p_{k+1}, F)                 (fast length)
///        c_{k+1} = b_c c_k + (1 - b_c) l_ss(p_{k+1}, F)             (creep)
///        y_k = (1 - creep_fraction) l_k + creep_fraction c_k        (model length)
///        0 <= u_k <= 300 kPa, |u_k - u_{k-1}| <= rate * dt           (hard)
///        l_min - d <= y_k + s_k,  y_k - s_k <= l_max - d,  s_k >= 0  (soft length bounds)
/// with r_k the reference preview, d the output disturbance (estimated length minus the
/// model's length, filtered: offset-free action), u_ss,k the steady-state pressure for r_k - d
/// and u_{j<0} the commands already sent (dead-time compensation: the next m ticks of
/// pressure are already decided). With the model's hysteresis term (plant_model.hpp), r_k is
/// the reference minus the term h_k along the last good plan's pressures, and d leaves out the
/// present term (docs/controllers.md).
///
/// Two programs solve it with the same minimisers (MpcSettings::condensed): the condensed one
/// (default) has the moves as its only variables (M <= N knots, linear in between:
/// MpcSettings::move_blocks), rolls p, l, c out from them inside the cost and eliminates s_k at
/// its optimum, max(0, l_min - d - y_k, y_k - l_max + d); the full one has u, p, l, c and s as
/// variables and the model as equality rows (docs/controllers.md).
///
/// Ipopt usage (facts measured on 3.11.9): one IpoptApplication per controller, ReOptimizeTNLP
/// each tick with the same structure; exact Jacobian and Hessian (hand-written, checked
/// against finite differences in the tests); warm start from the shifted previous primal and
/// all multipliers (warm_start_init_point=yes, bound pushes 1e-6, mu_init = warm_mu_init,
/// mu_strategy=monotone); mumps_mem_percent=5, print_level=0, sb=yes; a steady_clock deadline
/// checked in intermediate_callback (3.11 never resets max_cpu_time between re-solves); on
/// failure or deadline the shifted previous plan. A solve that ran out of budget (deadline or
/// max_iter) is continued on the next tick from Ipopt's last iterate (made feasible, at its
/// barrier level), so a budget below one cold solve spreads it over a few ticks; any other
/// failure makes the next solve cold. One process-wide mutex around solves (MUMPS is not
/// thread-safe).
///
/// Real-time note: our own code in update() does not allocate (every buffer is sized in the
/// constructor), but Ipopt allocates internally during each solve; this controller is
/// therefore bounded in time by its deadline, not allocation-free.

#include <cstddef>
#include <limits>
#include <memory>
#include <string_view>
#include <vector>

#include <pamctl/controllers/command_limits.hpp>
#include <pamctl/controllers/controller.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/fields.hpp>

namespace pamctl {

/// MPC settings. Weights are in the units of the cost terms (1/mm^2, 1/kPa^2).
struct MpcSettings {
  int horizon = 20;  ///< N: prediction and control horizon [ticks]
  /// Prediction grid step and solve period [s]. A loop may call update() faster, at a whole
  /// fraction of it (a 100 Hz loop with the 0.1 s grid): the program is then solved once per
  /// grid step and its first move held in between (multi-rate; docs/controllers.md).
  double dt_s = 0.1;
  double weight_tracking = 1.0;  ///< q [1/mm^2]
  /// w_du [1/kPa^2] for a change over a 0.1 s step (kWeightDuStepS). On a grid step dt_s the
  /// program weighs each change by w_du (0.1 s / dt_s)^2: the same cost per unit of command
  /// rate on any grid, so the preset holds on finer grids (docs/controllers.md).
  double weight_du = 2e-4;
  static constexpr double kWeightDuStepS = 0.1;  ///< the grid step weight_du is given for [s]
  double weight_u = 1e-5;          ///< w_u [1/kPa^2], towards the steady-state pressure
  double weight_slack_l1 = 10.0;   ///< rho1 [1/mm]
  double weight_slack_l2 = 100.0;  ///< rho2 [1/mm^2]
  double min_kpa = 0.0;            ///< hard lower command bound [kPa]
  double max_kpa = 300.0;          ///< hard upper command bound [kPa]
  double rate_kpa_per_s = 500.0;   ///< hard |du|/dt bound [kPa/s] (the regulator's own limit)
  double length_min_mm = 80.0;     ///< soft lower length bound [mm]
  double length_max_mm = 102.0;    ///< soft upper length bound [mm]
  /// Output-disturbance observer gain per tick, (0, 1]: 1 takes the estimate minus the model
  /// each tick (best on the simulator with the truth and the LSTM estimate, see
  /// docs/controllers.md).
  double disturbance_gain = 1.0;
  double nominal_load_n = 1.9;  ///< load used when the input's load is NaN [N]
  double deadline_ms = 50.0;    ///< wall-clock budget per solve [ms]
  int max_iter = 100;           ///< Ipopt max_iter
  double tol = 1e-5;            ///< Ipopt tol (1e-6 costs a third iteration per tick here)
  /// Barrier parameter a warm solve starts from. The previous solution's multipliers sit at its
  /// final mu (about tol / 10), so restarting at 1e-4 walks the central path back and costs a
  /// third iteration per tick; 1e-6 keeps the warm start where it ended (docs/controllers.md).
  double warm_mu_init = 1e-6;
  /// Reference rate limit [mm/s] (infinity: off), as PidGains::reference_rate_mm_per_s: the
  /// MPC tracks a copy of the reference and its preview whose slope is limited, so a step
  /// becomes a ramp (no venting or filling flat out into the braid's hysteresis) while slower
  /// references (the triangle, smooth random) pass unchanged. Metrics still compare with the
  /// unshaped reference.
  double reference_rate_mm_per_s = std::numeric_limits<double>::infinity();
  /// Solve the condensed program (the moves alone, the model rolled out inside the cost; the
  /// default) or the full one (pressures, lengths and slacks as variables, the model as
  /// equality rows: the baseline of bench_mpc). Both have the same minimisers.
  bool condensed = true;
  /// Free moves over the horizon, linear in between (condensed program only): 0 puts one on
  /// every grid step; fewer, spaced quadratically, give long horizons on fine grids few
  /// variables (docs/controllers.md). At most horizon.
  int move_blocks = 0;

  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = MpcSettings;
    return field_list<S>(
        "MpcSettings", RangeNotation::kEllipsis,
        field("horizon", &S::horizon, "ticks", "N: prediction and control horizon").min(2).max(200),
        field("dt_s", &S::dt_s, "s", "prediction grid step and solve period").above(0.0).max(10.0),
        field("weight_tracking", &S::weight_tracking, "", "q [1/mm^2]").above(0.0),
        field("weight_du", &S::weight_du, "", "w_du [1/kPa^2] for a change over 0.1 s").min(0.0),
        field("weight_u", &S::weight_u, "", "w_u [1/kPa^2], towards the steady-state pressure")
            .min(0.0),
        field("weight_slack_l1", &S::weight_slack_l1, "", "rho1 [1/mm]").min(0.0),
        field("weight_slack_l2", &S::weight_slack_l2, "", "rho2 [1/mm^2]").above(0.0),
        // command_limits.hpp; hard constraints of the program, so the rate limit is finite
        min_command_field(&S::min_kpa), max_command_field(&S::max_kpa),
        command_rate_field("rate_kpa_per_s", &S::rate_kpa_per_s),
        field("length_min_mm", &S::length_min_mm, "mm", "soft lower length bound"),
        field("length_max_mm", &S::length_max_mm, "mm", "soft upper length bound")
            .above([](const S& s) { return s.length_min_mm; }, "length_min_mm"),
        field("disturbance_gain", &S::disturbance_gain, "", "output-disturbance observer gain")
            .above(0.0)
            .max(1.0),
        field("nominal_load_n", &S::nominal_load_n, "N", "load used when the input's load is NaN")
            .min(0.0),
        field("deadline_ms", &S::deadline_ms, "ms", "wall-clock budget per solve").above(0.0),
        field("max_iter", &S::max_iter, "", "Ipopt max_iter").min(1),
        field("tol", &S::tol, "", "Ipopt tol").above(0.0),
        field("warm_mu_init", &S::warm_mu_init, "", "barrier parameter a warm solve starts from")
            .above(0.0)
            .max(1.0),
        reference_rate_field(&S::reference_rate_mm_per_s),
        field("condensed", &S::condensed, "", "solve the condensed program (false: the full one)"),
        field("move_blocks", &S::move_blocks, "", "free moves over the horizon (0: every step)")
            .min(0)
            .max(
                +[](const S& s) { return static_cast<double>(s.horizon); }, "horizon"));
  }
  /// Throws ConfigError naming the field: 2 <= horizon <= 200, 0 < dt_s <= 10, weights >= 0
  /// (tracking > 0), min_kpa < max_kpa, rate > 0, length_min_mm < length_max_mm,
  /// 0 < disturbance_gain <= 1, deadline_ms > 0, max_iter >= 1, tol > 0, 0 < warm_mu_init <= 1,
  /// reference_rate_mm_per_s > 0 (infinity allowed).
  void validate() const;
  /// Settings used with PlantModel::simulated_rig() on the rig simulator at 10 Hz.
  static MpcSettings simulated_rig();
};

/// Statistics of the last solve.
struct MpcSolveInfo {
  int iterations = 0;         ///< Ipopt iterations
  int ipopt_status = 0;       ///< Ipopt's ApplicationReturnStatus as an int
  double solve_ms = 0.0;      ///< wall-clock time of the solve [ms]
  double objective = 0.0;     ///< optimal cost
  bool warm = false;          ///< started from the shifted previous solution
  double disturbance_mm = 0;  ///< output-disturbance estimate used [mm]
};

/// The MPC controller. Construction builds the Ipopt application and all buffers.
class MpcController final : public Controller {
 public:
  /// Throws ConfigError / ModelError for invalid settings or model.
  MpcController(const PlantModel& model, const MpcSettings& settings = {});
  ~MpcController() override;
  MpcController(const MpcController&) = delete;
  MpcController& operator=(const MpcController&) = delete;

  /// One tick: updates the disturbance estimate, solves (warm), returns the first move.
  /// `in.dt_s` is the loop period: settings().dt_s or a whole fraction of it. Calls between
  /// two grid steps return the held move with the last solve's status and solve_ms 0; the
  /// preview is read at the grid (entry (k + 1) dt_s / in.dt_s - 1 for r_{k+1}), so it should
  /// hold horizon * dt_s / in.dt_s entries. Statuses: kOk, kSaturated (at a hard bound),
  /// kDeadlineMissed / kSolverFailed (the shifted previous plan was used; NaN command once
  /// the plan is exhausted), kInvalidInput.
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  /// Bumpless: past commands set to `initial_command_kpa`, next solve is cold.
  void reset(double initial_command_kpa = 0.0) noexcept override;
  std::string_view kind() const noexcept override { return "mpc"; }
  /// horizon x dt_s / loop_dt_s: the whole horizon at the loop's period.
  std::size_t preview_ticks(double loop_dt_s) const noexcept override;
  /// [settings().min_kpa, settings().max_kpa], the program's hard command bounds.
  CommandRange command_range() const noexcept override;

  const MpcSettings& settings() const noexcept;
  /// The planned commands of the last successful solve (N values) [kPa].
  const std::vector<double>& plan_kpa() const noexcept;
  /// The predicted lengths l_1..l_N of the last successful solve, disturbance and hysteresis
  /// term included [mm].
  const std::vector<double>& predicted_length_mm() const noexcept;
  const MpcSolveInfo& last_solve() const noexcept;
  /// Forces the next solve to start cold (as the first one), for benchmarks.
  void forget_warm_start() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pamctl
