// identify_plant(): the grey-box model fitted to a rig log, step by step (the steps in this
// folder, identify.hpp).

#include <cmath>
#include <string>

#include <pamctl/command_timing.hpp>
#include <pamctl/error.hpp>

#include "../plant_detail.hpp"
#include "identify.hpp"

namespace pamctl {

void IdentifySettings::validate() const {
  validate_fields(*this);
  if (regulator_from) regulator_from->validate();
}

PlantModel identify_plant(const Dataset& data, const std::string& name,
                          const IdentifySettings& settings) {
  settings.validate();
  // The commands in the rig-log convention (the one the regulator's discretisation assumes):
  // a log of the following interval would add a row of dead time.
  Dataset aligned = data;
  const CommandTiming timing = align_commands(aligned, name, settings.command_shift_rows);
  const identify::FitData fit = identify::collect_runs(aligned, name, settings);
  PlantModel m;
  m.fit_command_shift_rows = timing.shift_rows;
  m.fit_command_timing = timing.reason;
  if (fit.have_commands)
    m.fit_command_delay_rows = identify::command_delay_rows(
        fit, static_cast<int>(std::ceil(settings.max_dead_time_s / fit.ts)) + 1);
  m.source = name;
  m.fit_rows_interpolated = fit.interpolated;
  m.fit_rows_skipped = fit.skipped;
  m.fit_first_missing_row =
      fit.first_missing < 0
          ? fit.first_missing
          : static_cast<long>(row_before_alignment(
                aligned, static_cast<std::size_t>(fit.first_missing), timing.shift_rows));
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
