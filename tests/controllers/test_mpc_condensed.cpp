// The MPC's condensed program (controllers/src/mpc_condensed.hpp): its derivatives against
// finite differences, its move blocking, and its solutions against the full program's (both
// solved by Ipopt on the same ticks: the same minimisers).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/sim/simulator.hpp>

#include "../../controllers/src/mpc_condensed.hpp"
#include "program_derivatives.hpp"

namespace pamctl {
namespace {

using detail::MoveBlocking;
using detail::MpcCondensedProblem;

// The derivatives at moves jittered around 130 kPa.
void check_derivatives(const PlantModel& model, MpcSettings s, unsigned seed) {
  MpcCondensedProblem p(model, s);
  test::set_example_tick(p);
  const int n = p.n();
  std::vector<double> x(static_cast<std::size_t>(n));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-60.0, 60.0);
  for (double& v : x) v = 130.0 + jitter(rng);
  // The soft bounds must be active at some lengths and inactive at others.
  std::vector<double> u(static_cast<std::size_t>(s.horizon)), pk(u.size()), y(u.size());
  p.plan(x.data(), u.data(), pk.data(), y.data());
  const double lo = s.length_min_mm - 0.4;
  const auto active = std::count_if(y.begin(), y.end(), [&](double v) { return v < lo; });
  ASSERT_GT(active, 0) << "no soft bound active: move length_min_mm";
  ASSERT_LT(active, static_cast<long>(y.size())) << "every soft bound active";
  // The rate rows are linear: lambda must not change the Hessian, whatever its value.
  test::expect_derivatives_match_finite_differences(p, x, 0.7, std::vector<double>(x.size(), 0.3));
}

TEST(MpcCondensedProblem, GradientAndHessianMatchFiniteDifferences) {
  PlantModel model = PlantModel::simulated_rig();
  model.creep_fraction = 0.35;  // the creep state enters the cost and the adjoint sweep
  model.creep_time_s = 3.0;
  MpcSettings s;
  s.length_min_mm = 90.7;                   // the jittered moves reach below and above it
  for (double dead_time_s : {0.13, 0.2}) {  // fractional: split regulator rows; whole ticks
    model.dead_time_s = dead_time_s;
    for (const auto& [fill_s, exhaust_s, blend_kpa] :
         {std::tuple{0.3, 0.3, 2.0}, std::tuple{0.32, 0.18, 15.0}, std::tuple{0.15, 0.4, 8.0}}) {
      model.pressure_lag_s = fill_s;
      model.exhaust_lag_s = exhaust_s;
      model.lag_blend_kpa = blend_kpa;
      for (const auto& [horizon, blocks] :
           {std::tuple{8, 0}, std::tuple{12, 5}, std::tuple{30, 7}}) {
        SCOPED_TRACE(testing::Message() << "dead time " << dead_time_s << " s, fill " << fill_s
                                        << " s, exhaust " << exhaust_s << " s, blend " << blend_kpa
                                        << " kPa, N " << horizon << ", M " << blocks);
        s.horizon = horizon;
        s.move_blocks = blocks;
        check_derivatives(model, s, 3);
      }
    }
  }
}

TEST(MoveBlocking, KnotsStartAtZeroIncreaseAndInterpolate) {
  for (const auto& [n, m] : {std::tuple{20, 20}, std::tuple{20, 0}, std::tuple{200, 20},
                             std::tuple{30, 29}, std::tuple{5, 1}, std::tuple{200, 200}}) {
    SCOPED_TRACE(testing::Message() << "N " << n << ", M " << m);
    const MoveBlocking b(n, m);
    const int moves = m >= 1 && m <= n ? m : (m < 1 ? 1 : n);
    ASSERT_EQ(b.moves(), moves);
    EXPECT_EQ(b.knot.front(), 0);
    for (int i = 1; i < b.moves(); ++i) EXPECT_GT(b.knot[i], b.knot[i - 1]);
    EXPECT_LE(b.knot.back(), n - 1);
    for (int k = 0; k < n; ++k) {
      const int blk = b.block[static_cast<std::size_t>(k)];
      const double w = b.weight[static_cast<std::size_t>(k)];
      EXPECT_LE(b.knot[static_cast<std::size_t>(blk)], k);
      if (blk + 1 < b.moves()) {
        const int t0 = b.knot[static_cast<std::size_t>(blk)];
        const int t1 = b.knot[static_cast<std::size_t>(blk + 1)];
        EXPECT_LT(k, t1);
        EXPECT_NEAR(w, 1.0 - static_cast<double>(k - t0) / (t1 - t0), 1e-12);
      } else {
        EXPECT_EQ(w, 1.0);  // held after the last knot
      }
    }
    if (m == n) {  // a knot on every tick
      for (int k = 0; k < n; ++k) EXPECT_EQ(b.knot[static_cast<std::size_t>(k)], k);
    }
  }
  // Quadratic spacing: fine steps first, long ones last.
  const MoveBlocking b(200, 20);
  EXPECT_LE(b.knot[1] - b.knot[0], 2);
  EXPECT_GE(b.knot[19] - b.knot[18], 15);
}

// The two programs have the same minimisers: on ticks of a closed loop on the simulator, the
// condensed MPC's plan equals the full one's, tick by tick (both solved tightly, each on the
// same measured input, so the comparison does not drift with the loop).
TEST(MpcCondensedProblem, SolvesToTheFullProgramsPlan) {
  MpcSettings s = MpcSettings::simulated_rig();
  s.deadline_ms = 10000.0;
  s.tol = 1e-9;
  MpcSettings full = s;
  full.condensed = false;
  const PlantModel model = PlantModel::simulated_rig();
  MpcController a(model, s), b(model, full);
  a.reset(0.0);
  b.reset(0.0);
  RigSimulator rig(SimulatorParams::paper(), 4);
  rig.set_load(1.8);
  rig.reset(4);
  Sample sample = rig.step(0.0, 0.1);
  std::vector<double> preview(static_cast<std::size_t>(s.horizon));
  double worst = 0.0;
  for (int t = 0; t < 60; ++t) {
    // A step down to 84 mm, then up to 97 mm: rate bounds active, some hysteresis.
    const double r = t < 30 ? 84.0 : 97.0;
    for (int k = 0; k < s.horizon; ++k)
      preview[static_cast<std::size_t>(k)] = (t + k + 1) < 30 ? 84.0 : 97.0;
    ControlInput in;
    in.time_s = 0.1 * t;
    in.dt_s = 0.1;
    in.reference_mm = r;
    in.preview_mm = preview.data();
    in.preview_size = preview.size();
    in.length_est_mm = sample.length_mm;
    in.pressure_kpa = sample.pressure_kpa;
    in.load_n = sample.load_n;
    const ControlOutput oa = a.update(in);
    const ControlOutput ob = b.update(in);
    ASSERT_TRUE(oa.status == Status::kOk || oa.status == Status::kSaturated) << t;
    ASSERT_TRUE(ob.status == Status::kOk || ob.status == Status::kSaturated) << t;
    for (int k = 0; k < s.horizon; ++k) {
      const auto j = static_cast<std::size_t>(k);
      worst = std::max(worst, std::abs(a.plan_kpa()[j] - b.plan_kpa()[j]));
      EXPECT_NEAR(a.predicted_length_mm()[j], b.predicted_length_mm()[j], 1e-3) << t << "," << k;
    }
    EXPECT_NEAR(oa.command_kpa, ob.command_kpa, 1e-2) << t;
    sample = rig.step(oa.command_kpa, 0.1);
  }
  EXPECT_LT(worst, 0.05) << "largest plan difference [kPa]";
}

// Blocked moves keep the per-tick rate limit: the command ramps between knots.
TEST(MpcCondensedProblem, BlockedPlansKeepTheRateLimitOnEveryTick) {
  MpcSettings s = MpcSettings::simulated_rig();
  s.horizon = 60;
  s.move_blocks = 8;
  s.dt_s = 0.05;
  s.deadline_ms = 10000.0;
  MpcController mpc(PlantModel::simulated_rig(), s);
  mpc.reset(20.0);
  ControlInput in;
  in.dt_s = 0.05;
  in.pressure_kpa = 20.0;
  in.load_n = 1.7;
  in.length_est_mm = 98.5;
  in.reference_mm = 84.0;  // far: wants the rate limit for several ticks
  const ControlOutput out = mpc.update(in);
  ASSERT_TRUE(out.status == Status::kOk || out.status == Status::kSaturated);
  const double step = s.rate_kpa_per_s * s.dt_s;
  double before = 20.0;
  double largest = 0.0;
  for (double u : mpc.plan_kpa()) {
    EXPECT_LE(std::abs(u - before), step + 1e-6);
    largest = std::max(largest, std::abs(u - before));
    before = u;
  }
  EXPECT_GT(largest, 0.9 * step) << "the case must drive the rate limit";
}

}  // namespace
}  // namespace pamctl
