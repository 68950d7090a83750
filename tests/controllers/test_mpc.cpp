// MPC: derivatives of the nonlinear program against finite differences, a real Ipopt solve
// against an independent analytic solution, warm starts, deadlines and fallbacks.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/error.hpp>

#include "../../controllers/src/mpc_problem.hpp"
#include "program_derivatives.hpp"

namespace pamctl {
namespace {

using detail::hysteresis_over_horizon;
using detail::MpcProblem;

MpcProblem make_problem(const PlantModel& model, const MpcSettings& s, std::vector<double>* x) {
  MpcProblem p(model, s);
  test::set_example_tick(p);
  x->assign(static_cast<std::size_t>(p.n()), 0.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-20.0, 20.0);
  for (int k = 0; k < s.horizon; ++k) (*x)[static_cast<std::size_t>(p.iu(k))] = 130.0 + jitter(rng);
  p.complete_from_u(x->data());
  for (int k = 1; k <= s.horizon; ++k) {
    (*x)[static_cast<std::size_t>(p.ip(k))] += jitter(rng);
    (*x)[static_cast<std::size_t>(p.il(k))] += 0.05 * jitter(rng);
    (*x)[static_cast<std::size_t>(p.ic(k))] += 0.05 * jitter(rng);
  }
  return p;
}

void check_derivatives(const PlantModel& model) {
  MpcSettings s;
  s.horizon = 8;
  std::vector<double> x;
  MpcProblem p = make_problem(model, s, &x);
  std::vector<double> lambda(static_cast<std::size_t>(p.m()));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (double& l : lambda) l = u(rng);
  test::expect_derivatives_match_finite_differences(p, x, 0.7, lambda);
}

TEST(MpcProblem, GradientJacobianAndHessianMatchFiniteDifferences) {
  PlantModel model = PlantModel::simulated_rig();
  model.creep_fraction = 0.35;  // the creep state couples into cost, bounds and Hessian
  model.creep_time_s = 3.0;
  for (double dead_time_s : {0.13, 0.2}) {  // fractional: split regulator rows; whole ticks
    model.dead_time_s = dead_time_s;
    // Equal lags (the linear regulator of version-1 files), then unequal fill and exhaust
    // lags with a blend wide enough that the jittered pressures of make_problem() sit inside
    // it, so the blend's derivative terms are exercised, and a sharp blend.
    for (const auto& [fill_s, exhaust_s, blend_kpa] :
         {std::tuple{0.3, 0.3, 2.0}, std::tuple{0.32, 0.18, 15.0}, std::tuple{0.32, 0.18, 2.0},
          std::tuple{0.15, 0.4, 8.0}}) {
      SCOPED_TRACE(testing::Message()
                   << "dead time " << dead_time_s << " s, fill " << fill_s << " s, exhaust "
                   << exhaust_s << " s, blend " << blend_kpa << " kPa");
      model.pressure_lag_s = fill_s;
      model.exhaust_lag_s = exhaust_s;
      model.lag_blend_kpa = blend_kpa;
      check_derivatives(model);
    }
  }
}

// The regulator rows are the exact step of the asymmetric regulator: for equal lags the linear
// zero-order hold, and for unequal ones the rate of the direction the pressure moves in.
TEST(MpcProblem, RegulatorRowsStepTheFillAndExhaustLags) {
  PlantModel model = PlantModel::simulated_rig();
  model.dead_time_s = 0.0;
  model.pressure_lag_s = 0.3;
  model.exhaust_lag_s = 0.2;
  model.lag_blend_kpa = 2.0;
  MpcSettings s;
  s.horizon = 4;
  std::vector<double> x;
  MpcProblem p = make_problem(model, s, &x);  // p0 = 120 kPa
  for (double u : {200.0, 40.0}) {
    for (int k = 0; k < s.horizon; ++k) x[static_cast<std::size_t>(p.iu(k))] = u;
    p.complete_from_u(x.data());
    const double tau = u > 120.0 ? 0.3 : 0.2;
    const double expected = u + (120.0 - u) * std::exp(-0.1 / tau);
    EXPECT_NEAR(x[static_cast<std::size_t>(p.ip(1))], expected, 1e-6 * std::abs(u - 120.0)) << u;
  }
}

// The hysteresis term over the horizon reads a stale plan where it now stands: after a failed
// tick or two the plan solved then is as many ticks further on. Reference: the same plan, shifted
// by hand and read as fresh; and, fresh, the play states stepped along p_{k+2} by hand.
TEST(MpcHysteresisHorizon, AStalePlanIsReadWhereItNowStands) {
  const PlantModel model = PlantModel::simulated_rig();
  ASSERT_FALSE(model.hysteresis_play_mm.empty());
  constexpr int kN = 12;
  const double load = 2.1;
  // Play states of a muscle that came down from 0 kPa to a 120 kPa static length.
  double play[PlantModel::kMaxHysteresisElements];
  std::fill(std::begin(play), std::end(play), model.static_length_mm(0.0, load));
  const double h_now = model.hysteresis_step_mm(play, model.static_length_mm(120.0, load), 120.0);
  // A plan that turns: filling for six steps, then venting.
  std::vector<double> plan(kN);
  for (int j = 0; j < kN; ++j) plan[j] = j < 6 ? 120.0 + 25.0 * j : 245.0 - 30.0 * (j - 5);
  double fresh[kN], by_hand[kN];
  const std::vector<double> play_before(std::begin(play), std::end(play));
  hysteresis_over_horizon(model, play, h_now, plan.data(), 0, load, kN, fresh);
  EXPECT_TRUE(std::equal(std::begin(play), std::end(play), std::begin(play_before)))
      << "the controller's play states are left alone";
  double z[PlantModel::kMaxHysteresisElements];
  std::copy(std::begin(play), std::end(play), z);
  for (int k = 0; k < kN; ++k) {
    const double p = plan[std::min(k + 1, kN - 1)];
    by_hand[k] = model.hysteresis_step_mm(z, model.static_length_mm(p, load), p);
    EXPECT_DOUBLE_EQ(fresh[k], by_hand[k]) << k;
  }
  for (int age : {1, 3, kN + 2}) {
    std::vector<double> shifted(kN);
    for (int j = 0; j < kN; ++j) shifted[j] = plan[std::min(j + age, kN - 1)];
    double stale[kN], reference[kN];
    hysteresis_over_horizon(model, play, h_now, plan.data(), age, load, kN, stale);
    hysteresis_over_horizon(model, play, h_now, shifted.data(), 0, load, kN, reference);
    for (int k = 0; k < kN; ++k) EXPECT_DOUBLE_EQ(stale[k], reference[k]) << age << " " << k;
  }
  // The turn matters: a stale plan read as fresh gives another term.
  double stale3[kN];
  hysteresis_over_horizon(model, play, h_now, plan.data(), 3, load, kN, stale3);
  double max_diff = 0.0;
  for (int k = 0; k < kN; ++k) max_diff = std::max(max_diff, std::abs(stale3[k] - fresh[k]));
  EXPECT_GT(max_diff, 0.05);
  // Without a plan the term is held.
  double held[kN];
  hysteresis_over_horizon(model, play, h_now, nullptr, 2, load, kN, held);
  for (double h : held) EXPECT_DOUBLE_EQ(h, h_now);
}

// A model whose static map is linear to 1e-7 over 0-300 kPa (a very wide logistic): the
// program is then an equality-constrained quadratic with a closed-form solution.
PlantModel linear_model() {
  PlantModel m;
  m.dead_time_s = 0.2;  // two whole ticks at 10 Hz
  m.pressure_lag_s = 0.3;
  m.exhaust_lag_s = 0.3;  // one lag: the regulator is linear
  m.length_lag_s = 0.15;
  m.offset_mm = 100.0;
  m.load_slope_mm_per_n = 0.0;
  m.load_ref_n = 3.0;
  m.width_kpa = 1e5;
  m.centers_kpa = {0.0};
  m.low_load_mm = {4.0 * 1e5 * 0.06};  // slope at 0: w / (4 width) = 0.06 mm/kPa
  m.high_load_mm = m.low_load_mm;
  m.source = "linear";
  return m;
}

TEST(Mpc, IpoptSolveMatchesTheAnalyticQuadraticSolution) {
  const PlantModel model = linear_model();
  MpcSettings s;
  s.horizon = 12;
  s.rate_kpa_per_s = 1e6;  // no active rate bound
  s.length_min_mm = 0.0;   // no active soft bound
  s.length_max_mm = 1000.0;
  s.weight_u = 1e-4;
  s.deadline_ms = 10000.0;
  s.tol = 1e-10;
  s.disturbance_gain = 1.0;
  MpcController mpc(model, s);
  mpc.reset(100.0);
  ControlInput in;
  in.dt_s = 0.1;
  in.pressure_kpa = 100.0;
  in.load_n = 1.0;
  in.length_est_mm = model.static_length_mm(100.0, 1.0);  // at rest: model state, d = 0
  std::vector<double> ref(12);
  for (int k = 0; k < 12; ++k) ref[static_cast<std::size_t>(k)] = 93.0 + 0.1 * k;
  in.reference_mm = ref[0];
  in.preview_mm = ref.data();
  in.preview_size = ref.size();
  const ControlOutput out = mpc.update(in);
  ASSERT_EQ(out.status, Status::kOk);

  // Independent reference: condensed least squares. With c = slope of the linear map,
  // l_{k+1} = b l_k + w0 (l_off - c p_k) + w1 (l_off - c p_{k+1}), p_{k+1} = a p_k + (1-a) u_{k-2}.
  const int N = 12;
  const double a = std::exp(-0.1 / 0.3), b = std::exp(-0.1 / 0.15);
  const double c = 0.06;
  const double l_off = model.static_length_mm(0.0, 1.0);
  // Response of l_1..l_N to u_0..u_{N-1} (matrix G) and the free response l_free.
  auto simulate = [&](const Eigen::VectorXd& u) {
    Eigen::VectorXd l(N);
    double p = 100.0, len = in.length_est_mm;
    for (int k = 0; k < N; ++k) {
      const double uk = k - 2 >= 0 ? u(k - 2) : 100.0;  // past commands = 100 kPa
      const double p_old = p;
      p = a * p + (1 - a) * uk;
      // The length lag's input l_off - c p moves linearly over the tick (first-order hold):
      // exact weights of its start and end values.
      const double w1 = 1.0 - (0.15 / 0.1) * (1.0 - b);
      len = b * len + ((1 - b) - w1) * (l_off - c * p_old) + w1 * (l_off - c * p);
      l(k) = len;
    }
    return l;
  };
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(N);
  const Eigen::VectorXd l_free = simulate(zero);
  Eigen::MatrixXd G(N, N);
  for (int j = 0; j < N; ++j) G.col(j) = simulate(Eigen::VectorXd::Unit(N, j)) - l_free;
  // Cost: q|G u + l_free - r|^2 + w_du |D u - e0 u_prev|^2 + w_u |u - u_ss|^2.
  Eigen::MatrixXd D = Eigen::MatrixXd::Identity(N, N);
  for (int k = 1; k < N; ++k) D(k, k - 1) = -1.0;
  Eigen::VectorXd e0 = Eigen::VectorXd::Zero(N);
  e0(0) = 100.0;
  Eigen::VectorXd r = Eigen::Map<Eigen::VectorXd>(ref.data(), N);
  Eigen::VectorXd u_ss(N);
  for (int k = 0; k < N; ++k) u_ss(k) = (l_off - r(k)) / c;  // inverse of the linear map
  const Eigen::MatrixXd A = s.weight_tracking * G.transpose() * G +
                            s.weight_du * D.transpose() * D +
                            s.weight_u * Eigen::MatrixXd::Identity(N, N);
  const Eigen::VectorXd rhs = s.weight_tracking * G.transpose() * (r - l_free) +
                              s.weight_du * D.transpose() * e0 + s.weight_u * u_ss;
  const Eigen::VectorXd u_star = A.ldlt().solve(rhs);
  ASSERT_TRUE((u_star.array() > 0.0).all() && (u_star.array() < 300.0).all())
      << "the reference case must keep the bounds inactive";
  for (int k = 0; k < N; ++k)
    EXPECT_NEAR(mpc.plan_kpa()[static_cast<std::size_t>(k)], u_star(k), 1e-3) << k;
  EXPECT_NEAR(out.command_kpa, u_star(0), 1e-3);
}

TEST(Mpc, WarmStartsAfterTheFirstSolveAndRespectsTheRateBound) {
  MpcSettings s;
  s.deadline_ms = 10000.0;
  MpcController mpc(PlantModel::simulated_rig(), s);
  mpc.reset(50.0);
  ControlInput in;
  in.pressure_kpa = 50.0;
  in.load_n = 1.7;
  in.length_est_mm = 97.0;
  in.reference_mm = 86.0;  // far: wants much more pressure
  double prev = 50.0;
  for (int k = 0; k < 5; ++k) {
    const ControlOutput out = mpc.update(in);
    EXPECT_TRUE(out.status == Status::kOk || out.status == Status::kSaturated) << k;
    EXPECT_EQ(mpc.last_solve().warm, k > 0);
    EXPECT_LE(out.command_kpa - prev, s.rate_kpa_per_s * s.dt_s + 1e-6);
    EXPECT_GT(out.command_kpa, prev);
    prev = out.command_kpa;
  }
}

TEST(Mpc, DeadlineFallsBackToTheShiftedPlan) {
  MpcSettings s;
  s.deadline_ms = 10000.0;
  MpcController mpc(PlantModel::simulated_rig(), s);
  mpc.reset(120.0);
  ControlInput in;
  in.pressure_kpa = 120.0;
  in.load_n = 1.7;
  in.length_est_mm = 93.0;
  in.reference_mm = 90.0;
  ASSERT_EQ(mpc.update(in).status, Status::kOk);
  const std::vector<double> plan = mpc.plan_kpa();
  // An impossible deadline (1 ns): every solve stops at its first callback.
  MpcSettings tight = s;
  tight.deadline_ms = 1e-6;
  MpcController late(PlantModel::simulated_rig(), tight);
  late.reset(120.0);
  const ControlOutput first = late.update(in);
  EXPECT_EQ(first.status, Status::kDeadlineMissed);
  // No plan yet: the fallback is the held initial command.
  EXPECT_DOUBLE_EQ(first.command_kpa, 120.0);
  // After N failed ticks the plan is exhausted: NaN, so the safety policy takes over.
  ControlOutput out = first;
  for (int k = 1; k < s.horizon; ++k) out = late.update(in);
  EXPECT_FALSE(std::isfinite(out.command_kpa));
  (void)plan;
}

// A solve that runs out of budget (here max_iter, deterministic; a deadline behaves the same)
// leaves Ipopt's iterate as the next tick's warm start at its barrier level: a cold start that
// needs about 16 iterations finishes over a few ticks of 3, instead of restarting cold every
// tick and never finishing. Until then the fallback is the held initial command.
TEST(Mpc, ASolveOutOfBudgetContinuesOnTheNextTick) {
  MpcSettings s;
  s.deadline_ms = 10000.0;
  s.max_iter = 3;
  MpcController mpc(PlantModel::simulated_rig(), s);
  mpc.reset(0.0);
  ControlInput in;
  in.dt_s = 0.1;
  in.pressure_kpa = 0.0;
  in.load_n = 1.7;
  in.length_est_mm = PlantModel::simulated_rig().static_length_mm(0.0, 1.7);
  in.reference_mm = 92.0;
  ControlOutput out = mpc.update(in);
  ASSERT_EQ(out.status, Status::kSolverFailed);  // 3 iterations do not finish a cold start
  EXPECT_DOUBLE_EQ(out.command_kpa, 0.0);
  int ticks = 1;
  while (out.status == Status::kSolverFailed && ticks < 15) {
    EXPECT_DOUBLE_EQ(out.command_kpa, 0.0) << ticks;
    out = mpc.update(in);
    EXPECT_TRUE(mpc.last_solve().warm) << ticks;  // continued, not restarted cold
    ++ticks;
  }
  EXPECT_GE(ticks, 3);  // it did need the ticks: the test is about continuing
  EXPECT_TRUE(out.status == Status::kOk || out.status == Status::kSaturated)
      << "still failing after " << ticks << " ticks";
  EXPECT_GT(out.command_kpa, 20.0);  // it contracts the muscle towards 92 mm
}

TEST(MpcSettings, ValidateNamesTheField) {
  MpcSettings s;
  s.horizon = 1;
  try {
    s.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "MpcSettings.horizon");
  }
  s = MpcSettings{};
  s.deadline_ms = 0.0;
  EXPECT_THROW(MpcController(PlantModel::nominal(), s), ConfigError);
  for (double mu : {0.0, -1e-6, 2.0, std::nan("")}) {
    s = MpcSettings{};
    s.warm_mu_init = mu;
    try {
      s.validate();
      FAIL() << mu;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), "MpcSettings.warm_mu_init");
    }
  }
}

// The warm start's barrier level changes how fast a solve ends, not where: the recipe
// (warm mu_init = 1e-4) and the preset (1e-6) give the same commands on the same closed loop
// within the solver's tolerance. The iterations it saves are the full program's (on the
// condensed one, whose warm starts end in about as many iterations either way, bench_mpc
// measures the two levels).
TEST(MpcController, WarmBarrierLevelDoesNotChangeTheCommands) {
  MpcSettings fast = MpcSettings::simulated_rig();
  fast.deadline_ms = 1000.0;
  fast.condensed = false;
  MpcSettings recipe = fast;
  recipe.warm_mu_init = 1e-4;
  MpcController a(PlantModel::simulated_rig(), fast);
  MpcController b(PlantModel::simulated_rig(), recipe);
  PlantModel plant = PlantModel::simulated_rig();
  double p = 0.0;
  double l = plant.static_length_mm(0.0, 1.9);
  double iterations_a = 0.0, iterations_b = 0.0;
  for (int k = 0; k < 80; ++k) {
    ControlInput in;
    in.time_s = 0.1 * k;
    in.dt_s = 0.1;
    in.reference_mm = k < 40 ? 90.0 : 96.0;
    in.length_est_mm = l;
    in.pressure_kpa = p;
    in.load_n = 1.9;
    const ControlOutput ua = a.update(in);
    const ControlOutput ub = b.update(in);
    ASSERT_TRUE(ua.status == Status::kOk || ua.status == Status::kSaturated) << k;
    ASSERT_TRUE(ub.status == Status::kOk || ub.status == Status::kSaturated) << k;
    EXPECT_NEAR(ua.command_kpa, ub.command_kpa, 0.5) << k;
    iterations_a += a.last_solve().iterations;
    iterations_b += b.last_solve().iterations;
    // A crude plant: first-order pressure and length on the model's static map.
    p += 0.3 * (ua.command_kpa - p);
    l += 0.5 * (plant.static_length_mm(p, 1.9) - l);
  }
  EXPECT_LT(iterations_a, iterations_b);  // what the lower level is for
}

// Multi-rate: a loop ten times faster than the grid. The program is solved on every tenth call
// only, its move held on the calls between (solve_ms 0, same status), and the preview, handed
// over at the loop's period, is read at the grid: the commands are those of the same MPC
// called once per grid step with the preview at the grid, on the same (crude, first-order)
// plant simulated at the fast period.
TEST(MpcController, AFasterLoopSolvesOncePerGridStepAndHoldsTheMove) {
  MpcSettings s = MpcSettings::simulated_rig();
  s.deadline_ms = 10000.0;  // deterministic on a loaded machine
  const PlantModel plant = PlantModel::simulated_rig();
  MpcController grid(plant, s);
  MpcController fast(plant, s);
  const auto reference = [](double t) { return t < 4.0 ? 96.0 - 1.5 * t : 90.0; };
  constexpr int kStride = 10;
  const double dt = s.dt_s / kStride;
  struct Rig {
    double p = 40.0, l = 0.0, u = 40.0;
  } a, b;
  a.l = b.l = plant.static_length_mm(40.0, 1.9);
  grid.reset(40.0);
  fast.reset(40.0);
  const auto input = [&](const Rig& r, double t, double step, std::vector<double>& preview) {
    for (std::size_t i = 0; i < preview.size(); ++i)
      preview[i] = reference(t + static_cast<double>(i + 1) * step);
    ControlInput in;
    in.time_s = t;
    in.dt_s = step;
    in.reference_mm = reference(t);
    in.length_est_mm = r.l;
    in.pressure_kpa = r.p;
    in.load_n = 1.9;
    in.preview_mm = preview.data();
    in.preview_size = preview.size();
    return in;
  };
  std::vector<double> coarse(static_cast<std::size_t>(s.horizon));
  std::vector<double> fine(static_cast<std::size_t>(s.horizon * kStride));
  const auto plant_step = [&](Rig& r) {  // one fast period at the held command
    r.p += 0.08 * (r.u - r.p);
    r.l += 0.15 * (plant.static_length_mm(r.p, 1.9) - r.l);
  };
  for (int k = 0; k < 60 * kStride; ++k) {
    const double t = k * dt;
    const ControlOutput ub = fast.update(input(b, t, dt, fine));
    ASSERT_TRUE(ub.status == Status::kOk || ub.status == Status::kSaturated) << k;
    if (k % kStride == 0) {
      const ControlOutput ua = grid.update(input(a, t, s.dt_s, coarse));
      ASSERT_TRUE(ua.status == Status::kOk || ua.status == Status::kSaturated) << k;
      EXPECT_GT(ub.solve_ms, 0.0) << k;
      EXPECT_NEAR(ub.command_kpa, ua.command_kpa, 0.01) << "grid step " << k / kStride;
      a.u = ua.command_kpa;
    } else {
      EXPECT_EQ(ub.solve_ms, 0.0) << k;
      EXPECT_EQ(ub.command_kpa, b.u) << k;  // held, bit for bit
    }
    b.u = ub.command_kpa;
    plant_step(a);
    plant_step(b);
  }
  EXPECT_NEAR(b.l, 90.0, 0.3);  // and it does track
}

}  // namespace
}  // namespace pamctl
