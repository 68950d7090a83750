// One suite over every controller: the contract of pamctl::Controller.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>

#include "controller_factories.hpp"

namespace pamctl {
namespace {

class ControllerContract : public ::testing::TestWithParam<ControllerFactory> {};

ControlInput at(double ref, double y, double p = 100.0) {
  ControlInput in;
  in.dt_s = 0.1;
  in.reference_mm = ref;
  in.length_est_mm = y;
  in.pressure_kpa = p;
  in.load_n = 1.7;
  return in;
}

TEST_P(ControllerContract, CommandsStayInsideTheRegulatorRange) {
  std::unique_ptr<Controller> c = GetParam().make();
  c->reset(kNotMeasured);
  for (double y : {70.0, 85.0, 92.0, 99.0, 110.0}) {
    for (int k = 0; k < 5; ++k) {
      const ControlOutput out = c->update(at(90.0, y));
      EXPECT_TRUE(std::isfinite(out.command_kpa));
      EXPECT_GE(out.command_kpa, -1e-9);
      EXPECT_LE(out.command_kpa, 300.0 + 1e-9);
    }
  }
}

TEST_P(ControllerContract, TooLongMeansMorePressure) {
  std::unique_ptr<Controller> a = GetParam().make();
  std::unique_ptr<Controller> b = GetParam().make();
  a->reset(100.0);
  b->reset(100.0);
  double ua = 0.0;
  double ub = 0.0;
  for (int k = 0; k < 3; ++k) {
    ua = a->update(at(90.0, 95.0)).command_kpa;  // 5 mm too long
    ub = b->update(at(90.0, 85.0)).command_kpa;  // 5 mm too short
  }
  EXPECT_GT(ua, ub + 1.0);
}

TEST_P(ControllerContract, NonFiniteInputIsReportedNotPropagated) {
  std::unique_ptr<Controller> c = GetParam().make();
  c->reset(80.0);
  (void)c->update(at(90.0, 91.0));
  const ControlOutput out = c->update(at(90.0, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(out.status, Status::kInvalidInput);
  EXPECT_FALSE(std::isfinite(out.command_kpa) &&
               (out.command_kpa < 0.0 || out.command_kpa > 300.0));
}

TEST_P(ControllerContract, ResetIsBumplessAndDeterministic) {
  std::unique_ptr<Controller> c = GetParam().make();
  c->reset(120.0);
  const double first = c->update(at(92.0, 92.0, 120.0)).command_kpa;
  EXPECT_NEAR(first, 120.0, GetParam().bumpless_tolerance_kpa);
  for (int k = 0; k < 10; ++k) (void)c->update(at(88.0, 95.0));
  c->reset(120.0);
  EXPECT_NEAR(c->update(at(92.0, 92.0, 120.0)).command_kpa, first, 1e-6);
  EXPECT_FALSE(c->kind().empty());
}

TEST_P(ControllerContract, TracksOnTheModelPlant) {
  // The loop on a model-exact plant: every controller must get close to a constant reference.
  ModelPlant plant(PlantModel::simulated_rig());
  TruthEstimator truth;
  std::unique_ptr<Controller> c = GetParam().make();
  ReferenceSettings rs;
  rs.hold_s = 1000.0;
  StepReference ref(rs);  // 99 mm for the whole run
  ClosedLoopSettings cs;
  cs.duration_s = 20.0;  // the model's creep (7 s) needs the integral of a plain PID
  cs.preroll_s = 0.0;
  cs.preroll_closed_loop = false;
  ClosedLoop loop(plant, truth, *c, ref, cs);
  (void)loop.run(1, LoadProfile(1.7));
  EXPECT_NEAR(loop.log().back().length_mm, 99.0, 0.05) << GetParam().name;
}

INSTANTIATE_TEST_SUITE_P(AllControllers, ControllerContract,
                         ::testing::ValuesIn(all_controller_factories()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace pamctl
