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

#include "mpc_condensed.hpp"
#include "mpc_problem.hpp"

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

// The program MpcSettings::condensed selects.
std::unique_ptr<detail::MpcProgram> make_program(const PlantModel& model, const MpcSettings& s) {
  if (s.condensed) return std::make_unique<detail::MpcCondensedProblem>(model, s);
  return std::make_unique<detail::MpcProblem>(model, s);
}

// The Ipopt view of a program, with the warm-start storage.
class MpcNlp final : public Ipopt::TNLP {
 public:
  explicit MpcNlp(detail::MpcProgram& problem)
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
    p_.shift(x_.data(), z_l_.data(), z_u_.data(), lambda_.data());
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

  detail::MpcProgram& p_;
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
        program(make_program(model, s)),
        problem(*program),
        nlp(new MpcNlp(problem)),
        app(IpoptApplicationFactory()),
        past(static_cast<std::size_t>(problem.past_needed()), 0.0),
        reference(static_cast<std::size_t>(s.horizon), 100.0),
        plan(static_cast<std::size_t>(s.horizon), 0.0),
        predicted(static_cast<std::size_t>(s.horizon), 0.0),
        observer(model.make_state(LengthHold::kFirstOrder)),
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

  // The steps of a solving tick, in update()'s order.
  void observe(const ControlInput& in, double load_n, double elapsed_s) noexcept;
  void shape_reference(const ControlInput& in, double load_n, double elapsed_s,
                       long stride) noexcept;
  Ipopt::ApplicationReturnStatus solve(const ControlInput& in, double load_n) noexcept;
  double take_plan(ControlOutput& out) noexcept;
  bool fall_back(Ipopt::ApplicationReturnStatus st, ControlOutput& out, double& u) noexcept;
  ControlOutput send(double u, ControlOutput out) noexcept;

  MpcSettings settings;
  std::unique_ptr<detail::MpcProgram> program;
  detail::MpcProgram& problem;
  Ipopt::SmartPtr<MpcNlp> nlp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  std::vector<double> past;       // u_{-1}, u_{-2}, ... (commands sent)
  std::vector<double> reference;  // r_1..r_N
  std::vector<double> plan;       // last good plan
  std::vector<double> predicted;  // l_1..l_N + d of the last good plan
  int plan_age = 0;               // ticks since the last good plan
  bool have_solution = false;     // a previous solution exists (warm start possible)
  double resume_mu = 0.0;         // > 0: the last solve ran out of budget at this barrier level
  bool first_solve = true;        // OptimizeTNLP before ReOptimizeTNLP
  bool state_init = false;        // observer and disturbance initialised
  // The observer: the model's states driven by the measured pressure, its length states with
  // a first-order hold between ticks (as the program's length rows).
  PlantState observer;
  double disturbance_mm = 0.0;
  double shaped_reference_mm = kNotMeasured;  // the rate-limited reference (NaN: not started)
  // The model's hysteresis term over the horizon along the last good plan's pressures
  // (hysteresis_mm[k] belongs to l_{k+1}).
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
CommandRange MpcController::command_range() const noexcept {
  return {impl_->settings.min_kpa, impl_->settings.max_kpa, "MpcSettings"};
}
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
  m.since_solve_s = std::numeric_limits<double>::infinity();
  m.held_command_kpa = u;
  m.held_status = Status::kOk;
}

// Offset-free action: the observer's length states run on the measured pressure; the
// disturbance is what the estimate says beyond them (hysteresis, model error), low-pass
// filtered. The states advance by the time actually elapsed (a grid step, or more after a lost
// sample or a reset).
void MpcController::Impl::observe(const ControlInput& in, double load_n,
                                  double elapsed_s) noexcept {
  const PlantModel& model = problem.model();
  if (!state_init) {
    model.reset(observer, in.pressure_kpa, load_n, in.pressure_kpa);
    disturbance_mm = in.length_est_mm - observer.static_mm - observer.hysteresis_mm;
    state_init = true;
    return;
  }
  (void)model.follow_pressure(observer, in.pressure_kpa, load_n, elapsed_s);  // both finite
  disturbance_mm +=
      settings.disturbance_gain * (in.length_est_mm - model.dynamic_length_mm(observer) -
                                   observer.hysteresis_mm - disturbance_mm);
}

// The reference over the horizon, slope-limited from the last solve's shaped value (a no-op
// with the default infinite rate). The preview comes at the loop's period: r_{k+1}, (k + 1)
// grid steps ahead, is entry (k + 1) stride - 1.
void MpcController::Impl::shape_reference(const ControlInput& in, double load_n, double elapsed_s,
                                          long stride) noexcept {
  const int N = settings.horizon;
  const double max_step = settings.reference_rate_mm_per_s * settings.dt_s;
  const double first_step = settings.reference_rate_mm_per_s * elapsed_s;
  double shaped = std::isfinite(shaped_reference_mm) ? shaped_reference_mm : in.reference_mm;
  shaped = std::clamp(in.reference_mm, shaped - first_step, shaped + first_step);
  shaped_reference_mm = shaped;
  for (int k = 0; k < N; ++k) {
    const auto at = static_cast<std::size_t>((k + 1) * stride - 1);
    double r = (in.preview_mm && at < in.preview_size)  ? in.preview_mm[at]
               : (in.preview_mm && in.preview_size > 0) ? in.preview_mm[in.preview_size - 1]
                                                        : in.reference_mm;
    if (!std::isfinite(r)) r = shaped;
    shaped = std::clamp(r, shaped - max_step, shaped + max_step);
    reference[static_cast<std::size_t>(k)] = shaped;
  }
  // The hysteresis term over the horizon, along the last good plan's pressures where they now
  // stand (a plan_age-old plan is read plan_age ticks further on; without one: held at its
  // present value). It enters as a known offset on each predicted length, so the program aims
  // the hysteresis-free model at r_k - h_k. A model without the term has h = 0 throughout:
  // nothing to evaluate.
  const PlantModel& model = problem.model();
  if (model.hysteresis_play_mm.empty()) return;
  detail::hysteresis_over_horizon(model, observer.play_mm.data(), observer.hysteresis_mm,
                                  have_plan_pressure ? plan_pressure_kpa.data() : nullptr, plan_age,
                                  load_n, N, hysteresis_mm.data());
  for (int k = 0; k < N; ++k)
    reference[static_cast<std::size_t>(k)] -= hysteresis_mm[static_cast<std::size_t>(k)];
}

// The program of this tick, warm-started from the last solution (shifted), from an interrupted
// solve's iterate, or cold; solved under the wall-clock deadline.
Ipopt::ApplicationReturnStatus MpcController::Impl::solve(const ControlInput& in,
                                                          double load_n) noexcept {
  detail::MpcTickData d;
  d.p0_kpa = in.pressure_kpa;
  d.l0_mm = observer.fast_mm;
  d.creep0_mm = observer.creep_mm;
  d.disturbance_mm = disturbance_mm;
  d.load_n = load_n;
  d.u_prev_kpa = past[0];
  problem.set_tick(d, past.data(), reference.data());
  const bool warm = have_solution;
  if (warm && resume_mu > 0.0)
    nlp->resume_warm_start();
  else if (warm)
    nlp->shift_warm_start();
  else
    nlp->cold_start();
  info.warm = warm;
  std::lock_guard<std::mutex> lock(ipopt_mutex());
  set_warm_options(warm);
  nlp->deadline_ =
      Clock::now() + std::chrono::microseconds(static_cast<long>(settings.deadline_ms * 1000.0));
  nlp->iterations_ = 0;
  nlp->finalized_ = false;
  const Ipopt::ApplicationReturnStatus st =
      first_solve ? app->OptimizeTNLP(nlp) : app->ReOptimizeTNLP(nlp);
  first_solve = false;
  return st;
}

// A solve succeeded: its plan, predicted lengths and pressures are kept; returns the first
// move and sets out.status.
double MpcController::Impl::take_plan(ControlOutput& out) noexcept {
  problem.plan(nlp->x_out_.data(), plan.data(), plan_pressure_kpa.data(), predicted.data());
  for (std::size_t j = 0; j < predicted.size(); ++j)
    predicted[j] += disturbance_mm + hysteresis_mm[j];
  have_plan_pressure = true;
  plan_age = 0;
  have_solution = true;
  resume_mu = 0.0;
  info.objective = nlp->objective_;
  const double u = plan[0];
  const double eps = 1e-3;
  out.status = (u <= settings.min_kpa + eps || u >= settings.max_kpa - eps) ? Status::kSaturated
                                                                            : Status::kOk;
  return u;
}

// A solve failed: the shifted previous plan's move in `u`, and true; once it is exhausted,
// false with out's command NaN (nothing defined to offer). Sets out.status.
bool MpcController::Impl::fall_back(Ipopt::ApplicationReturnStatus st, ControlOutput& out,
                                    double& u) noexcept {
  ++plan_age;
  // Out of budget (deadline or max_iter): Ipopt's last iterate is interior and on its way,
  // so the next tick continues from it (resume_warm_start), at its barrier level: a deadline
  // shorter than one solve (a cold start takes several warm solves' time) spreads the solve
  // over a few ticks instead of restarting cold every tick and never finishing. Any other
  // failure: the iterate is no starting point, the next solve is cold.
  const bool out_of_budget =
      st == Ipopt::User_Requested_Stop || st == Ipopt::Maximum_Iterations_Exceeded;
  have_solution = out_of_budget && nlp->finalized_ && std::isfinite(nlp->mu_) && nlp->mu_ > 0.0;
  resume_mu = have_solution ? std::min(nlp->mu_, 0.1) : 0.0;
  out.status = st == Ipopt::User_Requested_Stop ? Status::kDeadlineMissed : Status::kSolverFailed;
  if (plan_age < settings.horizon) {
    u = plan[static_cast<std::size_t>(plan_age)];
    return true;
  }
  out.command_kpa = kNotMeasured;
  held_command_kpa = kNotMeasured;
  held_status = out.status;
  return false;
}

// Sends the move `u` (clamped to the command range): into the past commands and the hold.
ControlOutput MpcController::Impl::send(double u, ControlOutput out) noexcept {
  u = std::clamp(u, settings.min_kpa, settings.max_kpa);
  for (std::size_t j = past.size() - 1; j > 0; --j) past[j] = past[j - 1];
  past[0] = u;
  out.command_kpa = u;
  held_command_kpa = u;
  held_status = out.status;
  return out;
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
  const double elapsed_s = std::isfinite(m.since_solve_s) ? m.since_solve_s : s.dt_s;
  m.since_solve_s = 0.0;
  const double load = std::isfinite(in.load_n) ? in.load_n : s.nominal_load_n;
  m.observe(in, load, elapsed_s);
  m.shape_reference(in, load, elapsed_s, grid_stride(s, loop_dt));
  const Ipopt::ApplicationReturnStatus st = m.solve(in, load);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  m.info.iterations = m.nlp->iterations_;
  m.info.ipopt_status = static_cast<int>(st);
  m.info.solve_ms = ms;
  m.info.disturbance_mm = m.disturbance_mm;
  out.solve_ms = ms;
  double u;
  if (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level)
    u = m.take_plan(out);
  else if (!m.fall_back(st, out, u))
    return out;
  return m.send(u, out);
}

}  // namespace pamctl
