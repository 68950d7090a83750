#include <pamctl/controllers/mpc.hpp>

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <string>

#include <pamctl/error.hpp>

#include "mpc_problem.hpp"
#include "regulator_stage.hpp"

namespace pamctl {
namespace {

using Clock = std::chrono::steady_clock;
using Ipopt::Index;
using Ipopt::Number;

// MUMPS (sequential) keeps global state: one solve at a time in the whole process.
std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}

// Loop ticks per grid step: dt_s over the loop period (a bad loop period counts as dt_s).
long grid_stride(const MpcSettings& s, double loop_dt_s) noexcept {
  const double ratio = std::isfinite(loop_dt_s) && loop_dt_s > 0.0 ? s.dt_s / loop_dt_s : 1.0;
  return std::lround(std::clamp(ratio, 1.0, 1e4));
}

// Shifts a per-tick block one step forward in time, repeating the last entry.
void shift_block(double* v, int n) noexcept {
  for (int k = 0; k + 1 < n; ++k) v[k] = v[k + 1];
}

// The Ipopt view of MpcProblem, with the warm-start storage.
class MpcNlp final : public Ipopt::TNLP {
 public:
  explicit MpcNlp(detail::MpcProblem& problem)
      : p_(problem),
        x_(static_cast<std::size_t>(problem.n())),
        z_l_(static_cast<std::size_t>(problem.n())),
        z_u_(static_cast<std::size_t>(problem.n())),
        lambda_(static_cast<std::size_t>(problem.m())),
        x_out_(static_cast<std::size_t>(problem.n())) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = p_.n();
    m = p_.m();
    nnz_jac_g = p_.nnz_jac();
    nnz_h_lag = p_.nnz_hess();
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    p_.bounds(x_l, x_u, g_l, g_u);
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    if (init_x) std::copy(x_.begin(), x_.begin() + n, x);
    if (init_z) {
      std::copy(z_l_.begin(), z_l_.begin() + n, z_L);
      std::copy(z_u_.begin(), z_u_.begin() + n, z_U);
    }
    if (init_lambda) std::copy(lambda_.begin(), lambda_.begin() + m, lambda);
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& obj) override {
    obj = p_.f(x);
    return std::isfinite(obj);
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    p_.grad_f(x, g);
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    p_.g(x, g);
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index nele, Index* rows, Index* cols,
                  Number* values) override {
    if (values == nullptr) {
      for (Index i = 0; i < nele; ++i) {
        rows[i] = p_.jac_rows()[static_cast<std::size_t>(i)];
        cols[i] = p_.jac_cols()[static_cast<std::size_t>(i)];
      }
    } else {
      p_.jac_values(x, values);
    }
    return true;
  }
  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index nele, Index* rows, Index* cols, Number* values) override {
    if (values == nullptr) {
      for (Index i = 0; i < nele; ++i) {
        rows[i] = p_.hess_rows()[static_cast<std::size_t>(i)];
        cols[i] = p_.hess_cols()[static_cast<std::size_t>(i)];
      }
    } else {
      p_.hess_values(x, obj_factor, lambda, values);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    std::copy(x, x + n, x_out_.begin());
    std::copy(z_L, z_L + n, z_l_.begin());
    std::copy(z_U, z_U + n, z_u_.begin());
    std::copy(lambda, lambda + m, lambda_.begin());
    objective_ = obj_value;
    finalized_ = true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number mu,
                             Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    mu_ = mu;
    return Clock::now() < deadline_;  // false: Ipopt stops with User_Requested_Stop
  }

  // Warm start from the previous solution, shifted one tick: its first move was applied.
  void shift_warm_start() noexcept {
    x_ = x_out_;
    const int N = p_.horizon();
    for (int b = 0; b < 5; ++b) {
      shift_block(x_.data() + b * N, N);
      shift_block(z_l_.data() + b * N, N);
      shift_block(z_u_.data() + b * N, N);
    }
    for (int b = 0; b < 6; ++b) shift_block(lambda_.data() + b * N, N);
  }
  // Warm start from an interrupted solve's iterate, which was never applied (the fallback
  // was): not shifted, since the rig did not move along it, and moved to the nearest feasible
  // point, since its first move may break the rate limit from the command actually sent and
  // its states start from a pressure the rig does not have. (Shifted and unprojected, every
  // such solve began 50 kPa infeasible and spent its budget on feasibility alone.)
  void resume_warm_start() noexcept {
    x_ = x_out_;
    p_.make_feasible(x_.data());
  }
  void cold_start() noexcept {
    p_.initial_guess(x_.data());
    std::fill(z_l_.begin(), z_l_.end(), 0.0);
    std::fill(z_u_.begin(), z_u_.end(), 0.0);
    std::fill(lambda_.begin(), lambda_.end(), 0.0);
  }

  detail::MpcProblem& p_;
  std::vector<double> x_, z_l_, z_u_, lambda_;  // starting point of the next solve
  std::vector<double> x_out_;                   // last solution
  double objective_ = 0.0;
  int iterations_ = 0;
  double mu_ = 0.0;         // barrier parameter at the last iteration
  bool finalized_ = false;  // Ipopt handed back its last iterate (x_out_ and multipliers)
  Clock::time_point deadline_{};
};

}  // namespace

void MpcSettings::validate() const { validate_fields(*this); }

MpcSettings MpcSettings::simulated_rig() { return MpcSettings{}; }

struct MpcController::Impl {
  Impl(const PlantModel& model, const MpcSettings& s)
      : settings(s),
        problem(model, s),
        nlp(new MpcNlp(problem)),
        app(IpoptApplicationFactory()),
        past(static_cast<std::size_t>(problem.past_needed()), 0.0),
        reference(static_cast<std::size_t>(s.horizon), 100.0),
        plan(static_cast<std::size_t>(s.horizon), 0.0),
        predicted(static_cast<std::size_t>(s.horizon), 0.0),
        hysteresis_mm(static_cast<std::size_t>(s.horizon), 0.0),
        plan_pressure_kpa(static_cast<std::size_t>(s.horizon), 0.0) {
    Ipopt::OptionsList& o = *app->Options();
    o.SetStringValue("sb", "yes");
    o.SetIntegerValue("print_level", 0);
    o.SetStringValue("mu_strategy", "monotone");
    o.SetIntegerValue("mumps_mem_percent", 5);
    o.SetIntegerValue("max_iter", s.max_iter);
    o.SetNumericValue("tol", s.tol);
    o.SetNumericValue("acceptable_tol", 1e-4);
    // One solve of the KKT system per step unless its residual asks for refinement (Ipopt's
    // default forces one refinement pass: a second MUMPS solve every step).
    o.SetIntegerValue("min_refinement_steps", 0);
    o.SetNumericValue("warm_start_bound_push", 1e-6);
    o.SetNumericValue("warm_start_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_slack_bound_push", 1e-6);
    o.SetNumericValue("warm_start_slack_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
    o.SetStringValue("hessian_approximation", "exact");
    // Initialise from an empty stream: a stray ipopt.opt in the working directory must not
    // change the controller.
    std::istringstream no_options_file;
    if (app->Initialize(no_options_file) != Ipopt::Solve_Succeeded)
      throw ConfigError("MpcController", "Ipopt failed to initialise");
  }

  // Cold solves start from Ipopt's own barrier defaults; warm ones from the shifted solution
  // at warm_mu_init, or from an interrupted solve's iterate at the barrier level it reached.
  // After the first solve the structure (dimensions, sparsity) never changes:
  // warm_start_same_structure=yes lets Ipopt's adapter and MUMPS keep their structure
  // (measured: about 2 % of a warm solve; MUMPS still redoes its analysis per solve in 3.11).
  // On the first solve Ipopt refuses it (nothing to reuse yet).
  void set_warm_options(bool w) {
    Ipopt::OptionsList& o = *app->Options();
    o.SetStringValue("warm_start_init_point", w ? "yes" : "no");
    o.SetNumericValue("mu_init", !w ? 0.1 : resume_mu > 0.0 ? resume_mu : settings.warm_mu_init);
    o.SetStringValue("warm_start_same_structure", first_solve ? "no" : "yes");
  }

  MpcSettings settings;
  detail::MpcProblem problem;
  Ipopt::SmartPtr<MpcNlp> nlp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  std::vector<double> past;        // u_{-1}, u_{-2}, ... (commands sent)
  std::vector<double> reference;   // r_1..r_N
  std::vector<double> plan;        // last good plan
  std::vector<double> predicted;   // l_1..l_N + d of the last good plan
  int plan_age = 0;                // ticks since the last good plan
  bool have_solution = false;      // a previous solution exists (warm start possible)
  double resume_mu = 0.0;          // > 0: the last solve ran out of budget at this barrier level
  bool first_solve = true;         // OptimizeTNLP before ReOptimizeTNLP
  bool state_init = false;         // model length and disturbance initialised
  double model_length_mm = 100.0;  // fast length state of the model
  double model_creep_mm = 100.0;   // creep state of the model
  double prev_lss_mm = 100.0;      // static length at the last tick's pressure
  double disturbance_mm = 0.0;
  double shaped_reference_mm = kNotMeasured;  // the rate-limited reference (NaN: not started)
  // The model's hysteresis: play states now, and the term over the horizon along the last
  // good plan's pressures (hysteresis_mm[k] belongs to l_{k+1}).
  double play_mm[PlantModel::kMaxHysteresisElements] = {};
  double hysteresis_now_mm = 0.0;
  std::vector<double> hysteresis_mm;
  std::vector<double> plan_pressure_kpa;  // p_1..p_N of the last good plan
  bool have_plan_pressure = false;
  // Multi-rate: time since the last solve (infinity: solve at the next call) and what the
  // calls between solves hand back (the command held over the grid step, the solve's status).
  double since_solve_s = std::numeric_limits<double>::infinity();
  double held_command_kpa = 0.0;
  Status held_status = Status::kOk;
  MpcSolveInfo info;
};

MpcController::MpcController(const PlantModel& model, const MpcSettings& settings)
    : impl_(std::make_unique<Impl>(model, settings)) {
  reset(0.0);
}

MpcController::~MpcController() = default;

const MpcSettings& MpcController::settings() const noexcept { return impl_->settings; }
std::size_t MpcController::preview_ticks(double loop_dt_s) const noexcept {
  const MpcSettings& s = impl_->settings;
  return static_cast<std::size_t>(s.horizon) * static_cast<std::size_t>(grid_stride(s, loop_dt_s));
}
const std::vector<double>& MpcController::plan_kpa() const noexcept { return impl_->plan; }
const std::vector<double>& MpcController::predicted_length_mm() const noexcept {
  return impl_->predicted;
}
const MpcSolveInfo& MpcController::last_solve() const noexcept { return impl_->info; }
void MpcController::forget_warm_start() noexcept { impl_->have_solution = false; }

void MpcController::reset(double initial_command_kpa) noexcept {
  Impl& m = *impl_;
  const double u = std::isfinite(initial_command_kpa)
                       ? std::clamp(initial_command_kpa, m.settings.min_kpa, m.settings.max_kpa)
                       : m.settings.min_kpa;
  std::fill(m.past.begin(), m.past.end(), u);
  std::fill(m.plan.begin(), m.plan.end(), u);
  m.plan_age = 0;
  m.have_solution = false;
  m.resume_mu = 0.0;
  m.state_init = false;
  m.disturbance_mm = 0.0;
  m.shaped_reference_mm = kNotMeasured;
  m.have_plan_pressure = false;
  m.hysteresis_now_mm = 0.0;
  m.since_solve_s = std::numeric_limits<double>::infinity();
  m.held_command_kpa = u;
  m.held_status = Status::kOk;
}

ControlOutput MpcController::update(const ControlInput& in) noexcept {
  Impl& m = *impl_;
  const auto t0 = Clock::now();
  ControlOutput out;
  const MpcSettings& s = m.settings;
  // Multi-rate: a loop faster than the prediction grid calls every in.dt_s; the program is
  // solved once per grid step dt_s (at the call nearest to it) and its first move held in
  // between, which is the zero-order hold the model predicts with.
  const double loop_dt = std::isfinite(in.dt_s) && in.dt_s > 0.0 ? in.dt_s : s.dt_s;
  m.since_solve_s += loop_dt;
  if (!std::isfinite(in.length_est_mm) || !std::isfinite(in.reference_mm) ||
      !std::isfinite(in.pressure_kpa)) {
    out.command_kpa = m.past[0];
    out.status = Status::kInvalidInput;
    return out;
  }
  if (m.since_solve_s < s.dt_s - 0.5 * loop_dt) {
    out.command_kpa = m.held_command_kpa;
    out.status = m.held_status;
    return out;  // solve_ms 0: nothing was solved
  }
  // The model's states advance by the time actually elapsed (a grid step, or more after a
  // lost sample or a reset).
  const double elapsed_s = std::isfinite(m.since_solve_s) ? m.since_solve_s : s.dt_s;
  m.since_solve_s = 0.0;
  // The preview comes at the loop's period: r_{k+1}, (k + 1) grid steps ahead, is entry
  // (k + 1) stride - 1.
  const long stride = grid_stride(s, loop_dt);
  const double load = std::isfinite(in.load_n) ? in.load_n : s.nominal_load_n;
  const PlantModel& model = m.problem.model();
  const detail::HoldWeights hl = detail::first_order_hold(model.length_lag_s, elapsed_s);
  const detail::HoldWeights hc = detail::first_order_hold(model.creep_time_s, elapsed_s);
  const double cf = model.creep_fraction;
  // Offset-free action: the model's length states run on the measured pressure; the
  // disturbance is what the estimate says beyond them (hysteresis, model error), low-pass
  // filtered.
  const double lss = model.static_length_mm(in.pressure_kpa, load);
  if (!m.state_init) std::fill(std::begin(m.play_mm), std::end(m.play_mm), lss);
  m.hysteresis_now_mm = model.hysteresis_step_mm(m.play_mm, lss, in.pressure_kpa);
  if (!m.state_init) {
    m.model_length_mm = lss;
    m.model_creep_mm = lss;
    m.disturbance_mm = in.length_est_mm - lss - m.hysteresis_now_mm;
    m.state_init = true;
  } else {
    // First-order hold between the last tick's static length and this one's (as the
    // program's length rows).
    m.model_length_mm = hl.a * m.model_length_mm + hl.w0 * m.prev_lss_mm + hl.w1 * lss;
    m.model_creep_mm = hc.a * m.model_creep_mm + hc.w0 * m.prev_lss_mm + hc.w1 * lss;
    const double model_mm = (1.0 - cf) * m.model_length_mm + cf * m.model_creep_mm;
    m.disturbance_mm +=
        s.disturbance_gain * (in.length_est_mm - model_mm - m.hysteresis_now_mm - m.disturbance_mm);
  }
  m.prev_lss_mm = lss;
  const int N = s.horizon;
  // The reference over the horizon, slope-limited from the last solve's shaped value (a no-op
  // with the default infinite rate).
  const double max_step = s.reference_rate_mm_per_s * s.dt_s;
  const double first_step = s.reference_rate_mm_per_s * elapsed_s;
  double shaped = std::isfinite(m.shaped_reference_mm) ? m.shaped_reference_mm : in.reference_mm;
  shaped = std::clamp(in.reference_mm, shaped - first_step, shaped + first_step);
  m.shaped_reference_mm = shaped;
  for (int k = 0; k < N; ++k) {
    const auto at = static_cast<std::size_t>((k + 1) * stride - 1);
    double r = (in.preview_mm && at < in.preview_size)  ? in.preview_mm[at]
               : (in.preview_mm && in.preview_size > 0) ? in.preview_mm[in.preview_size - 1]
                                                        : in.reference_mm;
    if (!std::isfinite(r)) r = shaped;
    shaped = std::clamp(r, shaped - max_step, shaped + max_step);
    m.reference[static_cast<std::size_t>(k)] = shaped;
  }
  // The hysteresis term over the horizon, along the last good plan's pressures where they now
  // stand (a plan_age-old plan is read plan_age ticks further on; without one: held at its
  // present value). It enters as a known offset on each predicted length, so the program aims
  // the hysteresis-free model at r_k - h_k. A model without the term has h = 0 throughout:
  // nothing to evaluate.
  if (!model.hysteresis_play_mm.empty()) {
    detail::hysteresis_over_horizon(model, m.play_mm, m.hysteresis_now_mm,
                                    m.have_plan_pressure ? m.plan_pressure_kpa.data() : nullptr,
                                    m.plan_age, load, N, m.hysteresis_mm.data());
    for (int k = 0; k < N; ++k)
      m.reference[static_cast<std::size_t>(k)] -= m.hysteresis_mm[static_cast<std::size_t>(k)];
  }
  detail::MpcTickData d;
  d.p0_kpa = in.pressure_kpa;
  d.l0_mm = m.model_length_mm;
  d.creep0_mm = m.model_creep_mm;
  d.disturbance_mm = m.disturbance_mm;
  d.load_n = load;
  d.u_prev_kpa = m.past[0];
  m.problem.set_tick(d, m.past.data(), m.reference.data());

  const bool warm = m.have_solution;
  if (warm && m.resume_mu > 0.0)
    m.nlp->resume_warm_start();
  else if (warm)
    m.nlp->shift_warm_start();
  else
    m.nlp->cold_start();
  Ipopt::ApplicationReturnStatus st;
  {
    std::lock_guard<std::mutex> lock(ipopt_mutex());
    m.set_warm_options(warm);
    m.nlp->deadline_ =
        Clock::now() + std::chrono::microseconds(static_cast<long>(s.deadline_ms * 1000.0));
    m.nlp->iterations_ = 0;
    m.nlp->finalized_ = false;
    st = m.first_solve ? m.app->OptimizeTNLP(m.nlp) : m.app->ReOptimizeTNLP(m.nlp);
    m.first_solve = false;
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  m.info.iterations = m.nlp->iterations_;
  m.info.ipopt_status = static_cast<int>(st);
  m.info.solve_ms = ms;
  m.info.warm = warm;
  m.info.disturbance_mm = m.disturbance_mm;
  out.solve_ms = ms;

  const bool ok = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  const std::vector<double>& x = m.nlp->x_out_;
  double u;
  if (ok) {
    for (int k = 0; k < N; ++k) {
      m.plan[static_cast<std::size_t>(k)] = x[static_cast<std::size_t>(m.problem.iu(k))];
      m.predicted[static_cast<std::size_t>(k)] = m.problem.length(x.data(), k + 1) +
                                                 m.disturbance_mm +
                                                 m.hysteresis_mm[static_cast<std::size_t>(k)];
      m.plan_pressure_kpa[static_cast<std::size_t>(k)] =
          x[static_cast<std::size_t>(m.problem.ip(k + 1))];
    }
    m.have_plan_pressure = true;
    m.plan_age = 0;
    m.have_solution = true;
    m.resume_mu = 0.0;
    u = m.plan[0];
    m.info.objective = m.nlp->objective_;
    const double eps = 1e-3;
    out.status = (u <= s.min_kpa + eps || u >= s.max_kpa - eps) ? Status::kSaturated : Status::kOk;
  } else {
    // Fallback: the shifted previous plan; once exhausted, nothing defined to offer.
    ++m.plan_age;
    // Out of budget (deadline or max_iter): Ipopt's last iterate is interior and on its way,
    // so the next tick continues from it (resume_warm_start), at its barrier level: a deadline
    // shorter than one solve (a cold start takes several warm solves' time) spreads the solve
    // over a few ticks instead of restarting cold every tick and never finishing. Any other
    // failure: the iterate is no starting point, the next solve is cold.
    const bool out_of_budget =
        st == Ipopt::User_Requested_Stop || st == Ipopt::Maximum_Iterations_Exceeded;
    m.have_solution =
        out_of_budget && m.nlp->finalized_ && std::isfinite(m.nlp->mu_) && m.nlp->mu_ > 0.0;
    m.resume_mu = m.have_solution ? std::min(m.nlp->mu_, 0.1) : 0.0;
    out.status = st == Ipopt::User_Requested_Stop ? Status::kDeadlineMissed : Status::kSolverFailed;
    if (m.plan_age < N) {
      u = m.plan[static_cast<std::size_t>(m.plan_age)];
    } else {
      out.command_kpa = kNotMeasured;
      m.held_command_kpa = kNotMeasured;
      m.held_status = out.status;
      return out;
    }
  }
  u = std::clamp(u, s.min_kpa, s.max_kpa);
  for (std::size_t j = m.past.size() - 1; j > 0; --j) m.past[j] = m.past[j - 1];
  m.past[0] = u;
  out.command_kpa = u;
  m.held_command_kpa = u;
  m.held_status = out.status;
  return out;
}

}  // namespace pamctl
