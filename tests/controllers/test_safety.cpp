#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/error.hpp>

namespace pamctl {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The command limits have one owner (command_limits.hpp): the same name, unit and help in
// every struct that bounds a command; each keeps its own default.
template <class S>
std::string describe(const char* name) {
  std::string d;
  S::fields().for_each([&](const auto& f) {
    if (std::string(f.name) == name) d = std::string(f.unit) + " | " + f.help;
  });
  return d;
}

TEST(CommandLimits, OneDefinitionForEveryStructThatBoundsACommand) {
  for (const char* name : {"min_kpa", "max_kpa"}) {
    EXPECT_FALSE(describe<SafetySettings>(name).empty()) << name;
    EXPECT_EQ(describe<PidGains>(name), describe<SafetySettings>(name)) << name;
    EXPECT_EQ(describe<MpcSettings>(name), describe<SafetySettings>(name)) << name;
  }
  EXPECT_EQ(describe<PidGains>("slew_kpa_per_s"), describe<SafetySettings>("rate_kpa_per_s"));
  EXPECT_EQ(describe<MpcSettings>("rate_kpa_per_s"), describe<SafetySettings>("rate_kpa_per_s"));
  EXPECT_EQ(describe<MpcSettings>("reference_rate_mm_per_s"),
            describe<PidGains>("reference_rate_mm_per_s"));
  // The defaults are the structs' own (the figures depend on them).
  EXPECT_EQ(SafetySettings{}.rate_kpa_per_s, 2000.0);
  EXPECT_EQ(MpcSettings{}.rate_kpa_per_s, 500.0);
  EXPECT_TRUE(std::isinf(PidGains{}.slew_kpa_per_s));
}

// A controller whose command range leaves the safety policy's is refused where the loop is
// built, naming the controller's field; inside it (the presets) it passes.
PidGains model_free_gains() {  // no feedforward or schedule: no plant model needed
  PidGains g;
  g.feedforward = false;
  g.gain_schedule = false;
  return g;
}

TEST(SafeController, RefusesAControllerRangeOutsideThePolicys) {
  PidController pid(model_free_gains());
  SafetySettings narrow;
  narrow.max_kpa = 200.0;
  try {
    SafeController safe(pid, narrow);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "PidGains.max_kpa");
    EXPECT_NE(std::string(e.what()).find("above the safety policy's max_kpa 200 kPa"),
              std::string::npos)
        << e.what();
  }
  PidGains low = model_free_gains();
  low.min_kpa = -10.0;
  PidController below(low);
  EXPECT_THROW(SafeController(below, SafetySettings{}), ConfigError);
  EXPECT_NO_THROW(SafeController(pid, SafetySettings{}));
  PidGains inside = model_free_gains();
  inside.min_kpa = 20.0;
  inside.max_kpa = 150.0;
  PidController narrow_pid(inside);
  EXPECT_NO_THROW(SafeController(narrow_pid, narrow));
}

TEST(SafetySettings, ValidateNamesTheField) {
  SafetySettings s;
  s.max_kpa = -1.0;
  try {
    s.validate();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "SafetySettings.max_kpa");
  }
  s = SafetySettings{};
  s.hold_s = -0.1;
  EXPECT_THROW(s.validate(), ConfigError);
  s = SafetySettings{};
  s.rate_kpa_per_s = 0.0;
  EXPECT_THROW(s.validate(), ConfigError);
}

TEST(CommandShaper, ClampsToTheRegulatorRange) {
  SafetySettings s;
  s.rate_kpa_per_s = std::numeric_limits<double>::infinity();
  CommandShaper shaper(s);
  ShapedCommand c = shaper.shape(450.0, true, 0.1);
  EXPECT_DOUBLE_EQ(c.command_kpa, 300.0);
  EXPECT_TRUE(c.clamped);
  EXPECT_EQ(c.status, Status::kSaturated);
  c = shaper.shape(-20.0, true, 0.1);
  EXPECT_DOUBLE_EQ(c.command_kpa, 0.0);
  c = shaper.shape(120.0, true, 0.1);
  EXPECT_DOUBLE_EQ(c.command_kpa, 120.0);
  EXPECT_EQ(c.status, Status::kOk);
  EXPECT_FALSE(c.clamped);
}

TEST(CommandShaper, LimitsTheRate) {
  SafetySettings s;
  s.rate_kpa_per_s = 100.0;  // 10 kPa per 0.1 s tick
  CommandShaper shaper(s);
  shaper.reset(50.0);
  EXPECT_DOUBLE_EQ(shaper.shape(200.0, true, 0.1).command_kpa, 60.0);
  EXPECT_DOUBLE_EQ(shaper.shape(200.0, true, 0.1).command_kpa, 70.0);
  EXPECT_DOUBLE_EQ(shaper.shape(0.0, true, 0.1).command_kpa, 60.0);
  EXPECT_EQ(shaper.shape(0.0, true, 0.1).status, Status::kSaturated);
}

TEST(CommandShaper, HoldsThenVentsThenRampsBack) {
  SafetySettings s;
  s.hold_s = 0.3;
  s.rate_kpa_per_s = 500.0;
  CommandShaper shaper(s);
  shaper.reset(150.0);
  for (int k = 0; k < 3; ++k) {  // 0.1, 0.2, 0.3 s invalid: hold
    const ShapedCommand c = shaper.shape(kNan, true, 0.1);
    EXPECT_EQ(c.status, Status::kHolding) << k;
    EXPECT_DOUBLE_EQ(c.command_kpa, 150.0);
  }
  ShapedCommand c = shaper.shape(200.0, false, 0.1);  // 0.4 s: vent
  EXPECT_EQ(c.status, Status::kVented);
  EXPECT_DOUBLE_EQ(c.command_kpa, 0.0);
  EXPECT_TRUE(shaper.vented());
  c = shaper.shape(200.0, true, 0.1);  // valid again: ramps from 0 at 50 kPa per tick
  EXPECT_DOUBLE_EQ(c.command_kpa, 50.0);
  EXPECT_FALSE(shaper.vented());
  // A new invalid period holds the ramped value, not the old one.
  c = shaper.shape(kNan, true, 0.1);
  EXPECT_EQ(c.status, Status::kHolding);
  EXPECT_DOUBLE_EQ(c.command_kpa, 50.0);
}

// A controller that fails on demand, to drive SafeController.
class ScriptedController final : public Controller {
 public:
  ControlOutput update(const ControlInput&) noexcept override {
    ++updates;
    return {command, status, 0.5};
  }
  void reset(double initial) noexcept override {
    ++resets;
    last_reset = initial;
  }
  std::string_view kind() const noexcept override { return "scripted"; }
  double command = 100.0;
  Status status = Status::kOk;
  int updates = 0;
  int resets = 0;
  double last_reset = kNan;
};

TEST(SafeController, InvalidEstimateSkipsTheControllerAndHolds) {
  ScriptedController ctl;
  SafetySettings s;
  s.hold_s = 0.2;
  SafeController safe(ctl, s);
  safe.reset(0.0);
  ControlInput in;
  in.dt_s = 0.1;
  for (int k = 0; k < 5; ++k) (void)safe.update(in);  // ramps to 100 within the rate limit
  ASSERT_DOUBLE_EQ(safe.update(in).command_kpa, 100.0);
  const int updates = ctl.updates;
  in.length_est_mm = kNan;
  ControlOutput out = safe.update(in);
  EXPECT_EQ(out.status, Status::kHolding);
  EXPECT_DOUBLE_EQ(out.command_kpa, 100.0);
  EXPECT_EQ(ctl.updates, updates);  // the controller did not see the NaN
  in.estimate_status = Status::kInvalidInput;
  in.length_est_mm = 95.0;
  (void)safe.update(in);
  out = safe.update(in);
  EXPECT_EQ(out.status, Status::kVented);
  EXPECT_DOUBLE_EQ(out.command_kpa, 0.0);
  // Back: the controller is reset bumplessly to what is applied (0 kPa), then updated.
  in.estimate_status = Status::kOk;
  const int resets = ctl.resets;
  out = safe.update(in);
  EXPECT_EQ(ctl.resets, resets + 1);
  EXPECT_DOUBLE_EQ(ctl.last_reset, 0.0);
  EXPECT_GT(out.command_kpa, 0.0);
}

TEST(SafeController, ControllerFailureIsHeldButFallbackPlansPass) {
  ScriptedController ctl;
  SafeController safe(ctl, SafetySettings{});
  safe.reset(100.0);
  ControlInput in;
  ctl.status = Status::kSolverFailed;  // a defined fallback command: used, status reported
  ctl.command = 110.0;
  ControlOutput out = safe.update(in);
  EXPECT_EQ(out.status, Status::kSolverFailed);
  EXPECT_DOUBLE_EQ(out.command_kpa, 110.0);
  ctl.command = kNan;  // nothing to offer: hold the last command
  out = safe.update(in);
  EXPECT_EQ(out.status, Status::kHolding);
  EXPECT_DOUBLE_EQ(out.command_kpa, 110.0);
}

// Fallback plans for longer than hold_s are vented like no command, but the controller keeps
// running unreset (an MPC continuing a solve over several ticks must not be restarted every
// tick), and its commands pass again as soon as it succeeds, ramped at the rate limit.
TEST(SafeController, AFailingControllerIsVentedButNotResetAndComesBack) {
  ScriptedController ctl;
  SafetySettings s;
  s.hold_s = 0.2;
  s.rate_kpa_per_s = 500.0;
  SafeController safe(ctl, s);
  safe.reset(100.0);
  const int resets = ctl.resets;
  ControlInput in;
  in.dt_s = 0.1;
  ctl.status = Status::kDeadlineMissed;
  ctl.command = 100.0;
  ControlOutput out{};
  for (int k = 0; k < 5; ++k) out = safe.update(in);
  EXPECT_EQ(out.status, Status::kVented);
  EXPECT_DOUBLE_EQ(out.command_kpa, 0.0);
  const int updates = ctl.updates;
  out = safe.update(in);
  EXPECT_EQ(ctl.updates, updates + 1);  // still run every tick
  EXPECT_EQ(ctl.resets, resets);        // and never reset
  ctl.status = Status::kOk;
  ctl.command = 120.0;
  out = safe.update(in);
  EXPECT_EQ(out.status, Status::kSaturated);  // rate-limited on the way back up
  EXPECT_DOUBLE_EQ(out.command_kpa, 50.0);
  EXPECT_EQ(ctl.resets, resets);
  for (int k = 0; k < 3; ++k) out = safe.update(in);
  EXPECT_EQ(out.status, Status::kOk);
  EXPECT_DOUBLE_EQ(out.command_kpa, 120.0);
}

}  // namespace
}  // namespace pamctl
