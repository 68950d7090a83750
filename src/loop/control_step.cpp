#include <pamctl/loop/control_step.hpp>

#include <algorithm>
#include <cmath>

namespace pamctl {

ControlStep::ControlStep(Estimator& estimator, Controller& controller, const SafetySettings& safety,
                         std::size_t preview_ticks, double dt_s)
    : estimator_(estimator),
      safe_(controller, safety),
      preview_(std::max(preview_ticks, controller.preview_ticks(dt_s)), kNotMeasured) {}

void ControlStep::reset(double command_kpa) noexcept {
  estimator_.reset();
  safe_.reset(command_kpa, SafeController::Start::kCold);
}

void ControlStep::set_preview(const ReferenceSource& reference, double time_s, double dt_s,
                              std::size_t from_reference, double hold_mm) noexcept {
  const std::size_t n = std::min(from_reference, preview_.size());
  reference.preview(time_s, dt_s, n, preview_.data());
  std::fill(preview_.begin() + static_cast<std::ptrdiff_t>(n), preview_.end(),
            n > 0 ? preview_[n - 1] : hold_mm);
}

void ControlStep::hold_preview(double reference_mm) noexcept {
  std::fill(preview_.begin(), preview_.end(), reference_mm);
}

Estimate ControlStep::estimate(const StepInput& in, TickRecord& record) noexcept {
  const Estimate e = estimator_.update(in.sample);
  record.time_s = in.time_s;
  record.seq = in.seq;
  record.reference_mm = in.reference_mm;
  record.length_mm = in.sample.length_mm;
  record.length_est_mm = e.length_mm;
  record.pressure_kpa = in.sample.pressure_kpa;
  record.fiber = in.sample.fiber;
  record.load_n = in.sample.load_n;
  record.applied_kpa = in.applied_kpa;
  record.estimate_status = e.status;
  return e;
}

Status ControlStep::update(const StepInput& in, TickRecord& record) noexcept {
  const Estimate e = estimate(in, record);
  ControlInput c;
  c.time_s = in.time_s;
  c.dt_s = in.dt_s;
  c.reference_mm = in.reference_mm;
  c.length_est_mm = e.length_mm;
  c.pressure_kpa = in.sample.pressure_kpa;
  c.load_n = in.sample.load_n;
  c.estimate_status = e.status;
  c.preview_mm = preview_.data();
  c.preview_size = preview_.size();
  const ControlOutput out = safe_.update(c);
  record.command_kpa = out.command_kpa;
  record.solve_ms = out.solve_ms;
  record.status = out.status;
  // At a limit of the command range: asked for by the controller (0.001 kPa, the MPC's
  // tolerance for an active bound) or clamped there by the safety layer.
  const SafetySettings& range = safe_.shaper().settings();
  record.saturated = safe_.last().clamped || out.command_kpa <= range.min_kpa + 1e-3 ||
                     out.command_kpa >= range.max_kpa - 1e-3;
  return record.status;
}

Status ControlStep::observe(const StepInput& in, TickRecord& record) noexcept {
  const Estimate e = estimate(in, record);
  record.command_kpa = kNotMeasured;
  record.solve_ms = 0.0;
  record.status = e.status;
  record.saturated = false;
  return record.status;
}

}  // namespace pamctl
