#include <pamctl/loop/pid_tuning.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <vector>

#include <pamctl/controllers/reference.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/loop/closed_loop.hpp>

namespace pamctl {

void PidTuningSettings::validate() const { validate_fields(*this); }

namespace {

constexpr std::size_t kParams = 4;  // log kp, log ki, log kd, log lead
using Point = std::array<double, kParams>;

// The model with its dynamics scaled and its static map shifted.
PlantModel variant(const PlantModel& m, double dead, double lag, double offset_mm) {
  PlantModel v = m;
  v.dead_time_s = m.dead_time_s * dead;
  v.pressure_lag_s = m.pressure_lag_s * lag;
  v.exhaust_lag_s = m.exhaust_lag_s * lag;
  v.length_lag_s = m.length_lag_s * lag;
  // creep_time_s must stay above the length lag
  v.creep_time_s = std::max(m.creep_time_s, 1.5 * v.length_lag_s);
  v.offset_mm = m.offset_mm + offset_mm;
  return v;
}

PidGains gains_at(const PidGains& start, const Point& x) {
  PidGains g = start;
  g.kp_kpa_per_mm = std::exp(x[0]);
  g.ki_kpa_per_mm_s = std::exp(x[1]);
  g.kd_kpa_s_per_mm = std::exp(x[2]);
  g.feedforward_lead_s = std::min(10.0, std::exp(x[3]));
  return g;
}

class Scorer {
 public:
  Scorer(const PlantModel& model, const PidGains& start, const PidTuningSettings& s)
      : model_(model), start_(start), settings_(s) {
    const double e = std::isfinite(model.fit_simulation_rmse_mm) && model.fit_simulation_rmse_mm > 0
                         ? model.fit_simulation_rmse_mm
                         : 0.5;
    plants_ = {variant(model, 1.0, 1.0, 0.0), variant(model, 1.5, 1.3, e),
               variant(model, 0.7, 0.8, -e), variant(model, 1.3, 0.8, -e)};
    for (const PlantModel& p : plants_) p.validate();
    loop_.rate_hz = s.rate_hz;
    loop_.duration_s = 32.0;
  }
  double operator()(const Point& x) {
    const PidGains g = gains_at(start_, x);
    double sum = 0.0;
    for (const PlantModel& p : plants_) {
      for (const ReferenceSource* ref : {static_cast<const ReferenceSource*>(&steps_),
                                         static_cast<const ReferenceSource*>(&triangle_)}) {
        ModelPlant plant(p);
        TruthEstimator truth;
        PidController pid(g, model_);
        ClosedLoop loop(plant, truth, pid, *ref, loop_);
        const double rmse = loop.run(1, LoadProfile(settings_.load_n)).tracking_rmse_mm;
        ++runs_;
        sum += std::isfinite(rmse) ? rmse * rmse : 1e6;
      }
    }
    return std::sqrt(sum / (2.0 * static_cast<double>(plants_.size())));
  }
  std::size_t runs() const noexcept { return runs_; }

 private:
  const PlantModel& model_;
  PidGains start_;
  PidTuningSettings settings_;
  std::vector<PlantModel> plants_;
  ClosedLoopSettings loop_;
  CsvReference steps_{{{0.0, 95.0},
                       {8.0, 95.0},
                       {8.0, 88.0},
                       {16.0, 88.0},
                       {16.0, 97.0},
                       {24.0, 97.0},
                       {24.0, 91.0},
                       {32.0, 91.0}},
                      "tuning steps"};
  TriangleReference triangle_{};
  std::size_t runs_ = 0;
};

// Nelder-Mead (reflection 1, expansion 2, contraction 1/2, shrink 1/2) from `x0` with a
// simplex of `step` along each axis; returns the best point seen and its value.
template <class F>
std::pair<Point, double> nelder_mead(F& f, const Point& x0, double step, int iterations) {
  std::array<Point, kParams + 1> p;
  std::array<double, kParams + 1> v{};
  for (std::size_t i = 0; i <= kParams; ++i) {
    p[i] = x0;
    if (i > 0) p[i][i - 1] += step;
    v[i] = f(p[i]);
  }
  const auto along = [](const Point& c, const Point& a, double t) {
    Point r;
    for (std::size_t k = 0; k < kParams; ++k) r[k] = c[k] + t * (a[k] - c[k]);
    return r;
  };
  for (int it = 0; it < iterations; ++it) {
    std::array<std::size_t, kParams + 1> order;
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
    std::array<Point, kParams + 1> ps;
    std::array<double, kParams + 1> vs{};
    for (std::size_t i = 0; i <= kParams; ++i) {
      ps[i] = p[order[i]];
      vs[i] = v[order[i]];
    }
    p = ps;
    v = vs;
    Point c{};
    for (std::size_t i = 0; i < kParams; ++i)
      for (std::size_t k = 0; k < kParams; ++k) c[k] += p[i][k] / kParams;
    const Point xr = along(c, p[kParams], -1.0);
    const double fr = f(xr);
    if (fr < v[0]) {
      const Point xe = along(c, p[kParams], -2.0);
      const double fe = f(xe);
      p[kParams] = fe < fr ? xe : xr;
      v[kParams] = std::min(fe, fr);
    } else if (fr < v[kParams - 1]) {
      p[kParams] = xr;
      v[kParams] = fr;
    } else {
      const Point xc = along(c, p[kParams], 0.5);
      const double fc = f(xc);
      if (fc < v[kParams]) {
        p[kParams] = xc;
        v[kParams] = fc;
      } else {
        for (std::size_t i = 1; i <= kParams; ++i) {
          p[i] = along(p[0], p[i], 0.5);
          v[i] = f(p[i]);
        }
      }
    }
  }
  const std::size_t best =
      static_cast<std::size_t>(std::min_element(v.begin(), v.end()) - v.begin());
  return {p[best], v[best]};
}

}  // namespace

PidTuning tune_pid(const PlantModel& model, const PidGains& start,
                   const PidTuningSettings& settings) {
  model.validate();
  start.validate();
  settings.validate();
  Scorer score(model, start, settings);
  // A zero gain or lead has no logarithm: the search starts from a small one instead.
  const auto lg = [](double v, double floor) { return std::log(std::max(v, floor)); };
  const Point x0 = {lg(start.kp_kpa_per_mm, 0.1), lg(start.ki_kpa_per_mm_s, 0.1),
                    lg(start.kd_kpa_s_per_mm, 0.01), lg(start.feedforward_lead_s, 0.01)};
  PidTuning t;
  t.gains = start;
  t.start_score_mm = t.score_mm = score(x0);
  if (settings.iterations > 0) {
    const auto [x, v] = nelder_mead(score, x0, 0.5, settings.iterations);
    if (v < t.score_mm) {
      t.gains = gains_at(start, x);
      t.score_mm = v;
    }
  }
  t.runs = score.runs();
  return t;
}

}  // namespace pamctl
