// `pamctl identify`: fit the grey-box prediction model (regulator dead time and fill/exhaust
// lags, monotone static map, length lag) to a rig log and write it as a plant file
// (docs/plant-format.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/command_timing.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/loop/pid_tuning.hpp>
#include <pamctl/rig_log.hpp>

#include "field_options.hpp"
#include "tool.hpp"

namespace pamctl::tool {
namespace {

struct IdentifyArgs {
  std::string data;
  std::string out;
  std::string regulator_from;
  IdentifySettings settings;  // the options write into it (field_options.hpp)
  bool tune_pid = false;
  PidTuningSettings tuning;
  FieldOptions opts;
};

// The controllers command 0-300 kPa (SafetySettings) and track runs at 0-3 N: a model fitted on
// less extrapolates there. Said on stderr with the ranges seen, which the plant file keeps
// (fit.pressure_range_kpa, fit.load_range_n) for `track --plant` to check the run's load.
constexpr double kCommandMaxKpa = 300.0;
constexpr double kCoveredFraction = 0.9;  // a pressure range reaching 270 kPa covers the top

void warn_fit_ranges(std::FILE* summary, const std::string& data, const PlantModel& m) {
  std::fprintf(summary, "  data range  pressure %.1f ... %.1f kPa, load %.2f ... %.2f N\n",
               m.fit_pressure_min_kpa, m.fit_pressure_max_kpa, m.fit_load_min_n, m.fit_load_max_n);
  if (m.fit_pressure_max_kpa < kCoveredFraction * kCommandMaxKpa)
    std::fprintf(stderr,
                 "identify: warning: %s: the pressures reach %.1f kPa at most, the controllers "
                 "command up to %.0f kPa: above %.1f kPa the model extrapolates its static map\n",
                 data.c_str(), m.fit_pressure_max_kpa, kCommandMaxKpa, m.fit_pressure_max_kpa);
  std::fprintf(stderr,
               "identify: %s: fitted on loads %.2f ... %.2f N; at other loads the model "
               "extrapolates (track --plant warns when a run's load is outside)\n",
               data.c_str(), m.fit_load_min_n, m.fit_load_max_n);
}

// How the commands were aligned (docs/rig-log.md, "Command timing") and the check on the data:
// the rows by which the pressure follows them. A log whose pressure moves before its command is
// shifted (a warning with the shift that fixes it); one that records no timing may hold the
// following interval's command, which no data can tell from a row more of dead time (a note).
void report_command_timing(std::FILE* summary, const std::string& data_path, const Dataset& data,
                           const PlantModel& m, const IdentifySettings& s, bool shift_given) {
  if (m.fit_command_shift_rows != 0)
    std::fprintf(summary, "  commands    delayed by %d row(s): %s%s\n", m.fit_command_shift_rows,
                 m.fit_command_timing.c_str(), shift_given ? ", with --command-shift" : "");
  const int delay = m.fit_command_delay_rows;
  if (delay == PlantModel::kNoCommandDelay) return;
  const double ts = data.sample_period_s();
  std::fprintf(summary,
               "  alignment   the pressure follows the commands by %d ... %d rows (%.3f ... %.3f "
               "s; dead time fitted %.3f s)\n",
               delay, delay + 1, delay * ts, (delay + 1) * ts, m.dead_time_s);
  if (delay < 0) {
    std::fprintf(stderr,
                 "identify: warning: %s: the pressure moves up to %d row(s) before the "
                 "command_kpa that drives it: the commands look logged %d row(s) late (the "
                 "fitted dead time cannot be negative, so the regulator is wrong); give "
                 "--command-shift %d\n",
                 data_path.c_str(), -delay, -delay, s.command_shift_rows + delay);
  } else if (delay >= 1 && !shift_given && command_timing(data, data_path).assumed) {
    std::fprintf(stderr,
                 "identify: note: %s records no command_timing: its command_kpa is read as the "
                 "command in force during the interval ending at each row (docs/rig-log.md), "
                 "and the pressure follows it by %d ... %d rows. If its rows hold the command "
                 "applied during the following interval instead, one of those rows is the "
                 "log's, not the regulator's: give --command-shift 1 (dead time %.3f s shorter)\n",
                 data_path.c_str(), delay, delay + 1, ts);
  }
}

void run_identify(const IdentifyArgs& a, const CLI::App& cmd) {
  RigLogReadOptions ro;
  // The columns must be there (identify_plant names a missing one), but a value may be empty
  // (a dropout): identify_plant bridges short gaps and splits the run at long ones. Text that
  // is not a number is still refused by the reader, naming line and column. command_kpa is
  // needed to fit the regulator; identify_plant says so if it is missing.
  ro.required = {};
  IdentifySettings s = a.settings;
  // Every option before any file is read (the regulator file is validated with it below).
  a.opts.validate(s);
  if (cmd.count("--pid-rate-hz") > 0 && !a.tune_pid)
    throw UsageError("--pid-rate-hz: only used with --tune-pid");
  a.opts.validate(a.tuning);
  check_input_file("--data", a.data);
  const bool regulator_given = cmd.count("--regulator-from") > 0;
  if (regulator_given)  // a given "" is refused, not taken for none
    check_input_file("--regulator-from", a.regulator_from);
  check_outputs({{"--out", a.out}}, {{"--data", a.data}, {"--regulator-from", a.regulator_from}});
  // With the plant file on standard output, the summary goes to stderr.
  std::FILE* const summary = a.out == "-" ? stderr : stdout;
  if (regulator_given) s.regulator_from = load_plant_model(a.regulator_from);
  const Dataset data = read_rig_log(a.data, ro);
  s.validate();
  PlantModel m = identify_plant(data, a.data, s);
  std::vector<ProvenanceInput> inputs = {
      describe_input(a.data, "data", static_cast<long long>(data.rows()))};
  if (!a.regulator_from.empty()) inputs.push_back(describe_input(a.regulator_from, "regulator"));
  m.provenance = provenance(std::move(inputs));
  if (a.tune_pid) {
    const PidTuning t = tune_pid(m, PidGains::simulated_rig(), a.tuning);
    m.pid_kp_kpa_per_mm = t.gains.kp_kpa_per_mm;
    m.pid_ki_kpa_per_mm_s = t.gains.ki_kpa_per_mm_s;
    m.pid_kd_kpa_s_per_mm = t.gains.kd_kpa_s_per_mm;
    m.pid_feedforward_lead_s = t.gains.feedforward_lead_s;
    m.pid_rate_hz = a.tuning.rate_hz;
    m.pid_score_mm = t.score_mm;
    m.pid_preset_score_mm = t.start_score_mm;
  }
  save_plant_model(m, a.out);
  std::fprintf(summary, "identify: %zu rows from %s\n", data.rows(), a.data.c_str());
  warn_fit_ranges(summary, a.data, m);
  if (m.fit_rows_interpolated + m.fit_rows_skipped > 0)
    std::fprintf(stderr,
                 "identify: warning: %s: %zu row(s) miss a value the fit needs (the first: data "
                 "row %ld, column %s): %zu bridged by interpolation, %zu left out with their "
                 "runs split there (gaps over --max-gap-s %g s)\n",
                 a.data.c_str(), m.fit_rows_interpolated + m.fit_rows_skipped,
                 m.fit_first_missing_row + 1, m.fit_first_missing_column.c_str(),
                 m.fit_rows_interpolated, m.fit_rows_skipped, s.max_gap_s);
  std::fprintf(summary, "  regulator   dead time %.3f s, fill lag %.3f s, exhaust lag %.3f s ",
               m.dead_time_s, m.pressure_lag_s, m.exhaust_lag_s);
  if (std::isfinite(m.fit_pressure_rmse_kpa))
    std::fprintf(summary, "(one-step RMSE %.2f kPa)", m.fit_pressure_rmse_kpa);
  else
    std::fprintf(summary, "(not checked: the log has no complete command_kpa)");
  if (!a.regulator_from.empty()) std::fprintf(summary, ", from %s", a.regulator_from.c_str());
  std::fprintf(summary, "\n");
  if (std::isfinite(m.pressure_rate_kpa_per_s))
    std::fprintf(summary, "              slew-rate limit %.0f kPa/s\n", m.pressure_rate_kpa_per_s);
  else
    std::fprintf(summary, "              no slew-rate limit\n");
  report_command_timing(summary, a.data, data, m, s, a.opts.given("--command-shift"));
  std::fprintf(summary,
               "  length      lag %.3f s, creep %.2f with %.2f s; static map RMSE %.3f mm, "
               "free-run RMSE %.3f mm\n",
               m.length_lag_s, m.creep_fraction, m.creep_time_s, m.fit_static_rmse_mm,
               m.fit_simulation_rmse_mm);
  std::fprintf(summary, "  static map  %.2f mm at 0 kPa/0 N, %.2f mm at 300 kPa/%.1f N\n",
               m.static_length_mm(0.0, 0.0), m.static_length_mm(300.0, m.load_ref_n), m.load_ref_n);
  if (m.hysteresis_play_mm.empty()) {
    std::fprintf(summary, "  hysteresis  none (%s)\n",
                 !s.fit_hysteresis ? "--no-hysteresis" : "no clear gain");
  } else {
    double offset = 0.0;  // the term's largest size, both branches apart, at high pressure
    for (std::size_t i = 0; i < m.hysteresis_play_mm.size(); ++i)
      offset += m.hysteresis_weights[i] * m.hysteresis_play_mm[i];
    std::fprintf(summary,
                 "  hysteresis  %zu plays %.2f-%.2f mm, half the friction at %.0f kPa, up to "
                 "+-%.2f mm\n",
                 m.hysteresis_play_mm.size(), m.hysteresis_play_mm.front(),
                 m.hysteresis_play_mm.back(), m.hysteresis_pressure_kpa, offset);
  }
  if (a.tune_pid)
    std::fprintf(summary,
                 "  PID         kp %.3g kPa/mm, ki %.3g kPa/(mm s), kd %.3g kPa s/mm, lead %.3g s "
                 "at %g Hz (score %.3f mm, the preset's %.3f mm, on the model and 3 variants)\n",
                 m.pid_kp_kpa_per_mm, m.pid_ki_kpa_per_mm_s, m.pid_kd_kpa_s_per_mm,
                 m.pid_feedforward_lead_s, m.pid_rate_hz, m.pid_score_mm, m.pid_preset_score_mm);
  std::fprintf(summary, "  wrote       %s\n", a.out.c_str());
}

void setup_identify(CLI::App& app) {
  auto a = std::make_shared<IdentifyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "identify", "Fit the MPC prediction model to a rig log; write a plant file (JSON)");
  cmd->add_option("--data", a->data,
                  "Rig log with time_s, command_kpa, pressure_kpa, load_n, length_mm (command_kpa "
                  "not needed with --regulator-from)")
      ->required();
  cmd->add_option("--out", a->out,
                  "Plant file to write (docs/plant-format.md; '-': standard output, the summary "
                  "then goes to stderr)")
      ->required();
  using S = IdentifySettings;
  S& s = a->settings;
  a->opts.add(cmd, "--basis", s, &S::basis_size, "of the static map");
  a->opts.add(cmd, "--max-dead-time-s", s, &S::max_dead_time_s);
  a->opts.add_flag(cmd, "--no-creep", s, &S::fit_creep, false,
                   "Fit first-order length dynamics only (no creep term)");
  a->opts.add_flag(cmd, "--symmetric-lag", s, &S::fit_asymmetric_lag, false,
                   "Fit one regulator lag for filling and exhausting");
  a->opts.add_flag(cmd, "--no-rate-limit", s, &S::fit_rate_limit, false,
                   "Fit no slew-rate limit of the regulator");
  a->opts.add_flag(cmd, "--no-hysteresis", s, &S::fit_hysteresis, false,
                   "Fit no hysteresis term (the MPC's disturbance estimate then absorbs it)");
  a->opts.add(cmd, "--prediction-horizon-s", s, &S::prediction_horizon_s);
  a->opts.add(cmd, "--hold-band-kpa", s, &S::hold_band_kpa, "with --prediction-horizon-s");
  a->opts.add(cmd, "--max-gap-s", s, &S::max_gap_s,
              "a longer gap splits its run (0: always split)");
  cmd->add_option("--regulator-from", a->regulator_from,
                  "Take the regulator (dead time, lags, slew-rate limit) from this plant file "
                  "instead of fitting it; the log then needs no command_kpa (e.g. a hand-turned "
                  "regulator)");
  a->opts.add(cmd, "--lag-blend-kpa", s, &S::lag_blend_kpa,
              "the width of the smooth switch between the fill and exhaust lags");
  a->opts.add(cmd, "--command-shift", s, &S::command_shift_rows,
              "for a log of another tool (docs/rig-log.md, Command timing)");
  cmd->add_flag("--tune-pid", a->tune_pid,
                "Also tune the PID preset's kp, ki, kd and feedforward lead for the model (a few "
                "seconds of closed loops around it, docs/controllers.md); written into the "
                "plant file, used by --plant with --controller pid");
  a->opts.add(cmd, "--pid-rate-hz", a->tuning, &PidTuningSettings::rate_hz,
              "the loop rate of --tune-pid");
  cmd->callback([a, cmd] { run_identify(*a, *cmd); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("identify", pamctl::tool::setup_identify)
