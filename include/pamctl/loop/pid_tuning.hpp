#pragma once
/// @file
/// PID gains for a new rig, from its identified plant model: a short optimisation of the
/// preset's gains and feedforward lead on closed loops around the model (`pamctl identify`
/// writes the result into the plant file; `--plant` uses it).
///
/// The model is not the rig: its dead time and lags are identified to some tens of percent and
/// its static map is off by about its own free-run error. So the gains are scored on the model
/// and on three variants of it (dead time x1.5 with lags x1.3 and the map `e` long; x0.7 with
/// x0.8 and `e` short; x1.3 with x0.8 and `e` short; `e` = the model's free-run fit RMSE, 0.5 mm
/// when it has none), each tracking a staircase of steps (88-97 mm, both directions) and the
/// triangle, 32 s at `rate_hz` and `load_n`, with the true length in the loop. The score is the
/// RMS of the eight tracking RMSEs; Nelder-Mead searches kp, ki, kd and feedforward_lead_s on a
/// log scale from the starting gains, which also fix everything else (2-DOF mode, feedforward,
/// gain schedule, creep compensation, limits).
///
/// Measured on four simulated rigs (tests/bench/controllers/other_rigs.py --tuned): see
/// docs/controllers.md.
///
/// Example:
/// @code
///   const pamctl::PidTuning t = pamctl::tune_pid(pamctl::load_plant_model("plant.json"));
///   pamctl::PidController pid(t.gains, pamctl::load_plant_model("plant.json"));
/// @endcode

#include <cstddef>

#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/fields.hpp>

namespace pamctl {

/// How tune_pid() scores and searches.
struct PidTuningSettings {
  double rate_hz = 10.0;  ///< the loop rate the gains are for [Hz]
  double load_n = 1.7;    ///< the load of the scoring runs [N]
  int iterations = 80;    ///< Nelder-Mead iterations (each 1-5 scores of 8 runs); 0: score only
  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = PidTuningSettings;
    return field_list<S>(
        "PidTuningSettings", RangeNotation::kEllipsis,
        field("rate_hz", &S::rate_hz, "Hz", "loop rate the gains are for").min(1.0).max(1000.0),
        field("load_n", &S::load_n, "N", "load of the scoring runs").min(0.0).max(10.0),
        field("iterations", &S::iterations, "", "Nelder-Mead iterations").min(0).max(1000));
  }
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// What tune_pid() found.
struct PidTuning {
  PidGains gains;               ///< the starting gains with kp, ki, kd and the lead tuned
  double score_mm = 0.0;        ///< the tuned gains' score (RMS tracking RMSE) [mm]
  double start_score_mm = 0.0;  ///< the starting gains' score, same runs [mm]
  std::size_t runs = 0;         ///< closed loops run
};

/// Tunes `start` (default: the preset) for `model` (see the file comment). Deterministic.
/// Throws ModelError for an invalid model, ConfigError for invalid settings or gains.
PidTuning tune_pid(const PlantModel& model, const PidGains& start = PidGains::simulated_rig(),
                   const PidTuningSettings& settings = {});

}  // namespace pamctl
