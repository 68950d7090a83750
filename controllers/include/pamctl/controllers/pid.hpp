#pragma once
/// @file
/// PID length controller for a muscle whose length falls as pressure rises.
///
/// With the length error e = y - r (positive when the muscle is too long, so more pressure is
/// needed) the command is
///   u = u_ff(r, F) + g [kp (y - r0 - b (r - r0)) + kd D] + I,   I' = g ki (y - r),
///   D = filtered d/dt (y - c r)   (c = 0: derivative on measurement, no kick on steps)
/// with r0 the reference at the first tick after reset and g the optional gain schedule
/// (1 by default).
/// with D a first-order filtered backward difference (time constant derivative_filter_s),
/// the integral clamped to [integral_min_kpa, integral_max_kpa], the output clamped to
/// [min_kpa, max_kpa] and slew-limited, and anti-windup by back-calculation
/// (I' += (u_applied - u_unlimited) / tracking_time_s) or by conditional integration (no
/// integration while the output is limited and the error would drive it further).
/// u_ff is optional: the pressure whose static length at the current load is r (the
/// inverse of the identified static map, PlantModel::inverse_static_kpa).
///
/// Two-degree-of-freedom mode (reference_model = true, needs the feedforward): the
/// feedforward is computed from the reference `feedforward_lead_s` ahead (from the preview,
/// compensating the regulator's dead time and lag) and inverts the model's creep as well,
/// u_ff = l_ss^-1(r + a c (r - x_c) / (1 - c)) with x_c the creep state of a copy of the model
/// driven by u_ff (its dead time exact for loop periods >= 1 ms) and a = creep_compensation
/// (1: the creep inverted in full, l_ss^-1((r - c x_c) / (1 - c)); 0: the static map alone,
/// the creep tail then comes in slowly from the start side); that model's length r_m is where the
/// muscle should be if the model were exact, and P, I and D act on y - r_m instead of y - r. The
/// feedback then corrects only what the model gets wrong (hysteresis, load error), so the integral
/// does not wind up during a step and a step settles without the overshoot a PID on y - r needs to
/// unwind its integral. At steady state r_m = r (the static map is inverted exactly), so there is
/// no offset.
///
/// Example:
/// @code
///   pamctl::PidController pid(pamctl::PidGains::simulated_rig(), pamctl::PlantModel::nominal());
///   pamctl::ControlInput in;  in.reference_mm = 92.0;  in.length_est_mm = 97.0;  in.load_n = 1.7;
///   const pamctl::ControlOutput out = pid.update(in);  // out.command_kpa > 0
/// @endcode

#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include <pamctl/controllers/command_limits.hpp>
#include <pamctl/controllers/controller.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/fields.hpp>

namespace pamctl {

/// How the PID keeps its integral from winding up while the output is limited.
enum class AntiWindup {
  kBackCalculation,  ///< feed the limited-minus-unlimited output back into the integral
  kConditional,      ///< stop integrating while limited in the direction of the error
};

/// PID gains and limits. All gains are >= 0; the sign of the plant is handled inside.
struct PidGains {
  double kp_kpa_per_mm = 10.0;       ///< proportional gain [kPa/mm]
  double ki_kpa_per_mm_s = 10.0;     ///< integral gain [kPa/(mm s)]
  double kd_kpa_s_per_mm = 0.0;      ///< derivative gain [kPa s/mm]
  double derivative_filter_s = 0.1;  ///< derivative low-pass time constant [s]
  /// b: share of the reference's change (since the first tick after reset) in the P term,
  /// [0, 1]. Lengths are absolute (~90 mm), so weighting the absolute reference would put a
  /// constant kp (1 - b) r offset into the integral; weighting its change does not.
  double setpoint_weight_p = 1.0;
  double setpoint_weight_d = 0.0;  ///< c: same for the D term, [0, 1] (0: on measurement)
  double min_kpa = 0.0;            ///< output lower limit [kPa]
  double max_kpa = 300.0;          ///< output upper limit [kPa]
  double slew_kpa_per_s = std::numeric_limits<double>::infinity();  ///< output rate limit
  double integral_min_kpa = -300.0;                                 ///< integral clamp, lower [kPa]
  double integral_max_kpa = 300.0;                                  ///< integral clamp, upper [kPa]
  AntiWindup anti_windup = AntiWindup::kBackCalculation;            ///< anti-windup scheme
  double tracking_time_s = 0.5;  ///< back-calculation time constant [s]
  bool feedforward = true;       ///< add the inverse static map (needs a PlantModel)
  /// Reference rate limit [mm/s] (infinity: off): the PID follows a copy of the reference
  /// whose slope is limited, so a step becomes a ramp (less overshoot from the regulator's
  /// lag and the braid friction) while slow references pass unchanged.
  double reference_rate_mm_per_s = std::numeric_limits<double>::infinity();
  /// Gain scheduling (needs a PlantModel): P, D and the integral's increments are scaled by
  /// schedule_slope_mm_per_kpa / |d l_ss / dp| at the feedforward pressure, clamped to
  /// [1 / schedule_max_scale, schedule_max_scale], so that the loop gain stays about constant
  /// although the muscle is ~5x less sensitive at 250 kPa than at 50 kPa (Figure 4).
  bool gain_schedule = false;
  double schedule_slope_mm_per_kpa = 0.1;  ///< plant slope for which the gains are given
  double schedule_max_scale = 6.0;         ///< bound of the schedule factor, >= 1
  double nominal_load_n = 1.9;             ///< load used by the feedforward when input load is NaN
  /// Two-degree-of-freedom mode (see the file comment; needs feedforward and a PlantModel).
  bool reference_model = false;
  /// How far ahead the feedforward looks in the reference preview [s], [0, 10] (0: the current
  /// reference; without a preview the current reference is used).
  double feedforward_lead_s = 0.0;
  /// Two-degree-of-freedom mode: the share a of the model's creep that the feedforward inverts,
  /// [0, 1] (see the file comment). Full inversion reaches a new length fastest, but when the
  /// model's creep is too large or too slow it carries the muscle past the reference, and an
  /// overshoot is sticky: the braid friction holds the length while the pressure swings back.
  /// Below 1 the last part of the approach comes by creep from the start side instead.
  double creep_compensation = 1.0;

  /// The fields, their ranges and help (validate(), Python bindings).
  [[nodiscard]] static auto fields() {
    using S = PidGains;
    const auto weight = [](const char* name, double S::*member, const char* help) {
      return field(name, member, "", help).min(0.0).max(1.0);
    };
    return field_list<S>(
        "PidGains", RangeNotation::kEllipsis,
        field("kp_kpa_per_mm", &S::kp_kpa_per_mm, "", "proportional gain [kPa/mm]").min(0.0),
        field("ki_kpa_per_mm_s", &S::ki_kpa_per_mm_s, "", "integral gain [kPa/(mm s)]").min(0.0),
        field("kd_kpa_s_per_mm", &S::kd_kpa_s_per_mm, "", "derivative gain [kPa s/mm]").min(0.0),
        field("derivative_filter_s", &S::derivative_filter_s, "s",
              "derivative low-pass time constant")
            .min(0.0),
        weight("setpoint_weight_p", &S::setpoint_weight_p,
               "b: share of the reference's change in P"),
        weight("setpoint_weight_d", &S::setpoint_weight_d, "c: same for the D term"),
        min_command_field(&S::min_kpa),  // command_limits.hpp
        max_command_field(&S::max_kpa),
        command_rate_field("slew_kpa_per_s", &S::slew_kpa_per_s).infinity_allowed(),
        field("integral_min_kpa", &S::integral_min_kpa, "kPa", "integral clamp, lower").max(0.0),
        field("integral_max_kpa", &S::integral_max_kpa, "kPa", "integral clamp, upper").min(0.0),
        field("anti_windup", &S::anti_windup, "", "anti-windup scheme"),
        field("tracking_time_s", &S::tracking_time_s, "s", "back-calculation time constant")
            .above(0.0),
        field("feedforward", &S::feedforward, "", "add the inverse static map (needs a model)"),
        reference_rate_field(&S::reference_rate_mm_per_s),
        field("gain_schedule", &S::gain_schedule, "", "gain scheduling (needs a model)"),
        field("schedule_slope_mm_per_kpa", &S::schedule_slope_mm_per_kpa, "",
              "plant slope for which the gains are given")
            .above(0.0),
        field("schedule_max_scale", &S::schedule_max_scale, "", "bound of the schedule factor")
            .min(1.0),
        field("nominal_load_n", &S::nominal_load_n, "N",
              "load used by the feedforward when the input's load is NaN")
            .min(0.0),
        field("reference_model", &S::reference_model, "", "two-degree-of-freedom mode"),
        field("feedforward_lead_s", &S::feedforward_lead_s, "s",
              "how far ahead the feedforward looks in the reference preview")
            .min(0.0)
            .max(10.0),
        weight("creep_compensation", &S::creep_compensation,
               "share of the model's creep the feedforward inverts"));
  }
  /// Throws ConfigError naming the field and its allowed range: gains >= 0 and finite,
  /// derivative_filter_s >= 0, weights in [0, 1], min_kpa < max_kpa, slew_kpa_per_s > 0,
  /// integral_min_kpa <= 0 <= integral_max_kpa, tracking_time_s > 0, nominal_load_n >= 0,
  /// schedule_slope_mm_per_kpa > 0, schedule_max_scale >= 1, creep_compensation in [0, 1].
  void validate() const;

  /// Gains tuned on the rig simulator (SimulatorParams::paper()) at 10 Hz with feedforward
  /// from an identified model (docs/controllers.md has the tuning runs).
  static PidGains simulated_rig();
  /// `base` (the preset by default) with the kp, ki, kd and feedforward lead tuned for `model`
  /// when it has them (a plant file written by `pamctl identify --tune-pid`); else `base`.
  static PidGains for_plant(const PlantModel& model, PidGains base = simulated_rig());
};

/// The PID controller. Real-time safe update(); all state is a handful of doubles.
class PidController final : public Controller {
 public:
  /// Throws ConfigError for invalid gains, and if gains.feedforward is set without a model.
  explicit PidController(const PidGains& gains, std::optional<PlantModel> model = std::nullopt);
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  void reset(double initial_command_kpa = 0.0) noexcept override;
  std::string_view kind() const noexcept override { return "pid"; }
  /// The feedforward's look-ahead at this period, floor(feedforward_lead_s / loop_dt_s) + 2
  /// entries (0 without a lead).
  std::size_t preview_ticks(double loop_dt_s) const noexcept override;
  /// [gains().min_kpa, gains().max_kpa], the output clamp.
  CommandRange command_range() const noexcept override {
    return {gains_.min_kpa, gains_.max_kpa, "PidGains"};
  }

  const PidGains& gains() const noexcept { return gains_; }
  /// Replaces the gains (throws ConfigError if invalid); the state is kept (bumpless).
  void set_gains(const PidGains& gains);
  /// The integral term [kPa] (for tests and logs).
  double integral_kpa() const noexcept { return integral_kpa_; }
  /// The feedforward term of the last update [kPa] (0 without feedforward).
  double feedforward_kpa() const noexcept { return ff_kpa_; }
  /// The gain-schedule factor of the last update (1 without scheduling).
  double schedule_factor() const noexcept { return schedule_; }
  /// The reference model's length r_m of the last update [mm] (the reference without it).
  double reference_model_mm() const noexcept { return r_model_mm_; }

 private:
  // update()'s steps: the model's feedforward and gain schedule for the (rate-limited)
  // reference `r` (sets ff_kpa_ and schedule_, advances the reference model; returns what the
  // feedback compares the estimate with), and the integral's update for the next tick.
  double feedforward(const ControlInput& in, double r, double max_dr, double y, double dt) noexcept;
  void integrate(double error, double u, double unlimited, double dt) noexcept;
  /// Advances derivative_, the filtered derivative of `d_signal` over a step of `dt` (0 on the
  /// first tick: no kick).
  void update_derivative(double d_signal, double dt) noexcept;

  PidGains gains_;
  std::optional<PlantModel> model_;
  double integral_kpa_ = 0.0;
  double derivative_ = 0.0;  // filtered d/dt (y - c r) [mm/s]
  double prev_d_signal_mm_ = 0.0;
  double prev_command_kpa_ = kNotMeasured;
  double ff_kpa_ = 0.0;
  double schedule_ = 1.0;
  double r0_mm_ = 0.0;
  double r_limited_mm_ = 0.0;   // the rate-limited reference
  PlantState reference_state_;  // the reference model's plant state, driven by u_ff
  double r_model_mm_ = 0.0;     // reference model length of the last update
  bool initialised_ = false;
  bool bumpless_ = false;
  double initial_command_kpa_ = 0.0;
};

}  // namespace pamctl
