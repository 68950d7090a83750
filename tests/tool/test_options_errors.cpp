// Out-of-range and contradictory settings (docs/errors.md, "Options"): every settings struct's
// validate() refuses them with a ConfigError whose field() names the member and whose message
// names the value and the allowed range. One table over every struct a user fills in.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/sim/simulator.hpp>
#include <pamctl/transport/nodes.hpp>
#include <pamctl/transport/transport.hpp>

namespace pamctl {
namespace {

struct Case {
  std::string what;
  std::function<void()> validate;  // validate() of a default struct with one member changed
  std::string field;               // ConfigError::field()
  std::string value;               // the message shows the bad value
};

template <class S, class F>
std::function<void()> with(F change) {
  return [change] {
    S s;
    change(s);
    s.validate();
  };
}

std::vector<Case> cases() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return {
      // Negative gains.
      {"PID kp < 0", with<PidGains>([](auto& g) { g.kp_kpa_per_mm = -1.0; }),
       "PidGains.kp_kpa_per_mm", "-1"},
      {"PID ki < 0", with<PidGains>([](auto& g) { g.ki_kpa_per_mm_s = -0.5; }),
       "PidGains.ki_kpa_per_mm_s", "-0.5"},
      {"PID kd < 0", with<PidGains>([](auto& g) { g.kd_kpa_s_per_mm = -2.0; }),
       "PidGains.kd_kpa_s_per_mm", "-2"},
      {"PID kp NaN", with<PidGains>([nan](auto& g) { g.kp_kpa_per_mm = nan; }),
       "PidGains.kp_kpa_per_mm", "nan"},
      {"MPC tracking weight < 0", with<MpcSettings>([](auto& s) { s.weight_tracking = -1.0; }),
       "MpcSettings.weight_tracking", "-1"},
      {"MPC du weight < 0", with<MpcSettings>([](auto& s) { s.weight_du = -1e-3; }),
       "MpcSettings.weight_du", "-0.001"},
      // Horizon 0.
      {"MPC horizon 0", with<MpcSettings>([](auto& s) { s.horizon = 0; }), "MpcSettings.horizon",
       "0"},
      {"MPC horizon -3", with<MpcSettings>([](auto& s) { s.horizon = -3; }), "MpcSettings.horizon",
       "-3"},
      // Lookback 0.
      {"training lookback 0", with<TrainSettings>([](auto& s) { s.lookback = 0; }),
       "TrainSettings.lookback", "0"},
      {"training filter window 0", with<TrainSettings>([](auto& s) { s.filter_window = 0; }),
       "TrainSettings.filter_window", "0"},
      {"training epochs 0", with<TrainSettings>([](auto& s) { s.epochs = 0; }),
       "TrainSettings.epochs", "0"},
      // Rate 0.
      {"loop rate 0", with<ClosedLoopSettings>([](auto& s) { s.rate_hz = 0.0; }),
       "ClosedLoopSettings.rate_hz", "0"},
      {"loop rate NaN", with<ClosedLoopSettings>([nan](auto& s) { s.rate_hz = nan; }),
       "ClosedLoopSettings.rate_hz", "nan"},
      {"transport rate 0", with<transport::TransportOptions>([](auto& s) { s.rate_hz = 0.0; }),
       "TransportOptions.rate_hz", "0"},
      {"MPC period 0", with<MpcSettings>([](auto& s) { s.dt_s = 0.0; }), "MpcSettings.dt_s", "0"},
      {"safety rate limit 0", with<SafetySettings>([](auto& s) { s.rate_kpa_per_s = 0.0; }),
       "SafetySettings.rate_kpa_per_s", "0"},
      // Contradictory settings.
      {"safety min above max", with<SafetySettings>([](auto& s) {
         s.min_kpa = 200.0;
         s.max_kpa = 100.0;
       }),
       "SafetySettings.max_kpa", "100"},
      {"PID min equal to max", with<PidGains>([](auto& g) { g.min_kpa = g.max_kpa; }),
       "PidGains.max_kpa", "300"},
      {"MPC length bounds swapped", with<MpcSettings>([](auto& s) {
         s.length_min_mm = 100.0;
         s.length_max_mm = 90.0;
       }),
       "MpcSettings.length_max_mm", "90"},
      {"reference min above max", with<ReferenceSettings>([](auto& s) {
         s.min_mm = 99.0;
         s.max_mm = 85.0;
       }),
       "ReferenceSettings.max_mm", "85"},
      {"training target is also an input",
       with<TrainSettings>([](auto& s) { s.targets = {"fiber"}; }), "TrainSettings.targets",
       "fiber"},
  };
}

TEST(OptionsErrors, ValidateRefusesOutOfRangeAndContradictorySettingsNamingTheField) {
  // The defaults themselves are valid: each case changes one thing only.
  EXPECT_NO_THROW(PidGains{}.validate());
  EXPECT_NO_THROW(MpcSettings{}.validate());
  EXPECT_NO_THROW(TrainSettings{}.validate());
  EXPECT_NO_THROW(ClosedLoopSettings{}.validate());
  EXPECT_NO_THROW(SafetySettings{}.validate());
  EXPECT_NO_THROW(ReferenceSettings{}.validate());
  EXPECT_NO_THROW(transport::TransportOptions{}.validate());
  for (const Case& c : cases()) {
    try {
      c.validate();
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.field(), c.field) << c.what << ": field '" << e.field() << "'";
      EXPECT_NE(msg.find(e.field()), std::string::npos) << c.what << ": " << msg;
      EXPECT_NE(msg.find(c.value), std::string::npos) << c.what << ": value not shown: " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << c.what << ": " << msg;
    } catch (const std::exception& e) {
      ADD_FAILURE() << c.what << ": not a ConfigError: " << e.what();
    }
  }
}

// A pressure limit above the rig's 300 kPa (the paper's regulator maximum, Section 2.4):
// refused by every settings struct that carries one (pamctl::kMaxCommandKpa).
TEST(OptionsErrors, PressureLimitAbove300KpaIsRefused) {
  const std::vector<Case> above = {
      {"safety max 301 kPa", with<SafetySettings>([](auto& s) { s.max_kpa = 301.0; }),
       "SafetySettings.max_kpa", "301"},
      {"PID max 400 kPa", with<PidGains>([](auto& g) { g.max_kpa = 400.0; }), "PidGains.max_kpa",
       "400"},
      {"MPC max 350 kPa", with<MpcSettings>([](auto& s) { s.max_kpa = 350.0; }),
       "MpcSettings.max_kpa", "350"},
  };
  for (const Case& c : above) {
    try {
      c.validate();
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), c.field) << c.what;
      EXPECT_NE(std::string(e.what()).find(c.value), std::string::npos) << e.what();
    }
  }
}

TEST(OptionsErrors, SimulatorAndNodeSettingsNameTheField) {
  SimulatorParams p = SimulatorParams::paper();
  EXPECT_NO_THROW(p.validate());
  p.regulator.dead_time_s = -1.0;
  try {
    p.validate();
    ADD_FAILURE() << "negative dead time accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.field().find("regulator.dead_time_s"), std::string::npos) << e.field();
  }
  transport::ControlNodeSettings n;
  n.preroll_s = -1.0;
  try {
    n.validate();
    ADD_FAILURE() << "negative pre-roll accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "ControlNodeSettings.preroll_s");
  }
  n = {};
  n.safety.max_kpa = 2000.0;
  try {
    n.validate();
    ADD_FAILURE() << "2000 kPa accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "SafetySettings.max_kpa");
  }
}

}  // namespace
}  // namespace pamctl
