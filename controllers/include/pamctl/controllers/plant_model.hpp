#pragma once
/// @file
/// The grey-box prediction model of the rig that MPC predicts with and PID's feedforward
/// inverts, identified from a rig log by `pamctl identify` (file format: docs/plant-format.md).
///
/// Model (continuous time, controller-rate discretisation in the MPC):
///   regulator   dp/dt = k(u_d - p) (u_d - p),   u_d = u(t - dead_time_s),
///               1 / k(e) blends from exhaust_lag_s (e < 0) to pressure_lag_s (fill, e > 0):
///               k(e) = 1/exhaust_lag_s + (1/pressure_lag_s - 1/exhaust_lag_s) sigma(e /
///               lag_blend_kpa) (equal lags: the first-order lag of version-1 plant files)
///   length      l = (1 - c) x_f + c x_c,   dx_f/dt = (l_ss(p, F) - x_f) / length_lag_s,
///                                            dx_c/dt = (l_ss(p, F) - x_c) / creep_time_s
///               (c = creep_fraction: the share of a length change that comes only through the
///               rubber's slow creep; c = 0 is first-order length dynamics)
///   static map  l_ss(p, F) = offset_mm + load_slope_mm_per_n * F
///                            - sum_j [ (1 - f) a_j + f b_j ] * (sigma((p - c_j) / w) - sigma(-c_j
///                            / w))
/// with f = clamp(F / load_ref_n, 0, 1), a_j, b_j >= 0 and sigma the logistic function, so
/// l_ss is smooth and non-increasing in p at every load (more pressure, shorter muscle;
/// Section 2.4, Figure 4).
///   hysteresis  (optional) the braid's friction as a Prandtl-Ishlinskii sum of play operators
///               on the static length, growing with the contact pressure:
///               h = p / (p + p_h) * sum_i w_i (z_i - l_ss),  z_i <- clamp(z_i, l_ss - r_i,
///               l_ss + r_i),  added to the length (none when the lists are empty; what it
///               leaves, and the rest of the model error, the MPC's output-disturbance
///               estimate absorbs).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/plant.hpp>
#include <pamctl/provenance.hpp>
#include <pamctl/status.hpp>

namespace pamctl {

struct PlantState;

/// How a PlantState's length states take the static length l_ss over one step (the
/// discretisation of dx/dt = (l_ss - x) / lag).
enum class LengthHold {
  /// l_ss at the step's end held over the whole step: x <- a x + (1 - a) l_ss(p_end),
  /// a = exp(-dt / lag). ModelPlant (1 ms steps), the PID's reference model, identification.
  kZeroOrder,
  /// l_ss moving linearly from the step's start to its end: x <- a x + w0 l_ss(p_start) +
  /// w1 l_ss(p_end) (exact for the ramp). The MPC's observer, as its program's length rows.
  kFirstOrder,
};

/// The identified model's parameters (units in the names).
struct PlantModel {
  double dead_time_s = 0.05;  ///< regulator dead time [s]
  /// Regulator + line first-order lag while filling (command above the pressure) [s]; in
  /// version-1 plant files the only lag, for both directions.
  double pressure_lag_s = 0.2;
  double exhaust_lag_s = 0.2;  ///< the lag while exhausting (command below the pressure) [s]
  double lag_blend_kpa = 2.0;  ///< width of the smooth switch between the two lags [kPa], > 0
  /// The regulator's slew-rate limit |dp/dt| [kPa/s], > 0 (infinity: none). Simulated by
  /// ModelPlant and the PID's reference model; the MPC's prediction leaves it out (its own
  /// command-rate bound keeps the regulator below it in most moves).
  double pressure_rate_kpa_per_s = std::numeric_limits<double>::infinity();
  double length_lag_s = 0.05;        ///< fast length dynamics [s]
  double creep_fraction = 0.0;       ///< c: share of the length change that creeps, [0, 0.9]
  double creep_time_s = 4.0;         ///< creep time constant [s], > length_lag_s
  double offset_mm = 100.0;          ///< l_ss at 0 kPa and 0 N [mm]
  double load_slope_mm_per_n = 0.5;  ///< l_ss change per newton of load at 0 kPa [mm/N]
  double load_ref_n = 3.0;           ///< load at which the b_j weights apply fully [N]
  double width_kpa = 40.0;           ///< logistic width w [kPa]
  std::vector<double> centers_kpa;   ///< logistic centres c_j [kPa]
  std::vector<double> low_load_mm;   ///< a_j [mm], >= 0 (weights at F = 0)
  std::vector<double> high_load_mm;  ///< b_j [mm], >= 0 (weights at F = load_ref_n)

  /// Hysteresis play half-widths r_i [mm] (> 0; empty: no hysteresis), at most
  /// kMaxHysteresisElements.
  std::vector<double> hysteresis_play_mm;
  std::vector<double> hysteresis_weights;  ///< w_i [-], >= 0, one per play
  double hysteresis_pressure_kpa = 60.0;   ///< p_h: pressure of half the friction [kPa], > 0
  static constexpr std::size_t kMaxHysteresisElements = 8;

  /// Fit quality recorded by identify() (informative; NaN when unknown).
  double fit_static_rmse_mm = kNotMeasured;      ///< l_ss residual on the data [mm]
  double fit_simulation_rmse_mm = kNotMeasured;  ///< free-run length error on the data [mm]
  double fit_pressure_rmse_kpa = kNotMeasured;   ///< one-step regulator error [kPa]
  /// Rows of the data missing a value identify() needs (sensor dropouts: non-finite values):
  /// those bridged by interpolation (IdentifySettings::max_gap_s) and those left out, their
  /// run split there; and the first such row (0-based data row and column; -1 and empty:
  /// none). The counts are kept in the plant file's "fit" object.
  std::size_t fit_rows_interpolated = 0;
  std::size_t fit_rows_skipped = 0;
  long fit_first_missing_row = -1;
  std::string fit_first_missing_column;
  /// How identify() aligned the data's command_kpa with the rig-log convention (the command
  /// in force during the interval ending at the row; docs/rig-log.md "Command timing"): the
  /// rows the commands were delayed by (the log's command_timing plus
  /// IdentifySettings::command_shift_rows) and how that was decided. Not saved.
  int fit_command_shift_rows = 0;
  std::string fit_command_timing;
  /// The check of that alignment on the data: the whole rows `s` by which the measured
  /// pressure best follows the aligned commands (a linear one-step fit of the pressure on the
  /// commands of rows k-s and k-s+1, for s from -2 up): the dead time is between s and s+1
  /// rows. Negative: the pressure moves before its command, the commands are logged late.
  /// kNoCommandDelay when not checked (no complete commands). Not saved.
  static constexpr int kNoCommandDelay = -1000;
  int fit_command_delay_rows = kNoCommandDelay;
  std::string source;  ///< the data file it came from
  /// The pressures [kPa] and loads [N] of the data identify() fitted on (min and max of the
  /// rows it used; the plant file's "fit.pressure_range_kpa" and "fit.load_range_n"): the
  /// model extrapolates outside them (`pamctl track --plant` warns for a load outside). NaN:
  /// unknown (files written before they were recorded, hand-made models).
  double fit_pressure_min_kpa = kNotMeasured;
  double fit_pressure_max_kpa = kNotMeasured;
  double fit_load_min_n = kNotMeasured;
  double fit_load_max_n = kNotMeasured;
  /// PID gains tuned for this model (`pamctl identify --tune-pid`: tune_pid(),
  /// <pamctl/loop/pid_tuning.hpp>), the plant file's optional "pid" block: kp, ki, kd and the
  /// feedforward lead that PidGains::for_plant() puts into the preset, the loop rate they
  /// were tuned for, and the tuning's score with them and with the preset [mm]. NaN: not tuned.
  double pid_kp_kpa_per_mm = kNotMeasured;
  double pid_ki_kpa_per_mm_s = kNotMeasured;
  double pid_kd_kpa_s_per_mm = kNotMeasured;
  double pid_feedforward_lead_s = kNotMeasured;
  double pid_rate_hz = kNotMeasured;
  double pid_score_mm = kNotMeasured;
  double pid_preset_score_mm = kNotMeasured;
  /// Where the file came from (the optional "provenance" object; docs/plant-format.md). Empty
  /// (not written) unless set, e.g. by `pamctl identify`.
  Provenance provenance;

  /// The fields, with their keys in the plant file (docs/plant-format.md) and their ranges:
  /// the plant file's writer and reader walk this list (version-1 files keep one lag at
  /// regulator.lag_s), and validate() checks every scalar by it (validate_file_fields(), errors
  /// naming the key path). Not in it by key: the fit's [min, max] ranges (two members, one
  /// key), the provenance (its own JSON, pamctl/provenance.hpp), the first missing row and the
  /// command alignment identify() found (not kept in the file). The fit's figures and the tuning's
  /// scores take any value (NaN: not measured); the tuned PID block is all or none, so its ranges
  /// apply once it is there.
  [[nodiscard]] static auto fields() {
    using S = PlantModel;
    using J = JsonUse;
    return field_list<S>(
        "PlantModel", RangeNotation::kInequality,
        field("dead_time_s", &S::dead_time_s, "s", "regulator dead time")
            .min(0)
            .max(5)
            .json("regulator.dead_time_s"),
        field("pressure_lag_s", &S::pressure_lag_s, "s",
              "regulator lag while filling (both ways when equal to exhaust_lag_s)")
            .above(0)
            .max(100)
            .json("regulator.fill_lag_s")
            .json_before(2, "regulator.lag_s"),
        field("exhaust_lag_s", &S::exhaust_lag_s, "s", "regulator lag while exhausting")
            .above(0)
            .max(100)
            .json("regulator.exhaust_lag_s")
            .json_before(2, "regulator.lag_s"),
        field("lag_blend_kpa", &S::lag_blend_kpa, "kPa", "width of the switch between the lags")
            .above(0)
            .max(100)
            .json("regulator.blend_kpa")
            .json_before(2, nullptr),
        field("pressure_rate_kpa_per_s", &S::pressure_rate_kpa_per_s, "kPa/s",
              "regulator slew-rate limit (infinity: none)")
            .above(0)
            .infinity_allowed()
            .json("regulator.rate_limit_kpa_per_s", J::kOptional)
            .json_before(2, nullptr),
        field("length_lag_s", &S::length_lag_s, "s", "fast length dynamics")
            .above(0)
            .max(100)
            .json("length.lag_s"),
        field("creep_fraction", &S::creep_fraction, "", "share of the length change that creeps")
            .min(0)
            .max(0.9)
            .json("length.creep_fraction", J::kOptional),
        field("creep_time_s", &S::creep_time_s, "s", "creep time constant")
            .min([](const S& m) { return m.length_lag_s; }, "length.lag_s")
            .max(1000)
            .json("length.creep_time_s", J::kOptional)
            .json_default([](const S& m) { return std::max(4.0, m.length_lag_s); }),
        field("offset_mm", &S::offset_mm, "mm", "static length at 0 kPa and 0 N")
            .json("static_map.offset_mm"),
        field("load_slope_mm_per_n", &S::load_slope_mm_per_n, "mm/N", "stretch per newton")
            .json("static_map.load_slope_mm_per_n"),
        field("load_ref_n", &S::load_ref_n, "N", "load of the high-load weights")
            .above(0)
            .json("static_map.load_ref_n"),
        field("width_kpa", &S::width_kpa, "kPa", "logistic width")
            .above(0)
            .json("static_map.width_kpa"),
        field("centers_kpa", &S::centers_kpa, "kPa", "logistic centres")
            .json("static_map.centers_kpa"),
        field("low_load_mm", &S::low_load_mm, "mm", "weights at 0 N")
            .json("static_map.low_load_mm"),
        field("high_load_mm", &S::high_load_mm, "mm", "weights at load_ref_n")
            .json("static_map.high_load_mm"),
        field("hysteresis_play_mm", &S::hysteresis_play_mm, "mm",
              "play half-widths (empty: no hysteresis term)")
            .json("hysteresis.play_mm", J::kOpensBlock),
        field("hysteresis_weights", &S::hysteresis_weights, "", "play weights")
            .json("hysteresis.weights"),
        field("hysteresis_pressure_kpa", &S::hysteresis_pressure_kpa, "kPa",
              "pressure of half the friction")
            .above(0)
            .json("hysteresis.pressure_kpa"),
        field("fit_static_rmse_mm", &S::fit_static_rmse_mm, "mm", "static-map residual")
            .any_value()
            .json("fit.static_rmse_mm", J::kInformative),
        field("fit_simulation_rmse_mm", &S::fit_simulation_rmse_mm, "mm", "free-run length error")
            .any_value()
            .json("fit.simulation_rmse_mm", J::kInformative),
        field("fit_pressure_rmse_kpa", &S::fit_pressure_rmse_kpa, "kPa", "one-step regulator error")
            .any_value()
            .json("fit.pressure_rmse_kpa", J::kInformative),
        field("fit_rows_interpolated", &S::fit_rows_interpolated, "",
              "rows missing a needed value that identify bridged by interpolation")
            .json("fit.rows_interpolated", J::kInformative),
        field("fit_rows_skipped", &S::fit_rows_skipped, "",
              "rows missing a needed value that identify left out (runs split there)")
            .json("fit.rows_skipped", J::kInformative),
        field("fit_first_missing_row", &S::fit_first_missing_row, "", "first row missing a value"),
        field("fit_first_missing_column", &S::fit_first_missing_column, "", "its column"),
        field("fit_command_shift_rows", &S::fit_command_shift_rows, "",
              "rows identify delayed the commands by"),
        field("fit_command_timing", &S::fit_command_timing, "", "how that was decided"),
        field("fit_command_delay_rows", &S::fit_command_delay_rows, "",
              "rows by which the pressure best follows the commands (-1000: not checked)"),
        field("source", &S::source, "", "the data file it came from (read: the plant file)")
            .json("fit.source", J::kWriteOnly),
        field("fit_pressure_min_kpa", &S::fit_pressure_min_kpa, "kPa", "lowest fitted pressure")
            .any_value(),
        field("fit_pressure_max_kpa", &S::fit_pressure_max_kpa, "kPa", "highest fitted pressure")
            .any_value(),
        field("fit_load_min_n", &S::fit_load_min_n, "N", "lowest fitted load").any_value(),
        field("fit_load_max_n", &S::fit_load_max_n, "N", "highest fitted load").any_value(),
        field("pid_kp_kpa_per_mm", &S::pid_kp_kpa_per_mm, "kPa/mm",
              "tuned PID (identify --tune-pid; NaN: none): proportional gain")
            .check(
                [](const S& m) { return !m.has_tuned_pid() || (pid_gain_ok(m.pid_kp_kpa_per_mm)); },
                "a finite gain >= 0")
            .json("pid.kp_kpa_per_mm", J::kOpensBlock),
        field("pid_ki_kpa_per_mm_s", &S::pid_ki_kpa_per_mm_s, "kPa/(mm s)",
              "tuned PID: integral gain")
            .check(
                [](const S& m) {
                  return !m.has_tuned_pid() || (pid_gain_ok(m.pid_ki_kpa_per_mm_s));
                },
                "a finite gain >= 0")
            .json("pid.ki_kpa_per_mm_s"),
        field("pid_kd_kpa_s_per_mm", &S::pid_kd_kpa_s_per_mm, "kPa s/mm",
              "tuned PID: derivative gain")
            .check(
                [](const S& m) {
                  return !m.has_tuned_pid() || (pid_gain_ok(m.pid_kd_kpa_s_per_mm));
                },
                "a finite gain >= 0")
            .json("pid.kd_kpa_s_per_mm"),
        field("pid_feedforward_lead_s", &S::pid_feedforward_lead_s, "s",
              "tuned PID: feedforward lead")
            .check(
                [](const S& m) {
                  return !m.has_tuned_pid() ||
                         (m.pid_feedforward_lead_s >= 0 && m.pid_feedforward_lead_s <= 10);
                },
                "0 <= value <= 10 s")
            .json("pid.feedforward_lead_s"),
        field("pid_rate_hz", &S::pid_rate_hz, "Hz", "tuned PID: the loop rate tuned for")
            .check(
                [](const S& m) {
                  return !m.has_tuned_pid() || (m.pid_rate_hz > 0 && m.pid_rate_hz <= 1000);
                },
                "0 < value <= 1000 Hz")
            .json("pid.rate_hz"),
        field("pid_score_mm", &S::pid_score_mm, "mm", "tuned PID: its tuning score")
            .any_value()
            .json("pid.score_mm", J::kInformative),
        field("pid_preset_score_mm", &S::pid_preset_score_mm, "mm",
              "tuned PID: the preset's score on the same runs")
            .any_value()
            .json("pid.preset_score_mm", J::kInformative),
        field("provenance", &S::provenance, "", "where the file came from"));
  }

  /// True if the file's tuned PID block is there: any of its gains or its lead is set.
  [[nodiscard]] bool has_tuned_pid() const noexcept {
    return std::isfinite(pid_kp_kpa_per_mm) || std::isfinite(pid_ki_kpa_per_mm_s) ||
           std::isfinite(pid_kd_kpa_s_per_mm) || std::isfinite(pid_feedforward_lead_s);
  }
  /// A gain of the tuned PID block: finite and >= 0.
  [[nodiscard]] static bool pid_gain_ok(double gain) noexcept {
    return std::isfinite(gain) && gain >= 0.0;
  }

  /// A smooth, hand-made model of a McKibben muscle like the paper's (100 mm at rest, about
  /// 83 mm at 300 kPa, Section 2.4): for tests and as a fallback before identification.
  static PlantModel nominal();
  /// The model identified by `pamctl identify` on the rig simulator's training set
  /// (SimulatorParams::paper(), `pamctl simulate --protocol train --seed 1`); the default
  /// prediction model of `pamctl track` and the PID feedforward.
  static PlantModel simulated_rig();

  /// Throws ModelError(file = `source`, key path) unless every scalar is in its range in
  /// fields() (lags, dead time, creep, widths, the tuned PID block), the basis vectors have
  /// equal non-zero size with weights >= 0 and finite, and the hysteresis lists have equal
  /// sizes (<= 8) with plays > 0 and weights >= 0.
  void validate() const;

  /// The regulator's pressure after `h_s` seconds at the constant (already delayed) command
  /// `command_kpa` from `pressure_kpa` [kPa]: q = u - e exp(-h k(e)), e = u - p (exact for
  /// equal lags, and for a hard fill/exhaust switch), its change clamped to
  /// pressure_rate_kpa_per_s * h (exact for small h). Real-time safe.
  double regulator_step_kpa(double pressure_kpa, double command_kpa, double h_s) const noexcept;
  /// The hysteresis term: moves the play states `z_mm` (hysteresis_play_mm.size() of them)
  /// to the static length `static_mm` and returns h [mm] at `pressure_kpa`; 0 without
  /// hysteresis. Real-time safe.
  double hysteresis_step_mm(double* z_mm, double static_mm, double pressure_kpa) const noexcept;
  /// l_ss(p, F) [mm]. Real-time safe.
  double static_length_mm(double pressure_kpa, double load_n) const noexcept;
  /// d l_ss / dp [mm/kPa] (<= 0). Real-time safe.
  double static_slope_mm_per_kpa(double pressure_kpa, double load_n) const noexcept;
  /// d^2 l_ss / dp^2 [mm/kPa^2]. Real-time safe.
  double static_curvature_mm_per_kpa2(double pressure_kpa, double load_n) const noexcept;
  /// The pressure in [min_kpa, max_kpa] whose static length at `load_n` is closest to
  /// `length_mm` (the inverse static map, for feedforward). Real-time safe (bisection, 60
  /// iterations at most).
  double inverse_static_kpa(double length_mm, double load_n, double min_kpa = 0.0,
                            double max_kpa = 300.0) const noexcept;

  /// A state for this model (Model/Data split: the model is const and shared, each run keeps
  /// its own state), its delay line sized for the dead time at steps of 1 ms or longer, at
  /// rest at 0 kPa and 0 N. Allocates; make it before the loop.
  PlantState make_state(LengthHold hold = LengthHold::kZeroOrder) const;
  /// Puts `state` at rest: pressure `pressure_kpa`, every length state and play at
  /// l_ss(pressure_kpa, load_n), no hysteresis, and every command in the delay line
  /// `command_kpa`. Real-time safe.
  void reset(PlantState& state, double pressure_kpa, double load_n,
             double command_kpa) const noexcept;
  /// The model's step over `dt_s` [s] > 0 at the command `command_kpa` [kPa] and load `load_n`
  /// [N]: the command enters the delay line, the regulator moves the pressure over the step
  /// at the delayed commands (the dead time split into whole steps and a fraction, the older
  /// command for the fraction: zero-order hold), then follow_pressure(). Returns
  /// kInvalidInput (state unchanged) unless dt_s is finite and > 0 and the command finite.
  /// Real-time safe (noexcept, no allocation).
  [[nodiscard]] Status step(PlantState& state, double command_kpa, double load_n,
                            double dt_s) const noexcept;
  /// The length part of step() with the pressure given (e.g. measured): the length states move
  /// over `dt_s` towards l_ss(pressure_kpa, load_n) as state.hold says, then the plays.
  /// Returns kInvalidInput (state unchanged) unless dt_s is finite and > 0 and the pressure
  /// finite. Real-time safe.
  Status follow_pressure(PlantState& state, double pressure_kpa, double load_n,
                         double dt_s) const noexcept;
  /// (1 - c) x_f + c x_c: the model length without the hysteresis term [mm]. Real-time safe.
  double dynamic_length_mm(const PlantState& state) const noexcept;
  /// The model length with the hysteresis term [mm]. Real-time safe.
  double length_mm(const PlantState& state) const noexcept;
};

/// The per-run state of a PlantModel, made by PlantModel::make_state() and moved by its step()
/// and follow_pressure(). Plain data: read it freely; write it only through the model or
/// PlantModel::reset() (the lengths may be set to start elsewhere than at rest).
struct PlantState {
  double pressure_kpa = 0.0;   ///< the regulator's pressure p [kPa]
  double static_mm = 0.0;      ///< l_ss at that pressure and the last load [mm]
  double fast_mm = 0.0;        ///< x_f [mm]
  double creep_mm = 0.0;       ///< x_c [mm]
  double hysteresis_mm = 0.0;  ///< h [mm] (0 without the term)
  std::array<double, PlantModel::kMaxHysteresisElements> play_mm{};  ///< play states z_i [mm]
  /// The commands of past steps [kPa], a ring whose newest entry is at delay_head.
  std::vector<double> delay_kpa;
  std::size_t delay_head = 0;
  LengthHold hold = LengthHold::kZeroOrder;  ///< how the length states are discretised
  /// The discretisation of the last step length (recomputed when dt_s changes).
  struct Discretisation {
    double dt_s = std::numeric_limits<double>::quiet_NaN();
    double a_fast = 0.0, w0_fast = 0.0, w1_fast = 0.0;     ///< fast length: x <- a x + w0 + w1
    double a_creep = 0.0, w0_creep = 0.0, w1_creep = 0.0;  ///< creep length
    std::size_t delay_steps = 0;                           ///< whole steps of the dead time
    double delay_fraction = 0.0;  ///< its fraction of a step, [0, 1) (none below 1e-9)
  } discretisation;
};

/// Reads a plant file (docs/plant-format.md). Throws ModelError naming the file and the
/// offending field (missing, wrong type, out of range) and IoError if it cannot be read.
[[nodiscard]] PlantModel load_plant_model(const std::string& path);
/// Parses plant-file text; `name` is used as the file in errors.
[[nodiscard]] PlantModel parse_plant_model(const std::string& text, const std::string& name);
/// The plant-file text of `model`.
std::string to_json(const PlantModel& model);
/// Writes `model` to `path` atomically. Throws IoError.
void save_plant_model(const PlantModel& model, const std::string& path);

/// Settings of identify().
struct IdentifySettings {
  double max_dead_time_s = 1.0;  ///< dead-time search range [0, max] [s]
  bool fit_creep = true;         ///< also fit creep_fraction and creep_time_s (else c = 0)
  int basis_size = 9;            ///< number of logistic basis functions
  double ridge = 1e-6;           ///< ridge on the basis weights (relative to the data scale)
  /// Fit the hysteresis term to what the length model leaves (kept only if it lowers the
  /// free-run length error's mean square by hysteresis_min_gain, relative).
  bool fit_hysteresis = true;
  double hysteresis_min_gain = 0.1;  ///< [0, 1)
  /// Fit separate fill and exhaust lags; they are kept only if they lower the one-step pressure
  /// error's mean square by at least `asymmetry_min_gain` (relative) over one shared lag.
  bool fit_asymmetric_lag = true;
  double asymmetry_min_gain = 0.02;  ///< relative mean-square gain needed, [0, 1)
  /// Fit the regulator's slew-rate limit (kept only if it lowers the one-step mean square by
  /// asymmetry_min_gain; else infinity). Fitting the lags without it on data where it acts
  /// lengthens them.
  bool fit_rate_limit = true;
  /// How the length dynamics (lag, creep fraction and time) are chosen: 0 by the free-run
  /// length error; > 0 by the error of the length change the model predicts over 1/4 ... 4/4
  /// of this horizon [s] from each sample (the MPC's view: it predicts from the measured
  /// length with the model's offset held as the output disturbance), [0, 60].
  double prediction_horizon_s = 4.0;
  /// With prediction_horizon_s > 0: count only windows over which the pressure stays within
  /// this band of its start [kPa] (0: all windows), [0, 300].
  double hold_band_kpa = 2.0;
  double lag_blend_kpa = 2.0;  ///< PlantModel::lag_blend_kpa of the result [kPa], > 0
  /// Take the regulator (dead time, fill and exhaust lags, their blend, slew-rate limit) from
  /// this model instead of fitting it: for logs without command_kpa (a hand-turned regulator,
  /// a recording of the pressure alone) or to keep a regulator identified on other data. The
  /// rest is fitted from the measured pressure as always; fit_pressure_rmse_kpa is then this
  /// regulator's one-step error on the data where they have every command (else not measured).
  std::optional<PlantModel> regulator_from;
  /// Rows missing a value the fit needs (a sensor dropout: an empty field) are bridged by
  /// linear interpolation in time when the good rows around them are at most this far apart
  /// [s], so the simulation runs through short dropouts; a longer gap splits its run. [0, 10];
  /// 0: every such row splits.
  double max_gap_s = 0.25;
  /// Rows by which the data's command_kpa is delayed before the fit, on top of what the log's
  /// command_timing metadata says (<pamctl/command_timing.hpp>, docs/rig-log.md "Command
  /// timing"): 1 for a log of another tool whose rows hold the command applied during the
  /// following interval (it would add a row of dead time), -1 for one logged a row late.
  /// [-10, 10].
  int command_shift_rows = 0;
  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = IdentifySettings;
    const auto gain = [](const char* name, double S::*member, const char* help) {
      return field(name, member, "", help).min(0.0).below(1.0);
    };
    return field_list<S>(
        "IdentifySettings", RangeNotation::kEllipsis,
        field("max_dead_time_s", &S::max_dead_time_s, "s", "dead-time search range [0, max]")
            .min(0.0)
            .max(5.0),
        field("fit_creep", &S::fit_creep, "", "also fit creep_fraction and creep_time_s"),
        field("basis_size", &S::basis_size, "", "number of logistic basis functions")
            .min(2)
            .max(40),
        field("ridge", &S::ridge, "", "ridge on the basis weights (relative)").min(0.0),
        field("fit_hysteresis", &S::fit_hysteresis, "",
              "fit the hysteresis term (kept if it gains hysteresis_min_gain)"),
        gain("hysteresis_min_gain", &S::hysteresis_min_gain,
             "relative mean-square gain the hysteresis term needs"),
        field("fit_asymmetric_lag", &S::fit_asymmetric_lag, "",
              "fit separate fill and exhaust lags"),
        gain("asymmetry_min_gain", &S::asymmetry_min_gain,
             "relative mean-square gain separate lags (and the rate limit) need"),
        field("fit_rate_limit", &S::fit_rate_limit, "", "fit the regulator's slew-rate limit"),
        field("prediction_horizon_s", &S::prediction_horizon_s, "s",
              "horizon of the length-change error the dynamics are chosen by (0: free run)")
            .min(0.0)
            .max(60.0),
        field("hold_band_kpa", &S::hold_band_kpa, "kPa",
              "pressure band the prediction windows stay in (0: all windows)")
            .min(0.0)
            .max(300.0),
        field("lag_blend_kpa", &S::lag_blend_kpa, "kPa", "PlantModel::lag_blend_kpa of the result")
            .above(0.0)
            .max(100.0),
        field("regulator_from", &S::regulator_from, "",
              "A PlantModel whose regulator is taken instead of fitted (None: fit it from "
              "command_kpa); the data then need no command_kpa."),
        field("max_gap_s", &S::max_gap_s, "s",
              "Longest gap of rows missing a value that is bridged by interpolation.")
            .min(0.0)
            .max(10.0),
        field("command_shift_rows", &S::command_shift_rows, "rows",
              "rows command_kpa is delayed by, on top of the log's command_timing (1: a log "
              "whose rows hold the command of the following interval)")
            .min(-10)
            .max(10));
  }
  /// Throws ConfigError unless 0 <= max_dead_time_s <= 5 and 2 <= basis_size <= 40,
  /// ridge >= 0, 0 <= asymmetry_min_gain < 1, lag_blend_kpa > 0, 0 <= hold_band_kpa <= 300;
  /// ModelError if regulator_from is given and invalid.
  void validate() const;
};

/// Fits the grey-box model to a rig log with columns time_s, command_kpa, pressure_kpa,
/// load_n, length_mm (runs respected: nothing crosses a run boundary). Regulator dead time by
/// grid search and one lag by least squares on the measured pressure, then separate fill and
/// exhaust lags (kept only if they fit clearly better); the length dynamics (lag,
/// creep fraction and time) by a grid search whose every candidate fits the static map by
/// non-negative least squares to the free-run (output-error) length driven by the measured
/// pressure (the model length is linear in the static map's weights), keeping the best; then,
/// with fit_hysteresis, the hysteresis term's weights by NNLS over a grid of plays and pressure
/// scales (docs/plant-format.md). With settings.regulator_from the regulator is taken from that
/// model and command_kpa is not needed. A row missing a value the fit needs (non-finite
/// pressure_kpa, load_n, length_mm, or command_kpa when the regulator is fitted: a dropout)
/// is interpolated from the good rows around it when they are at most
/// settings.max_gap_s apart; otherwise it is left out and splits its run there (nothing is
/// simulated across it; pieces under 3 rows are dropped). A non-finite time_s always splits.
/// Throws DataError naming `name` and the column if a column is missing or the data left are
/// too short or do not excite the pressure range.
PlantModel identify_plant(const Dataset& data, const std::string& name,
                          const IdentifySettings& settings = {});

/// A Plant that simulates a PlantModel at 1 kHz, with optional measurement noise: the
/// model-exact plant for tests (e.g. MPC against its own model) and for quick studies. The
/// fiber field is NaN (this plant has no fiber model; use the truth estimator).
class ModelPlant final : public Plant {
 public:
  /// Throws ModelError if `model` is invalid. `length_noise_mm` and `pressure_noise_kpa` are
  /// standard deviations of Gaussian noise on the returned length and pressure.
  explicit ModelPlant(PlantModel model, double length_noise_mm = 0.0,
                      double pressure_noise_kpa = 0.0);
  void reset(std::uint64_t seed) override;
  Sample step(double command_kpa, double dt_s) noexcept override;
  void set_load(double load_n) override { profile_ = LoadProfile(load_n); }
  void set_load_profile(const LoadProfile& profile) override { profile_ = profile; }
  double time_s() const noexcept override { return time_s_; }

 private:
  PlantModel model_;
  PlantState state_;  // stepped at 1 ms
  double length_noise_mm_;
  double pressure_noise_kpa_;
  LoadProfile profile_{1.2};
  double time_s_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace pamctl
