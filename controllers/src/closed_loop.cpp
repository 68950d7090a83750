#include <pamctl/controllers/closed_loop.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <pamctl/error.hpp>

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

}  // namespace

LoopSummary summarize(const std::vector<TickRecord>& log, const std::vector<double>& step_times_s,
                      double settle_fraction, double settle_floor_mm, double step_guard_s) {
  LoopSummary s;
  s.ticks = log.size();
  double se_track = 0.0;
  double se_est = 0.0;
  std::size_t n_track = 0;
  std::size_t n_est = 0;
  double max_err = 0.0;
  std::vector<double> solve;
  solve.reserve(log.size());
  const double dt = log.size() >= 2 ? log[1].time_s - log[0].time_s : 0.0;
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

  // Per-step metrics: each step lasts until the next one (or the end of the log).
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
    m.to_mm = log[i].reference_mm;
    m.from_mm = i > 0 ? log[i - 1].reference_mm : log[i].reference_mm;
    const double size = m.to_mm - m.from_mm;
    const double dir = size >= 0.0 ? 1.0 : -1.0;
    const double band = std::max(settle_fraction * std::abs(size), settle_floor_mm);
    // Overshoot beyond the new level and settling into the band, of one length column; NaN
    // for both where the column has no finite value in the step.
    auto measure = [&](double TickRecord::*length, double& overshoot, double& settling) {
      double last_outside = m.time_s;
      bool any = false;
      bool settled_at_end = false;
      double over = 0.0;
      for (std::size_t j = i; j < log.size() && log[j].time_s < t1; ++j) {
        const double y = log[j].*length;
        if (!std::isfinite(y)) continue;
        any = true;
        over = std::max(over, dir * (y - m.to_mm));
        if (std::abs(y - m.to_mm) > band) {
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
        const double y0 = log[i].*length;
        settling = last_outside == m.time_s && std::abs(y0 - m.to_mm) <= band
                       ? 0.0
                       : last_outside - m.time_s + dt;
      }
    };
    measure(&TickRecord::length_mm, m.overshoot_mm, m.settling_s);
    if (std::isnan(m.overshoot_mm)) m.overshoot_mm = 0.0;  // no true length: nothing measured
    measure(&TickRecord::length_est_mm, m.estimate_overshoot_mm, m.estimate_settling_s);
    s.steps.push_back(m);
  }
  if (!s.steps.empty()) {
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
  return s;
}

ClosedLoop::ClosedLoop(Plant& plant, Estimator& estimator, Controller& controller,
                       const ReferenceSource& reference, const ClosedLoopSettings& settings)
    : plant_(plant),
      estimator_(estimator),
      reference_(reference),
      settings_(settings),
      safe_(controller, settings.safety),
      dt_s_(1.0 / settings.rate_hz),
      run_ticks_(static_cast<std::size_t>(std::ceil(settings.duration_s * settings.rate_hz))) {
  settings_.validate();
  // At least what the controller reads (an MPC's whole horizon at this period).
  preview_.assign(std::max(settings_.preview_ticks, controller.preview_ticks(dt_s_)), 0.0);
  log_.reserve(run_ticks_ + 1);
  step_times_s_.reserve(run_ticks_ + 1);
}

void ClosedLoop::reset(std::uint64_t seed, const LoadProfile& load) {
  plant_.set_load_profile(load);
  plant_.reset(seed);
  estimator_.reset();
  log_.clear();
  step_times_s_.clear();
  // Cold start of the controller (no bumpless: it never commanded this plant); the shaper's
  // rate limit starts from the pre-roll command.
  safe_.reset(settings_.preroll_command_kpa);
  safe_.controller().reset(kNotMeasured);
  last_sample_ = plant_.step(settings_.preroll_command_kpa, dt_s_);
  const auto pre = static_cast<long>(std::lround(settings_.preroll_s * settings_.rate_hz));
  const double r0 = reference_.at(0.0);
  for (long k = 0; k < pre; ++k) {
    const double t = -static_cast<double>(pre - k) * dt_s_;
    double u = settings_.preroll_command_kpa;
    if (settings_.preroll_closed_loop) {
      u = control(t, r0, 0).command_kpa;
    } else {
      (void)estimator_.update(last_sample_);
    }
    last_sample_ = plant_.step(u, dt_s_);
  }
  loop_time_s_ = 0.0;
  tick_index_ = 0;
}

ControlOutput ClosedLoop::control(double t, double reference_mm,
                                  std::size_t preview_in_run) noexcept {
  last_estimate_ = estimator_.update(last_sample_);
  ControlInput in;
  in.time_s = t;
  in.dt_s = dt_s_;
  in.reference_mm = reference_mm;
  in.length_est_mm = last_estimate_.length_mm;
  in.pressure_kpa = last_sample_.pressure_kpa;
  in.load_n = last_sample_.load_n;
  in.estimate_status = last_estimate_.status;
  const std::size_t n = std::min(preview_in_run, preview_.size());
  reference_.preview(t, dt_s_, n, preview_.data());
  std::fill(preview_.begin() + static_cast<std::ptrdiff_t>(n), preview_.end(),
            n > 0 ? preview_[n - 1] : reference_mm);
  in.preview_mm = preview_.data();
  in.preview_size = preview_.size();
  return safe_.update(in);
}

const TickRecord& ClosedLoop::tick() noexcept {
  const double t = loop_time_s_;
  const double reference_mm = reference_.at(t);
  if (!log_.empty() && reference_.jumps_between(t - dt_s_, t) &&
      step_times_s_.size() < step_times_s_.capacity())
    step_times_s_.push_back(t);
  // The preview ends with the run: a jump of the reference after the last tick is never
  // reached, so the controller must not start moving towards it (it would vent in the last
  // 0.35 s before a step up in length that the run never sees).
  const std::size_t in_run = tick_index_ + 1 < run_ticks_ ? run_ticks_ - 1 - tick_index_ : 0;
  const ControlOutput out = control(t, reference_mm, in_run);
  TickRecord rec;
  rec.time_s = t;
  rec.reference_mm = reference_mm;
  rec.length_mm = last_sample_.length_mm;
  rec.length_est_mm = last_estimate_.length_mm;
  rec.command_kpa = out.command_kpa;
  rec.pressure_kpa = last_sample_.pressure_kpa;
  rec.fiber = last_sample_.fiber;
  rec.load_n = last_sample_.load_n;
  rec.solve_ms = out.solve_ms;
  rec.status = out.status;
  // At a limit of the command range: asked for by the controller (0.001 kPa, the MPC's
  // tolerance for an active bound) or clamped there by the safety layer.
  const SafetySettings& range = settings_.safety;
  rec.saturated = safe_.last().clamped || out.command_kpa <= range.min_kpa + 1e-3 ||
                  out.command_kpa >= range.max_kpa - 1e-3;
  if (log_.size() < log_.capacity()) log_.push_back(rec);  // never reallocates
  last_record_ = rec;

  last_sample_ = plant_.step(out.command_kpa, dt_s_);
  ++tick_index_;
  loop_time_s_ = static_cast<double>(tick_index_) * dt_s_;  // no drift from summing dt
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
  const std::size_t n = log_.size();
  std::vector<double> c[9];
  for (auto& v : c) v.reserve(n);
  std::vector<std::string> status;
  status.reserve(n);
  // A faulty sensor's +-inf is logged as "not measured" (an empty field, NaN): the rig-log
  // format has no infinities, and the tick's status says what happened.
  const auto logged = [](double v) { return std::isfinite(v) ? v : kNotMeasured; };
  for (const TickRecord& r : log_) {
    c[0].push_back(r.time_s);
    c[1].push_back(logged(r.reference_mm));
    c[2].push_back(logged(r.length_mm));
    c[3].push_back(logged(r.length_est_mm));
    c[4].push_back(logged(r.command_kpa));
    c[5].push_back(logged(r.pressure_kpa));
    c[6].push_back(logged(r.fiber));
    c[7].push_back(logged(r.load_n));
    c[8].push_back(logged(r.solve_ms));
    status.emplace_back(to_string(r.status));
  }
  Dataset d;
  const char* names[9] = {"time_s",        "reference_mm", "length_mm",
                          "length_est_mm", "command_kpa",  "pressure_kpa",
                          "fiber",         "load_n",       "solve_ms"};
  for (int i = 0; i < 9; ++i) d.set_numeric(names[i], std::move(c[i]));
  d.set_text("status", std::move(status));
  d.metadata.emplace_back("rate_hz", std::to_string(settings_.rate_hz));
  d.metadata.emplace_back("reference", std::string(reference_.kind()));
  d.metadata.emplace_back("estimator", std::string(estimator_.kind()));
  d.metadata.emplace_back("controller", std::string(safe_.controller().kind()));
  return d;
}

}  // namespace pamctl
