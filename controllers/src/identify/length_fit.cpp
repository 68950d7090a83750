// The static map and the length dynamics (lag, creep fraction and time): for given dynamics
// the model length is a linear filter of l_ss(p, F), hence linear in (offset, load slope, a,
// b): every feature column is filtered through the length dynamics and one NNLS solved per
// candidate of a grid search, keeping the best by the MPC's criterion.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../plant_detail.hpp"
#include "identify.hpp"

namespace pamctl::identify {

void free_run(const PlantModel& model, const RunData& r, double ts, PlantState& state,
              std::vector<double>& y, std::vector<double>& lss) {
  model.reset(state, r.p[0], r.f[0], 0.0);
  y.assign(r.l.size(), state.static_mm);
  lss.assign(r.l.size(), state.static_mm);
  for (std::size_t i = 1; i < r.l.size(); ++i) {
    (void)model.follow_pressure(state, r.p[i], r.f[i], ts);  // kept rows are finite, ts > 0
    y[i] = model.dynamic_length_mm(state);
    lss[i] = state.static_mm;
  }
}

namespace {

struct Candidate {
  double lag_s, creep, creep_s;
};

class LengthFit {
 public:
  LengthFit(const FitData& data, const IdentifySettings& settings, const PlantModel& m)
      : data_(data),
        settings_(settings),
        m_(m),
        nb_(settings.basis_size),
        nx_(2 + 2 * nb_),
        pred_steps_(static_cast<int>(std::lround(settings.prediction_horizon_s / data.ts))),
        G_(nx_, nx_),
        b_(nx_),
        xf_(nx_),
        xc_(nx_),
        z_(nx_) {
    m_.centers_kpa.resize(static_cast<std::size_t>(nb_));
    for (int j = 0; j < nb_; ++j)
      m_.centers_kpa[static_cast<std::size_t>(j)] = data.p_max * j / (nb_ - 1);
    m_.width_kpa = data.p_max / (nb_ - 1);
    m_.load_ref_n = std::max(0.5, data.f_max);
    best_ = m_;
    // Feature rows of every sample, computed once.
    for (const RunData& r : data.runs) {
      Eigen::MatrixXd x(nx_, static_cast<Eigen::Index>(r.l.size()));
      for (std::size_t i = 0; i < r.l.size(); ++i)
        features(r.p[i], r.f[i], x.col(static_cast<Eigen::Index>(i)).data());
      feat_.push_back(std::move(x));
    }
    find_holds();
  }

  // Coarse grid, then coordinate refinement around the best candidate; the best model.
  PlantModel search() {
    const double lag_min = std::max(0.005, 0.2 * data_.ts);
    std::vector<double> creeps = {0.0};
    std::vector<double> creep_times = {4.0};
    if (settings_.fit_creep) {
      creeps = {0.0, 0.15, 0.3, 0.45, 0.6};
      creep_times = {1.5, 3.0, 6.0, 12.0};
    }
    for (int k = 0; k < 10; ++k) {
      const double lag = lag_min * std::pow(1.5 / lag_min, k / 9.0);
      for (double c : creeps)
        for (double tc : creep_times) {
          if (c == 0.0 && tc != creep_times.front()) continue;
          try_candidate({lag, c, std::max(tc, 2.0 * lag)});
        }
    }
    refine(lag_min);
    if (best_.creep_fraction == 0.0) best_.creep_time_s = std::max(4.0, best_.length_lag_s);
    return best_;
  }

 private:
  void features(double pk, double fk, double* row) const {
    const double fr = std::clamp(fk / m_.load_ref_n, 0.0, 1.0);
    row[0] = 1.0;
    row[1] = fk;
    for (int j = 0; j < nb_; ++j) {
      const double c = m_.centers_kpa[static_cast<std::size_t>(j)];
      const double phi =
          detail::sigmoid((pk - c) / m_.width_kpa) - detail::sigmoid(-c / m_.width_kpa);
      row[2 + j] = -(1.0 - fr) * phi;
      row[2 + nb_ + j] = -fr * phi;
    }
  }
  // Where the pressure stays within hold_band_kpa of its value at each sample: with the
  // pressure held, the length still moves only by creep (hysteresis does not act), so the
  // predicted change over such windows separates creep from the braid's hysteresis.
  void find_holds() {
    for (const RunData& r : data_.runs) {
      std::vector<std::size_t> e(r.p.size(), 0);
      for (std::size_t i = 0; i < r.p.size(); ++i) {
        std::size_t j = i;
        if (settings_.hold_band_kpa > 0.0) {
          while (j + 1 < r.p.size() && j < i + static_cast<std::size_t>(pred_steps_) &&
                 std::abs(r.p[j + 1] - r.p[i]) <= settings_.hold_band_kpa)
            ++j;
        } else {
          j = r.p.size();
        }
        e[i] = j;
      }
      hold_end_.push_back(std::move(e));
    }
  }
  // Coordinate steps from the best candidate, halved every round.
  void refine(double lag_min) {
    double step_log = std::log(1.5 / lag_min) / 9.0;
    double step_c = 0.075;
    double step_tc = std::log(2.0) / 2.0;
    for (int it = 0; it < 6; ++it) {
      for (int dim = 0; dim < (settings_.fit_creep ? 3 : 1); ++dim) {
        for (int sign : {-1, 1}) {
          Candidate cand = cur_;
          if (dim == 0) cand.lag_s = std::max(lag_min, cur_.lag_s * std::exp(sign * step_log));
          if (dim == 1) cand.creep = std::clamp(cur_.creep + sign * step_c, 0.0, 0.9);
          if (dim == 2) cand.creep_s = std::min(1000.0, cur_.creep_s * std::exp(sign * step_tc));
          cand.creep_s = std::max(cand.creep_s, 2.0 * cand.lag_s);
          try_candidate(cand);
        }
      }
      step_log *= 0.5;
      step_c *= 0.5;
      step_tc *= 0.5;
    }
  }
  void try_candidate(const Candidate& c) {
    const double e = evaluate(c);
    if (e < cur_score_) {
      cur_score_ = e;
      cur_ = c;
    }
  }
  double evaluate(const Candidate& c);
  PlantModel fit_static_map(const Candidate& c);

  const FitData& data_;
  const IdentifySettings& settings_;
  PlantModel m_;  // the regulator and the static map's basis
  int nb_, nx_, pred_steps_;
  std::vector<Eigen::MatrixXd> feat_;
  std::vector<std::vector<std::size_t>> hold_end_;
  Eigen::MatrixXd G_;
  Eigen::VectorXd b_, xf_, xc_, z_;
  std::vector<double> y_model_, lss_model_;
  PlantModel best_;
  double best_score_ = std::numeric_limits<double>::infinity();
  Candidate cur_{0.1, 0.0, 4.0};
  double cur_score_ = std::numeric_limits<double>::infinity();
};

// The static map for the candidate's dynamics: the feature columns filtered through them (the
// free run's zero-order hold, on vectors) and the weights by NNLS on the measured length.
PlantModel LengthFit::fit_static_map(const Candidate& c) {
  const double a = std::exp(-data_.ts / c.lag_s);
  const double ac = std::exp(-data_.ts / c.creep_s);
  G_.setZero();
  b_.setZero();
  for (std::size_t ri = 0; ri < data_.runs.size(); ++ri) {
    const RunData& r = data_.runs[ri];
    const Eigen::MatrixXd& x = feat_[ri];
    xf_ = x.col(0);  // the run starts at rest: both states at the first sample's l_ss
    xc_ = xf_;
    for (std::size_t i = 1; i < r.l.size(); ++i) {
      xf_ = a * xf_ + (1.0 - a) * x.col(static_cast<Eigen::Index>(i));
      xc_ = ac * xc_ + (1.0 - ac) * x.col(static_cast<Eigen::Index>(i));
      z_ = (1.0 - c.creep) * xf_ + c.creep * xc_;
      G_.selfadjointView<Eigen::Lower>().rankUpdate(z_);
      b_ += r.l[i] * z_;
    }
  }
  Eigen::MatrixXd Gs = G_.selfadjointView<Eigen::Lower>();
  const double scale = Gs.diagonal().mean();
  Gs.diagonal().tail(2 * nb_).array() += settings_.ridge * scale;
  const Eigen::VectorXd w = nnls(Gs, b_, 2);
  PlantModel cand = m_;
  cand.length_lag_s = c.lag_s;
  cand.creep_fraction = c.creep;
  cand.creep_time_s = c.creep_s;
  cand.offset_mm = w(0);
  cand.load_slope_mm_per_n = w(1);
  cand.low_load_mm.assign(w.data() + 2, w.data() + 2 + nb_);
  cand.high_load_mm.assign(w.data() + 2 + nb_, w.data() + 2 + 2 * nb_);
  return cand;
}

// The candidate's score: the error of the length change it predicts over 1/4 ... 4/4 of the
// horizon from each sample (the MPC predicts from the measured length, its offset from the
// model held as the output disturbance), or the free-run error without a horizon. Keeps the
// best model.
double LengthFit::evaluate(const Candidate& c) {
  const PlantModel cand = fit_static_map(c);
  double sse = 0.0, sse_static = 0.0, sse_pred = 0.0;
  std::size_t n = 0, n_pred = 0;
  PlantState state = cand.make_state();
  for (std::size_t ri = 0; ri < data_.runs.size(); ++ri) {
    const RunData& r = data_.runs[ri];
    free_run(cand, r, data_.ts, state, y_model_, lss_model_);
    for (std::size_t i = 1; i < r.l.size(); ++i) {
      const double e = y_model_[i] - r.l[i];
      sse += e * e;
      sse_static += (lss_model_[i] - r.l[i]) * (lss_model_[i] - r.l[i]);
      ++n;
    }
    const std::vector<std::size_t>& hold = hold_end_[ri];
    for (std::size_t i = 0; pred_steps_ > 0 && i < r.l.size(); ++i)
      for (int q = 1; q <= 4; ++q) {
        const std::size_t j = i + static_cast<std::size_t>(q * pred_steps_ / 4);
        if (j >= r.l.size() || j > hold[i]) break;
        const double e = (y_model_[j] - y_model_[i]) - (r.l[j] - r.l[i]);
        sse_pred += e * e;
        ++n_pred;
      }
  }
  const double rmse = std::sqrt(sse / static_cast<double>(n));
  const double score = n_pred > 0 ? std::sqrt(sse_pred / static_cast<double>(n_pred)) : rmse;
  if (score < best_score_) {
    best_score_ = score;
    best_ = cand;
    best_.fit_simulation_rmse_mm = rmse;
    best_.fit_static_rmse_mm = std::sqrt(sse_static / static_cast<double>(n));
  }
  return score;
}

}  // namespace

PlantModel fit_length(const FitData& data, const IdentifySettings& settings, const PlantModel& m) {
  return LengthFit(data, settings, m).search();
}

}  // namespace pamctl::identify
