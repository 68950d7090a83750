// The regulator's fit (dead time, fill and exhaust lags, slew-rate limit) to the one-step
// pressure error from the commands.

#include <algorithm>
#include <cmath>
#include <limits>

#include "../regulator_stage.hpp"
#include "identify.hpp"

namespace pamctl::identify {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Mean squared one-step pressure prediction error over every run for a dead time d at period
// ts; predict(p_k, u_old, u_new, phi) is the model's p_{k+1}. Rig-log convention
// (pamctl/sample.hpp): row k+1's command is the one applied during (t_k, t_k+1]. Delayed by
// d = (m + phi) periods, the regulator sees u[k-m] for the first phi of the interval and
// u[k+1-m] for the rest.
template <class Predict>
double one_step_pressure_mse(const FitData& data, double d, const Predict& predict) {
  const int m = static_cast<int>(std::floor(d / data.ts + 1e-9));
  const double phi = d / data.ts - m;
  const auto um = static_cast<std::size_t>(m);
  double sse = 0.0;
  std::size_t n = 0;
  for (const RunData& r : data.runs)
    for (std::size_t k = um; k + 1 < r.p.size(); ++k) {
      const double e = r.p[k + 1] - predict(r.p[k], r.u[k - um], r.u[k + 1 - um], phi);
      sse += e * e;
      ++n;
    }
  return n ? sse / static_cast<double>(n) : kInf;
}

// One lag tau for both directions (ZOH command, exact).
double pressure_residual(const FitData& data, double d, double tau) {
  const double a = std::exp(-data.ts / tau);
  return one_step_pressure_mse(data, d, [&](double p, double u_old, double u_new, double phi) {
    const double a1 = std::pow(a, 1.0 - phi);
    return a * p + (a1 - a) * u_old + (1.0 - a1) * u_new;
  });
}

// Separate fill and exhaust lags (the two-stage step of the dead time's split interval, as the
// MPC's regulator rows).
double pressure_residual_asymmetric(const FitData& data, double d, double tau_fill,
                                    double tau_exhaust, double blend_kpa, double rate_kpa_per_s) {
  const double kf = 1.0 / tau_fill;
  const double ke = 1.0 / tau_exhaust;
  const double ts = data.ts;
  return one_step_pressure_mse(data, d, [&](double p, double u_old, double u_new, double phi) {
    double q = p;
    if (phi > 1e-9)
      q = detail::regulator_stage_limited(q, u_old, phi * ts, kf, ke, blend_kpa, rate_kpa_per_s);
    return detail::regulator_stage_limited(q, u_new, (1.0 - phi) * ts, kf, ke, blend_kpa,
                                           rate_kpa_per_s);
  });
}

// Golden section of f on [lo, hi]; returns the minimiser.
template <class F>
double golden(double lo, double hi, int iters, F&& f) {
  double a = lo + 0.382 * (hi - lo);
  double b = lo + 0.618 * (hi - lo);
  double fa = f(a);
  double fb = f(b);
  for (int it = 0; it < iters; ++it) {
    if (fa < fb) {
      hi = b;
      b = a;
      fb = fa;
      a = lo + 0.382 * (hi - lo);
      fa = f(a);
    } else {
      lo = a;
      a = b;
      fa = fb;
      b = lo + 0.618 * (hi - lo);
      fb = f(b);
    }
  }
  return 0.5 * (lo + hi);
}

// The start: the dead time by a grid of quarter periods and one lag (log grid, then golden
// section refined); returns their mean square.
double fit_shared_lag(const FitData& data, const IdentifySettings& settings, double& d,
                      double& tau) {
  const double ts = data.ts;
  double best_sse = kInf;
  d = 0.0;
  tau = 0.1;
  const int n_d = static_cast<int>(std::floor(settings.max_dead_time_s / (ts / 4.0))) + 1;
  for (int i = 0; i < n_d; ++i) {
    const double di = i * ts / 4.0;
    for (int k = 0; k < 50; ++k) {
      const double tk = 0.005 * std::pow(5.0 / 0.005, k / 49.0);
      const double sse = pressure_residual(data, di, tk);
      if (sse < best_sse) {
        best_sse = sse;
        d = di;
        tau = tk;
      }
    }
  }
  double lo = std::log(tau) - 0.15;
  double hi = std::log(tau) + 0.15;
  for (int it = 0; it < 40; ++it) {
    const double a = lo + 0.382 * (hi - lo);
    const double b = lo + 0.618 * (hi - lo);
    if (pressure_residual(data, d, std::exp(a)) < pressure_residual(data, d, std::exp(b)))
      hi = b;
    else
      lo = a;
  }
  tau = std::exp(0.5 * (lo + hi));
  return pressure_residual(data, d, tau);
}

// From the shared lag: the slew-rate limit and separate fill and exhaust lags, each kept only
// if it lowers the one-step mean square clearly (relative gain >= asymmetry_min_gain), then
// the dead time again with them.
class RegulatorFit {
 public:
  RegulatorFit(const FitData& data, const IdentifySettings& settings, double d, double tau)
      : data_(data), settings_(settings), tau_(tau), d_(d), lf_(std::log(tau)), le_(lf_) {}

  // Runs the fit from the shared lag's mean square `sse_shared`; sets m's regulator.
  void run(double sse_shared, PlantModel& m) {
    const double d_grid = d_;
    const bool asym = settings_.fit_asymmetric_lag;
    fit_lags(asym);  // fill and exhaust lags, no rate limit
    double sse = cost(lf_, le_, rate_);
    if (settings_.fit_rate_limit) sse = keep_rate_limit(sse, asym);
    if (asym) sse = keep_asymmetry(sse);
    sse = refine_dead_time(sse);
    if (sse > sse_shared) {  // never worse than the grid's shared lag
      lf_ = le_ = std::log(tau_);
      rate_ = kInf;
      d_ = d_grid;
    }
    m.dead_time_s = d_;
    m.pressure_lag_s = std::exp(lf_);
    m.exhaust_lag_s = std::exp(le_);
    m.pressure_rate_kpa_per_s = rate_;
    m.fit_pressure_rmse_kpa = std::sqrt(std::min(sse_shared, sse));
  }

 private:
  double cost(double a, double b, double r) const {
    return pressure_residual_asymmetric(data_, d_, std::exp(a), std::exp(b),
                                        settings_.lag_blend_kpa, r);
  }
  // Lags by coordinate descent on (log fill, log exhaust) from the current values.
  void fit_lags(bool asymmetric) {
    double half = 0.5;
    for (int round = 0; round < (asymmetric ? 4 : 2); ++round, half *= 0.4) {
      if (!asymmetric) {
        lf_ = le_ = golden(lf_ - half, lf_ + half, 20, [&](double x) { return cost(x, x, rate_); });
        continue;
      }
      lf_ = golden(lf_ - half, lf_ + half, 20, [&](double x) { return cost(x, le_, rate_); });
      le_ = golden(le_ - half, le_ + half, 20, [&](double x) { return cost(lf_, x, rate_); });
    }
  }
  // The cost is flat above the largest rate in the data: a log grid on [lo, hi] first, then
  // golden section between the best point's neighbours.
  void fit_rate(double lo, double hi) {
    const int n_grid = 24;
    const double step = (std::log(hi) - std::log(lo)) / (n_grid - 1);
    int best_i = 0;
    double best_c = kInf;
    for (int i = 0; i < n_grid; ++i) {
      const double c = cost(lf_, le_, std::exp(std::log(lo) + i * step));
      if (c < best_c) {
        best_c = c;
        best_i = i;
      }
    }
    const double x0 = std::log(lo) + best_i * step;
    rate_ = std::exp(
        golden(x0 - step, x0 + step, 16, [&](double x) { return cost(lf_, le_, std::exp(x)); }));
  }
  // A rate from 10 to 10^5 kPa/s (log) with these lags, the lags again with it, the rate
  // again; kept only if clearly better than no limit. Returns the mean square.
  double keep_rate_limit(double sse_lags, bool asym) {
    const double lf0 = lf_;
    const double le0 = le_;
    fit_rate(10.0, 1e5);
    fit_lags(asym);
    fit_rate(rate_ / 2.0, rate_ * 2.0);
    const double sse_rate = cost(lf_, le_, rate_);
    if (sse_rate <= keep() * sse_lags) return sse_rate;
    rate_ = kInf;
    lf_ = lf0;
    le_ = le0;
    return sse_lags;
  }
  // Separate lags only if clearly better than one shared lag (with the same rate limit).
  double keep_asymmetry(double sse_lags) {
    const double lf_a = lf_;
    const double le_a = le_;
    lf_ = le_ = 0.5 * (lf_ + le_);
    fit_lags(false);
    const double sse_sym = cost(lf_, le_, rate_);
    if (sse_lags > keep() * sse_sym) return sse_sym;
    lf_ = lf_a;
    le_ = le_a;
    return sse_lags;
  }
  // The grid used one lag and no rate limit, which can shift the dead time by a quarter
  // sample: move to a better neighbour, refit the lags (up to 4 moves).
  double refine_dead_time(double sse_lags) {
    const bool two_lags = lf_ != le_;
    for (int move = 0; move < 4; ++move) {
      const double d0 = d_;
      double best_move = sse_lags;
      double d_move = d0;
      for (double dd : {d0 - data_.ts / 4.0, d0 + data_.ts / 4.0}) {
        if (dd < -1e-12 || dd > settings_.max_dead_time_s + 1e-12) continue;
        d_ = std::max(0.0, dd);
        const double c = cost(lf_, le_, rate_);
        if (c < best_move) {
          best_move = c;
          d_move = d_;
        }
      }
      d_ = d_move;
      if (d_move == d0) break;
      fit_lags(two_lags);
      sse_lags = cost(lf_, le_, rate_);
    }
    return sse_lags;
  }
  double keep() const { return 1.0 - settings_.asymmetry_min_gain; }

  const FitData& data_;
  const IdentifySettings& settings_;
  double tau_;          // the shared lag [s]
  double d_;            // dead time [s]
  double lf_, le_;      // log fill and exhaust lags
  double rate_ = kInf;  // slew-rate limit [kPa/s]
};

}  // namespace

double regulator_mse(const FitData& data, const PlantModel& m) {
  return pressure_residual_asymmetric(data, m.dead_time_s, m.pressure_lag_s, m.exhaust_lag_s,
                                      m.lag_blend_kpa, m.pressure_rate_kpa_per_s);
}

void fit_regulator(const FitData& data, const IdentifySettings& settings, PlantModel& m) {
  double d = 0.0;
  double tau = 0.1;
  const double sse = fit_shared_lag(data, settings, d, tau);
  m.lag_blend_kpa = settings.lag_blend_kpa;
  RegulatorFit(data, settings, d, tau).run(sse, m);
}

}  // namespace pamctl::identify
