// `pamctl identify`: fit the grey-box prediction model (regulator dead time and fill/exhaust
// lags, monotone static map, length lag) to a rig log and write it as a plant file
// (docs/plant-format.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/rig_log.hpp>

#include "tool.hpp"

namespace pamctl::tool {
namespace {

struct IdentifyArgs {
  std::string data;
  std::string out;
  int basis = 9;
  double max_dead_time_s = 1.0;
  bool no_creep = false;
  bool symmetric_lag = false;
  bool no_rate_limit = false;
  bool no_hysteresis = false;
  double lag_blend_kpa = 2.0;
  double prediction_horizon_s = 4.0;
  double hold_band_kpa = 2.0;
  double max_gap_s = IdentifySettings{}.max_gap_s;
  std::string regulator_from;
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

void run_identify(const IdentifyArgs& a, const CLI::App& cmd) {
  RigLogReadOptions ro;
  // The columns must be there (identify_plant names a missing one), but a value may be empty
  // (a dropout): identify_plant bridges short gaps and splits the run at long ones. Text that
  // is not a number is still refused by the reader, naming line and column. command_kpa is
  // needed to fit the regulator; identify_plant says so if it is missing.
  ro.required = {};
  IdentifySettings s;
  s.basis_size = a.basis;
  s.max_dead_time_s = a.max_dead_time_s;
  s.fit_creep = !a.no_creep;
  s.fit_asymmetric_lag = !a.symmetric_lag;
  s.lag_blend_kpa = a.lag_blend_kpa;
  s.fit_rate_limit = !a.no_rate_limit;
  s.fit_hysteresis = !a.no_hysteresis;
  s.prediction_horizon_s = a.prediction_horizon_s;
  s.hold_band_kpa = a.hold_band_kpa;
  s.max_gap_s = a.max_gap_s;
  // Every option before any file is read (the regulator file is validated with it below).
  validate_options([&s] { s.validate(); },
                   {{"IdentifySettings.basis_size", "--basis"},
                    {"IdentifySettings.max_dead_time_s", "--max-dead-time-s"},
                    {"IdentifySettings.lag_blend_kpa", "--lag-blend-kpa"},
                    {"IdentifySettings.prediction_horizon_s", "--prediction-horizon-s"},
                    {"IdentifySettings.hold_band_kpa", "--hold-band-kpa"},
                    {"IdentifySettings.max_gap_s", "--max-gap-s"}});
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
                 m.fit_rows_interpolated, m.fit_rows_skipped, a.max_gap_s);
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
  std::fprintf(summary,
               "  length      lag %.3f s, creep %.2f with %.2f s; static map RMSE %.3f mm, "
               "free-run RMSE %.3f mm\n",
               m.length_lag_s, m.creep_fraction, m.creep_time_s, m.fit_static_rmse_mm,
               m.fit_simulation_rmse_mm);
  std::fprintf(summary, "  static map  %.2f mm at 0 kPa/0 N, %.2f mm at 300 kPa/%.1f N\n",
               m.static_length_mm(0.0, 0.0), m.static_length_mm(300.0, m.load_ref_n), m.load_ref_n);
  if (m.hysteresis_play_mm.empty()) {
    std::fprintf(summary, "  hysteresis  none (%s)\n",
                 a.no_hysteresis ? "--no-hysteresis" : "no clear gain");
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
  cmd->add_option("--basis", a->basis, "Number of logistic basis functions of the static map")
      ->capture_default_str();
  cmd->add_option("--max-dead-time-s", a->max_dead_time_s, "Dead-time search range [s]")
      ->capture_default_str();
  cmd->add_flag("--no-creep", a->no_creep, "Fit first-order length dynamics only (no creep term)");
  cmd->add_flag("--symmetric-lag", a->symmetric_lag,
                "Fit one regulator lag for filling and exhausting");
  cmd->add_flag("--no-rate-limit", a->no_rate_limit, "Fit no slew-rate limit of the regulator");
  cmd->add_flag("--no-hysteresis", a->no_hysteresis,
                "Fit no hysteresis term (the MPC's disturbance estimate then absorbs it)");
  cmd->add_option("--prediction-horizon-s", a->prediction_horizon_s,
                  "Choose the length dynamics by the error of the change predicted over this "
                  "horizon [s] (0: by the free-run error)")
      ->capture_default_str();
  cmd->add_option("--hold-band-kpa", a->hold_band_kpa,
                  "With --prediction-horizon-s: only windows with the pressure held within this "
                  "band [kPa] (0: all)")
      ->capture_default_str();
  cmd->add_option("--max-gap-s", a->max_gap_s,
                  "Rows with an empty needed value are interpolated when the good rows around "
                  "them are at most this far apart [s]; a longer gap splits its run (0: always)")
      ->capture_default_str();
  cmd->add_option("--regulator-from", a->regulator_from,
                  "Take the regulator (dead time, lags, slew-rate limit) from this plant file "
                  "instead of fitting it; the log then needs no command_kpa (e.g. a hand-turned "
                  "regulator)");
  cmd->add_option("--lag-blend-kpa", a->lag_blend_kpa,
                  "Width of the smooth switch between the fill and exhaust lags [kPa]")
      ->capture_default_str();
  cmd->callback([a, cmd] { run_identify(*a, *cmd); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("identify", pamctl::tool::setup_identify)
