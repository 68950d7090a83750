// The tool's options that set settings fields are made from the field lists
// (src/tool/field_options.hpp): help, unit, range and default come from the list, and a
// ConfigError for the field is reported naming the option. FieldOptions on its own, then every
// such option of the tool in `--help` with its field's unit.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/loop/closed_loop.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/transport/nodes.hpp>

#include "field_options.hpp"
#include "tool_runner.hpp"

namespace pamctl::tool {
namespace {

TEST(FieldOptions, HelpUnitRangeAndDefaultComeFromTheFieldList) {
  CLI::App app("t");
  MpcSettings ms;
  FieldOptions opts;
  CLI::Option* o = opts.add(&app, "--horizon", ms, &MpcSettings::horizon, "MPC only");
  EXPECT_EQ(o->get_description(),
            "N: prediction and control horizon [ticks], 2 ... 200 ticks; MPC only");
  EXPECT_EQ(o->get_default_str(), "20");
  app.parse(std::vector<std::string>{"7", "--horizon"});  // CLI11 takes them reversed
  EXPECT_EQ(ms.horizon, 7);
  EXPECT_TRUE(opts.given("--horizon"));
}

TEST(FieldOptions, AConfigErrorOfTheFieldNamesTheOption) {
  CLI::App app("t");
  MpcSettings ms;
  FieldOptions opts;
  opts.add(&app, "--horizon", ms, &MpcSettings::horizon);
  opts.also("--reference-rate-mm-s", &PidGains::reference_rate_mm_per_s);
  app.parse(std::vector<std::string>{"1", "--horizon"});
  try {
    opts.validate(ms);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--horizon: setting 'MpcSettings.horizon': got 1, expected 2 ... 200 ticks");
  }
  PidGains g;
  g.reference_rate_mm_per_s = -1.0;
  try {
    opts.validate(g);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--reference-rate-mm-s: setting "
                                          "'PidGains.reference_rate_mm_per_s'",
                                          0),
              0u);
  }
  g = PidGains{};
  g.kp_kpa_per_mm = -1.0;  // a field no option sets passes unchanged
  EXPECT_THROW(opts.validate(g), ConfigError);
}

TEST(FieldOptions, ApplyGivenCopiesOnlyTheGivenOptionsOntoAPreset) {
  CLI::App app("t");
  TrainSettings staged;
  FieldOptions opts;
  opts.add(&app, "--epochs", staged, &TrainSettings::epochs);
  opts.add(&app, "--batch", staged, &TrainSettings::batch);
  app.parse(std::vector<std::string>{"5", "--epochs"});
  TrainSettings s = TrainSettings::fast();
  const int batch = s.batch;
  opts.apply_given(s);
  EXPECT_EQ(s.epochs, 5);
  EXPECT_EQ(s.batch, batch);
  MpcSettings other;  // entries of another struct are not applied to it
  opts.apply_given(other);
  EXPECT_EQ(other.horizon, MpcSettings{}.horizon);
}

// Every option of the tool that sets a settings field: its help line carries the field's unit.
struct Listed {
  std::string command;  // "track", "node control"
  std::string option;   // "--horizon"
  std::string unit;     // the field's unit, from its list
};

template <class S, class T>
Listed listed(const char* command, const char* option, T S::*member) {
  return {command, option, find_field(member).unit};
}

class FieldOptionsTool : public test::ToolTest {};

TEST_F(FieldOptionsTool, EveryFieldOptionIsInHelpWithItsFieldsUnit) {
  using CL = ClosedLoopSettings;
  using SC = SensorCheckSettings;
  using IS = IdentifySettings;
  using TS = TrainSettings;
  using CN = transport::ControlNodeSettings;
  const std::vector<Listed> all = {
      listed("track", "--duration-s", &CL::duration_s),
      listed("track", "--rate-hz", &CL::rate_hz),
      listed("track", "--horizon", &MpcSettings::horizon),
      listed("track", "--deadline-ms", &MpcSettings::deadline_ms),
      listed("track", "--reference-rate-mm-s", &MpcSettings::reference_rate_mm_per_s),
      listed("track", "--no-range-check", &SC::check_range),
      listed("track", "--frozen-after-s", &SC::frozen_after_s),
      listed("track", "--frozen-resolution", &SC::frozen_resolution),
      listed("track", "--frozen-inputs", &SC::frozen_inputs),
      listed("identify", "--basis", &IS::basis_size),
      listed("identify", "--max-dead-time-s", &IS::max_dead_time_s),
      listed("identify", "--prediction-horizon-s", &IS::prediction_horizon_s),
      listed("identify", "--hold-band-kpa", &IS::hold_band_kpa),
      listed("identify", "--max-gap-s", &IS::max_gap_s),
      listed("identify", "--lag-blend-kpa", &IS::lag_blend_kpa),
      listed("identify", "--command-shift", &IS::command_shift_rows),
      listed("identify", "--no-creep", &IS::fit_creep),
      listed("simulate", "--seed", &SimulateOptions::seed),
      listed("simulate", "--rate-hz", &SimulateOptions::rate_hz),
      listed("train", "--epochs", &TS::epochs),
      listed("train", "--batch", &TS::batch),
      listed("train", "--lr", &TS::lr),
      listed("train", "--val-split", &TS::val_split),
      listed("train", "--patience", &TS::patience),
      listed("train", "--seed", &TS::seed),
      listed("train", "--threads", &TS::threads),
      listed("train", "--inputs", &TS::inputs),
      listed("train", "--target", &TS::targets),
      listed("node control", "--horizon", &MpcSettings::horizon),
      listed("node control", "--deadline-ms", &MpcSettings::deadline_ms),
      listed("node control", "--reference-mm", &CN::initial_reference_mm),
      listed("node control", "--preroll-s", &CN::preroll_s),
      listed("node control", "--log", &CN::log_path),
  };
  for (const Listed& l : all) {
    const test::ToolResult r = run(l.command + " --help");
    ASSERT_EQ(r.code, 0) << l.command << ": " << r.err;
    // The option's line and its continuation lines (CLI11 puts the help of a long option name
    // on the next line).
    std::istringstream lines(r.out);
    std::string line, entry;
    bool in = false;
    while (std::getline(lines, line)) {
      const std::string t = line.substr(std::min(line.find_first_not_of(' '), line.size()));
      if (!t.empty() && t[0] == '-') in = t == l.option || t.rfind(l.option + " ", 0) == 0;
      if (in) entry += t + "\n";
    }
    ASSERT_FALSE(entry.empty()) << l.command << " --help lacks " << l.option;
    if (!l.unit.empty()) {
      EXPECT_NE(entry.find("[" + l.unit + "]"), std::string::npos)
          << l.command << " " << l.option << ": no [" << l.unit << "] in: " << entry;
    }
  }
}

}  // namespace
}  // namespace pamctl::tool
