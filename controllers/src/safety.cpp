#include <pamctl/controllers/safety.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <pamctl/error.hpp>
#include <pamctl/sample.hpp>

namespace pamctl {

void SafetySettings::validate() const { validate_fields(*this); }

CommandShaper::CommandShaper(const SafetySettings& settings) : settings_(settings) {
  settings_.validate();
  reset(settings_.min_kpa);
}

void CommandShaper::reset(double command_kpa) noexcept {
  last_kpa_ = std::isfinite(command_kpa)
                  ? std::clamp(command_kpa, settings_.min_kpa, settings_.max_kpa)
                  : settings_.min_kpa;
  invalid_s_ = 0.0;
  vented_ = false;
}

ShapedCommand CommandShaper::shape(double requested_kpa, bool request_valid, double dt_s) noexcept {
  const double dt = std::isfinite(dt_s) && dt_s > 0.0 ? dt_s : 0.0;
  ShapedCommand out;
  if (!request_valid || !std::isfinite(requested_kpa)) {
    invalid_s_ += dt;
    // The tolerance keeps n ticks of hold_s / n from venting one tick early by rounding.
    if (!vented_ && invalid_s_ <= settings_.hold_s + 1e-9) {
      out.command_kpa = last_kpa_;
      out.status = Status::kHolding;
    } else {
      vented_ = true;
      last_kpa_ = settings_.min_kpa;
      out.command_kpa = last_kpa_;
      out.status = Status::kVented;
    }
    return out;
  }
  invalid_s_ = 0.0;
  vented_ = false;
  double u = std::clamp(requested_kpa, settings_.min_kpa, settings_.max_kpa);
  out.clamped = u != requested_kpa;
  const double max_step = settings_.rate_kpa_per_s * dt;  // inf * dt stays inf
  const double limited = std::clamp(u, last_kpa_ - max_step, last_kpa_ + max_step);
  const bool rate_limited = limited != u;
  u = limited;
  last_kpa_ = u;
  out.command_kpa = u;
  out.status = (out.clamped || rate_limited) ? Status::kSaturated : Status::kOk;
  return out;
}

namespace {

std::string kpa_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g kPa", v);
  return buf;
}

// The controller's command range inside the policy's, or a ConfigError naming the
// controller's field: a controller planning for pressures the policy clamps away would wind
// up (PID) or plan moves it cannot make (MPC), and the clamp would hide it as saturation.
void check_command_range(const Controller& controller, const SafetySettings& safety) {
  const CommandRange r = controller.command_range();
  if (r.settings == nullptr) return;
  if (r.min_kpa < safety.min_kpa)
    throw ConfigError(std::string(r.settings) + ".min_kpa",
                      "the controller commands down to " + kpa_text(r.min_kpa) +
                          ", below the safety policy's min_kpa " + kpa_text(safety.min_kpa) +
                          ": raise the controller's min_kpa to at least it");
  if (r.max_kpa > safety.max_kpa)
    throw ConfigError(std::string(r.settings) + ".max_kpa",
                      "the controller commands up to " + kpa_text(r.max_kpa) +
                          ", above the safety policy's max_kpa " + kpa_text(safety.max_kpa) +
                          ": lower the controller's max_kpa to at most it");
}

}  // namespace

SafeController::SafeController(Controller& controller, const SafetySettings& settings)
    : controller_(controller), shaper_(settings) {
  check_command_range(controller_, settings);
}

void SafeController::reset(double initial_command_kpa, Start start) noexcept {
  shaper_.reset(initial_command_kpa);
  controller_.reset(start == Start::kCold ? kNotMeasured : shaper_.last_command_kpa());
  last_ = ShapedCommand{shaper_.last_command_kpa(), Status::kOk, false};
  controller_status_ = Status::kOk;
  was_invalid_ = false;
  failing_s_ = 0.0;
}

ControlOutput SafeController::update(const ControlInput& in) noexcept {
  const bool estimate_ok = is_usable(in.estimate_status) && std::isfinite(in.length_est_mm) &&
                           std::isfinite(in.reference_mm);
  ControlOutput raw;
  bool valid = false;
  if (estimate_ok) {
    if (was_invalid_) controller_.reset(shaper_.last_command_kpa());
    was_invalid_ = false;
    raw = controller_.update(in);
    controller_status_ = raw.status;
    // A fallback plan (kSolverFailed, kDeadlineMissed) still commands something defined; a
    // controller that has nothing to offer returns NaN or kInvalidInput / kNotConfigured.
    valid = std::isfinite(raw.command_kpa) && raw.status != Status::kInvalidInput &&
            raw.status != Status::kNotConfigured;
    // Fallback plans are fine for a moment, not for good: after hold_s of nothing else the
    // command is held and vented like an invalid one (failing_s_ survives the controller's
    // reset, so a controller that fails again right after it keeps counting).
    const bool fallback =
        raw.status == Status::kSolverFailed || raw.status == Status::kDeadlineMissed || !valid;
    const double dt = std::isfinite(in.dt_s) && in.dt_s > 0.0 ? in.dt_s : 0.0;
    failing_s_ = fallback ? failing_s_ + dt : 0.0;
    if (failing_s_ > shaper_.settings().hold_s) valid = false;
  } else {
    was_invalid_ = true;
    controller_status_ = Status::kInvalidInput;
  }
  // Only a controller that was skipped is reset when it comes back (bumplessly, to what is
  // applied). One that ran but whose command was held or vented keeps its state: an MPC that
  // ran out of budget continues its solve from Ipopt's last iterate, and resetting it every
  // tick would restart it cold each time, so a deadline shorter than a cold solve never
  // finished one and the loop vented for good.
  last_ = shaper_.shape(raw.command_kpa, valid, in.dt_s);
  ControlOutput out;
  out.command_kpa = last_.command_kpa;
  out.solve_ms = raw.solve_ms;
  if (last_.status == Status::kHolding || last_.status == Status::kVented)
    out.status = last_.status;
  else if (raw.status != Status::kOk)
    out.status = raw.status;
  else
    out.status = last_.status;
  return out;
}

}  // namespace pamctl
