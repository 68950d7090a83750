#pragma once
// The steps of identify_plant() (controllers/src/identify/identify.cpp), one file each: the
// data with their gaps bridged (runs.cpp), the regulator (regulator_fit.cpp), the static map
// with the length dynamics and creep (length_fit.cpp), the hysteresis term
// (hysteresis_fit.cpp), and the bounded least squares they share (nnls.cpp). Internal to
// pamctl; not installed.

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/dataset.hpp>

namespace pamctl::identify {

/// One piece of a run: rows with every value the fit needs (gaps bridged).
struct RunData {
  std::vector<double> t, u, p, f, l;
};

/// The data the fit uses, and what was done to get them.
struct FitData {
  std::vector<RunData> runs;
  double ts = 0.0;                ///< the sample period (median of the time steps) [s]
  double p_max = 0.0;             ///< largest pressure, at least 0 [kPa]
  double f_max = 0.0;             ///< largest load, at least 0 [N]
  bool have_commands = false;     ///< every kept row has a command (RunData::u filled)
  std::size_t skipped = 0;        ///< rows left out (their runs split there)
  std::size_t interpolated = 0;   ///< rows bridged by interpolation
  long first_missing = -1;        ///< first row missing a value (-1: none)
  const char* first_column = "";  ///< and the column it misses
  /// Pressure [kPa] and load [N] range of the kept rows (set by collect_runs()).
  double p_lo = 0.0, p_hi = 0.0, f_lo = 0.0, f_hi = 0.0;
};

/// The rows of `data` the fit can use: the needed columns checked, short gaps bridged by
/// linear interpolation, longer ones splitting their run (IdentifySettings::max_gap_s). Throws
/// DataError naming `name` if a column is missing or the data are too short or flat.
FitData collect_runs(const Dataset& data, const std::string& name,
                     const IdentifySettings& settings);

/// min 0.5 x'Gx - b'x with x_i >= 0 for i >= n_free (Lawson-Hanson active set on the normal
/// equations; the first n_free variables are unconstrained).
Eigen::VectorXd nnls(const Eigen::MatrixXd& G, const Eigen::VectorXd& b, int n_free);

/// Mean squared one-step error of the regulator of `m` (dead time, both lags, blend and
/// slew-rate limit) from the commands to the measured pressure.
double regulator_mse(const FitData& data, const PlantModel& m);

/// The whole rows s (from -2 to max_rows) by which the measured pressure best follows the
/// commands: the least-squares fit of p[k+1] on p[k], u[k-s] and u[k+1-s] (exact for a linear
/// regulator whose dead time is between s and s+1 rows) with the smallest residual.
/// PlantModel::kNoCommandDelay without commands or with too few rows.
int command_delay_rows(const FitData& data, int max_rows);

/// Fits the regulator of `m` (dead time, lags, slew-rate limit; fit_pressure_rmse_kpa) to the
/// one-step pressure error from the commands.
void fit_regulator(const FitData& data, const IdentifySettings& settings, PlantModel& m);

/// The model's free run over a run at the period ts (zero-order hold), driven by the measured
/// pressure and load, from rest at the first sample: the length without hysteresis y[i] and
/// the static length lss[i] of every sample (y[0] = lss[0]). `state` is one of the model's.
void free_run(const PlantModel& model, const RunData& r, double ts, PlantState& state,
              std::vector<double>& y, std::vector<double>& lss);

/// Fits the static map and the length dynamics (lag, creep fraction and time) of `m` (whose
/// regulator is set); returns the best model with its fit figures.
PlantModel fit_length(const FitData& data, const IdentifySettings& settings, const PlantModel& m);

/// With settings.fit_hysteresis: adds the hysteresis term to `m` if it clearly lowers the
/// length error.
void fit_hysteresis(const FitData& data, const IdentifySettings& settings, PlantModel& m);

}  // namespace pamctl::identify
