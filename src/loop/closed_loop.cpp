#include <pamctl/loop/closed_loop.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/loop/tick_log.hpp>

namespace pamctl {

void ClosedLoopSettings::validate() const { validate_fields(*this); }

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (v[j] - v[i]) * (pos - static_cast<double>(i));
}

// The whole-run figures: tracking and estimation RMSE, worst error, saturation, solve times,
// fallback and safety ticks.
void summarize_ticks(const std::vector<TickRecord>& log, double dt, LoopSummary& s) {
  double se_track = 0.0;
  double se_est = 0.0;
  std::size_t n_track = 0;
  std::size_t n_est = 0;
  double max_err = 0.0;
  std::vector<double> solve;
  solve.reserve(log.size());
  for (const TickRecord& r : log) {
    if (std::isfinite(r.length_mm)) {
      const double e = r.length_mm - r.reference_mm;
      se_track += e * e;
      max_err = std::max(max_err, std::abs(e));
      ++n_track;
      if (std::isfinite(r.length_est_mm)) {
        const double ee = r.length_est_mm - r.length_mm;
        se_est += ee * ee;
        ++n_est;
      }
    }
    if (r.saturated) s.saturation_s += dt;
    if (r.solve_ms > 0.0) solve.push_back(r.solve_ms);  // ticks that solved (multi-rate MPC)
    s.solve_ms_max = std::max(s.solve_ms_max, r.solve_ms);
    if (r.status == Status::kSolverFailed || r.status == Status::kDeadlineMissed)
      ++s.fallback_ticks;
    if (r.status == Status::kHolding || r.status == Status::kVented) ++s.safety_ticks;
  }
  if (n_track) {
    s.tracking_rmse_mm = std::sqrt(se_track / static_cast<double>(n_track));
    s.max_error_mm = max_err;
  }
  if (n_est) s.estimation_rmse_mm = std::sqrt(se_est / static_cast<double>(n_est));
  s.solve_ms_median = percentile(solve, 0.5);
  s.solve_ms_p99 = percentile(solve, 0.99);
}

// One step's window of the log: ticks [first, the first at or after end_s).
struct StepWindow {
  std::size_t first;
  double end_s;
  double dir;   // +1 for a step up in length, -1 down
  double band;  // settling band half-width [mm]
};

// Overshoot beyond the new level and settling into the band of one length column over a step;
// NaN for both where the column has no finite value in the step.
void measure_step(const std::vector<TickRecord>& log, const StepWindow& w, const StepMetrics& m,
                  double dt, double TickRecord::*length, double& overshoot, double& settling) {
  double last_outside = m.time_s;
  bool any = false;
  bool settled_at_end = false;
  double over = 0.0;
  for (std::size_t j = w.first; j < log.size() && log[j].time_s < w.end_s; ++j) {
    const double y = log[j].*length;
    if (!std::isfinite(y)) continue;
    any = true;
    over = std::max(over, w.dir * (y - m.to_mm));
    if (std::abs(y - m.to_mm) > w.band) {
      last_outside = log[j].time_s;
      settled_at_end = false;
    } else {
      settled_at_end = true;
    }
  }
  overshoot = any ? over : kNotMeasured;
  settling = kNotMeasured;
  if (any && settled_at_end) {
    // Settled from the first tick after the last one outside the band.
    const double y0 = log[w.first].*length;
    settling = last_outside == m.time_s && std::abs(y0 - m.to_mm) <= w.band
                   ? 0.0
                   : last_outside - m.time_s + dt;
  }
}

// Per-step metrics: each step lasts until the next one (less the guard) or the end of the log.
void summarize_steps(const std::vector<TickRecord>& log, const std::vector<double>& step_times_s,
                     double settle_fraction, double settle_floor_mm, double step_guard_s, double dt,
                     LoopSummary& s) {
  std::size_t i = 0;
  for (std::size_t k = 0; k < step_times_s.size(); ++k) {
    const double t0 = step_times_s[k];
    const double t1 = k + 1 < step_times_s.size()
                          ? std::max(step_times_s[k + 1] - step_guard_s, t0 + 1e-9)
                          : std::numeric_limits<double>::infinity();
    while (i < log.size() && log[i].time_s < t0) ++i;
    if (i >= log.size()) break;
    StepMetrics m;
    m.time_s = log[i].time_s;
    m.from_mm = i > 0 ? log[i - 1].reference_mm : log[i].reference_mm;
    // The new level: where the reference stops moving the step's way (at once for a jump; at
    // the end of the ramp for a plateau change written as a steep ramp).
    // A ramp may start at the step's tick itself: its first move comes a tick later.
    std::size_t end = i;
    while (end + 1 < log.size() && log[end + 1].time_s < t1 && log[end].reference_mm == m.from_mm)
      ++end;
    const double way = log[end].reference_mm - m.from_mm;
    while (end + 1 < log.size() && log[end + 1].time_s < t1 &&
           (log[end + 1].reference_mm - log[end].reference_mm) * way > 0.0)
      ++end;
    m.to_mm = log[end].reference_mm;
    const double size = m.to_mm - m.from_mm;
    const StepWindow w{i, t1, size >= 0.0 ? 1.0 : -1.0,
                       std::max(settle_fraction * std::abs(size), settle_floor_mm)};
    measure_step(log, w, m, dt, &TickRecord::length_mm, m.overshoot_mm, m.settling_s);
    if (std::isnan(m.overshoot_mm)) m.overshoot_mm = 0.0;  // no true length: nothing measured
    measure_step(log, w, m, dt, &TickRecord::length_est_mm, m.estimate_overshoot_mm,
                 m.estimate_settling_s);
    s.steps.push_back(m);
  }
  if (s.steps.empty()) return;
  s.max_overshoot_mm = 0.0;
  s.max_settling_s = 0.0;
  s.max_estimate_overshoot_mm = 0.0;
  s.max_estimate_settling_s = 0.0;
  // NaN (never settled, or not measured) in any step makes the maximum NaN.
  auto worst = [](double& acc, double v) {
    acc = std::isnan(v) || std::isnan(acc) ? kNotMeasured : std::max(acc, v);
  };
  for (const StepMetrics& m : s.steps) {
    s.max_overshoot_mm = std::max(s.max_overshoot_mm, m.overshoot_mm);
    worst(s.max_settling_s, m.settling_s);
    worst(s.max_estimate_overshoot_mm, m.estimate_overshoot_mm);
    worst(s.max_estimate_settling_s, m.estimate_settling_s);
  }
}

}  // namespace

LoopSummary summarize(const std::vector<TickRecord>& log, const std::vector<double>& step_times_s,
                      double settle_fraction, double settle_floor_mm, double step_guard_s) {
  LoopSummary s;
  s.ticks = log.size();
  const double dt = log.size() >= 2 ? log[1].time_s - log[0].time_s : 0.0;
  summarize_ticks(log, dt, s);
  summarize_steps(log, step_times_s, settle_fraction, settle_floor_mm, step_guard_s, dt, s);
  return s;
}

ClosedLoop::ClosedLoop(Plant& plant, Estimator& estimator, Controller& controller,
                       const ReferenceSource& reference, const ClosedLoopSettings& settings)
    : plant_(plant),
      reference_(reference),
      settings_((settings.validate(), settings)),
      dt_s_(1.0 / settings.rate_hz),
      step_(estimator, controller, settings.safety, settings.preview_ticks, dt_s_),
      run_ticks_(static_cast<std::size_t>(std::ceil(settings.duration_s * settings.rate_hz))) {
  log_.reserve(run_ticks_ + 1);
  step_times_s_.reserve(run_ticks_ + 1);
}

void ClosedLoop::reset(std::uint64_t seed, const LoadProfile& load) {
  plant_.set_load_profile(load);
  plant_.reset(seed);
  log_.clear();
  step_times_s_.clear();
  // Cold start of the controller (no bumpless: it never commanded this plant); the shaper's
  // rate limit starts from the pre-roll command.
  step_.reset(settings_.preroll_command_kpa);
  next_ = StepInput{};
  next_.dt_s = dt_s_;
  next_.sample = plant_.step(settings_.preroll_command_kpa, dt_s_);
  next_.applied_kpa = settings_.preroll_command_kpa;
  const auto pre = static_cast<long>(std::lround(settings_.preroll_s * settings_.rate_hz));
  next_.reference_mm = reference_.at(0.0);
  for (long k = 0; k < pre; ++k) {
    next_.time_s = tick_time_s(k - pre, dt_s_);
    double u = settings_.preroll_command_kpa;
    TickRecord unlogged;
    if (settings_.preroll_closed_loop) {
      step_.hold_preview(next_.reference_mm);
      (void)step_.update(next_, unlogged);
      u = unlogged.command_kpa;
    } else {
      (void)step_.observe(next_, unlogged);
    }
    step_plant(u);
  }
  tick_index_ = 0;
}

void ClosedLoop::step_plant(double command_kpa) noexcept {
  next_.sample = plant_.step(command_kpa, dt_s_);
  next_.applied_kpa = command_kpa;  // the next tick's sample is reached under it
  ++next_.seq;
}

const TickRecord& ClosedLoop::tick() noexcept {
  const double t = tick_time_s(static_cast<std::int64_t>(tick_index_), dt_s_);
  const double reference_mm = reference_.at(t);
  if (!log_.empty() && reference_.jumps_between(t - dt_s_, t) &&
      step_times_s_.size() < step_times_s_.capacity())
    step_times_s_.push_back(t);
  // The preview ends with the run: a jump of the reference after the last tick is never
  // reached, so the controller must not start moving towards it (it would vent in the last
  // 0.35 s before a step up in length that the run never sees).
  const std::size_t in_run = tick_index_ + 1 < run_ticks_ ? run_ticks_ - 1 - tick_index_ : 0;
  next_.time_s = t;
  next_.reference_mm = reference_mm;
  step_.set_preview(reference_, t, dt_s_, in_run, reference_mm);
  TickRecord rec;
  (void)step_.update(next_, rec);
  if (log_.size() < log_.capacity()) log_.push_back(rec);  // never reallocates
  last_record_ = rec;
  step_plant(rec.command_kpa);
  ++tick_index_;
  return last_record_;
}

LoopSummary ClosedLoop::run(std::uint64_t seed, const LoadProfile& load) {
  reset(seed, load);
  for (std::size_t k = 0; k < run_ticks_; ++k) (void)tick();
  return summary();
}

LoopSummary ClosedLoop::summary() const {
  // A jump of the reference just after the log also ends the last step's window (the
  // controller saw it in the preview); summarize() ignores step times beyond the log.
  std::vector<double> steps = step_times_s_;
  if (!log_.empty() && settings_.step_guard_s > 0.0) {
    const double t_end = log_.back().time_s;
    const auto n = static_cast<long>(std::ceil(settings_.step_guard_s / dt_s_));
    for (long k = 1; k <= n; ++k) {
      const double t = t_end + static_cast<double>(k) * dt_s_;
      if (reference_.jumps_between(t - dt_s_, t)) {
        steps.push_back(t);
        break;
      }
    }
  }
  return summarize(log_, steps, settings_.settle_fraction, settings_.settle_floor_mm,
                   settings_.step_guard_s);
}

Dataset ClosedLoop::log_dataset() const {
  Dataset d = tick_log_dataset(log_, closed_loop_log_columns());
  d.metadata.emplace_back("rate_hz", std::to_string(settings_.rate_hz));
  d.metadata.emplace_back("reference", std::string(reference_.kind()));
  d.metadata.emplace_back("estimator", std::string(step_.estimator().kind()));
  d.metadata.emplace_back("controller", std::string(step_.controller().kind()));
  return d;
}

}  // namespace pamctl
