// identify_plant(): the grey-box model fitted to a rig log, step by step (the steps in this
// folder, identify.hpp).

#include <cmath>
#include <string>

#include <pamctl/error.hpp>

#include "../plant_detail.hpp"
#include "identify.hpp"

namespace pamctl {

void IdentifySettings::validate() const {
  if (!std::isfinite(max_dead_time_s) || max_dead_time_s < 0.0 || max_dead_time_s > 5.0)
    throw ConfigError(
        "IdentifySettings.max_dead_time_s",
        "got " + detail::format_number(max_dead_time_s) + ", expected 0 <= value <= 5 s");
  if (basis_size < 2 || basis_size > 40)
    throw ConfigError("IdentifySettings.basis_size",
                      "got " + std::to_string(basis_size) + ", expected 2 ... 40");
  if (!std::isfinite(ridge) || ridge < 0.0)
    throw ConfigError("IdentifySettings.ridge",
                      "got " + detail::format_number(ridge) + ", expected >= 0");
  if (!std::isfinite(asymmetry_min_gain) || asymmetry_min_gain < 0.0 || asymmetry_min_gain >= 1.0)
    throw ConfigError(
        "IdentifySettings.asymmetry_min_gain",
        "got " + detail::format_number(asymmetry_min_gain) + ", expected 0 <= value < 1");
  if (!std::isfinite(prediction_horizon_s) || prediction_horizon_s < 0.0 ||
      prediction_horizon_s > 60.0)
    throw ConfigError(
        "IdentifySettings.prediction_horizon_s",
        "got " + detail::format_number(prediction_horizon_s) + ", expected 0 ... 60 s");
  if (!std::isfinite(lag_blend_kpa) || lag_blend_kpa <= 0.0 || lag_blend_kpa > 100.0)
    throw ConfigError(
        "IdentifySettings.lag_blend_kpa",
        "got " + detail::format_number(lag_blend_kpa) + ", expected 0 < value <= 100 kPa");
  if (!std::isfinite(hysteresis_min_gain) || hysteresis_min_gain < 0.0 ||
      hysteresis_min_gain >= 1.0)
    throw ConfigError(
        "IdentifySettings.hysteresis_min_gain",
        "got " + detail::format_number(hysteresis_min_gain) + ", expected 0 <= value < 1");
  if (!(hold_band_kpa >= 0.0 && hold_band_kpa <= 300.0))
    throw ConfigError("IdentifySettings.hold_band_kpa",
                      "got " + detail::format_number(hold_band_kpa) +
                          ", expected 0 ... 300 kPa (0: all windows)");
  if (!(max_gap_s >= 0.0 && max_gap_s <= 10.0))
    throw ConfigError("IdentifySettings.max_gap_s",
                      "got " + detail::format_number(max_gap_s) + ", expected 0 ... 10 s");
  if (regulator_from) regulator_from->validate();
}

PlantModel identify_plant(const Dataset& data, const std::string& name,
                          const IdentifySettings& settings) {
  settings.validate();
  const identify::FitData fit = identify::collect_runs(data, name, settings);
  PlantModel m;
  m.source = name;
  m.fit_rows_interpolated = fit.interpolated;
  m.fit_rows_skipped = fit.skipped;
  m.fit_first_missing_row = fit.first_missing;
  m.fit_first_missing_column = fit.first_column;
  m.fit_pressure_min_kpa = fit.p_lo;
  m.fit_pressure_max_kpa = fit.p_hi;
  m.fit_load_min_n = fit.f_lo;
  m.fit_load_max_n = fit.f_hi;
  if (settings.regulator_from) {
    const PlantModel& g = *settings.regulator_from;
    m.dead_time_s = g.dead_time_s;
    m.pressure_lag_s = g.pressure_lag_s;
    m.exhaust_lag_s = g.exhaust_lag_s;
    m.lag_blend_kpa = g.lag_blend_kpa;
    m.pressure_rate_kpa_per_s = g.pressure_rate_kpa_per_s;
    // Its one-step error on these data, where they have every command (else not measured).
    if (fit.have_commands) m.fit_pressure_rmse_kpa = std::sqrt(identify::regulator_mse(fit, m));
    m.source = name + " (regulator from " + (g.source.empty() ? "a given model" : g.source) + ")";
  } else {
    identify::fit_regulator(fit, settings, m);
  }
  PlantModel best = identify::fit_length(fit, settings, m);
  identify::fit_hysteresis(fit, settings, best);
  best.validate();
  return best;
}

}  // namespace pamctl
