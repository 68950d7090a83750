// The hysteresis term (optional): a Prandtl-Ishlinskii term fitted to what the length model
// leaves. Plays spread over the data's length span; for each pressure scale on a grid the term
// is linear in the weights (the play states follow the model's static length, which does not
// depend on them): one NNLS each, the best kept if clearly better. The criterion is the MPC's,
// as for the length dynamics: the error of the length change over 1/4 ... 4/4 of the
// prediction horizon (its offset is the disturbance estimate's); with no horizon, the
// free-run error.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "identify.hpp"

namespace pamctl::identify {
namespace {

constexpr int kPlays = 6;

class HysteresisFit {
 public:
  HysteresisFit(const FitData& data, const IdentifySettings& settings, const PlantModel& m)
      : data_(data),
        settings_(settings),
        pred_steps_(static_cast<int>(std::lround(settings.prediction_horizon_s / data.ts))),
        residual_(data.runs.size()),
        lss_run_(data.runs.size()),
        Gh_(kPlays, kPlays),
        bh_(kPlays),
        zh_(kPlays),
        df_(kPlays) {
    double l_lo = std::numeric_limits<double>::infinity();
    double l_hi = -l_lo;
    for (const RunData& r : data.runs)
      for (double v : r.l) {
        l_lo = std::min(l_lo, v);
        l_hi = std::max(l_hi, v);
      }
    const double fractions[kPlays] = {0.02, 0.05, 0.1, 0.15, 0.22, 0.3};
    for (int i = 0; i < kPlays; ++i) plays_[i] = fractions[i] * (l_hi - l_lo);
    // Free-run residual and static length of every sample under the chosen model.
    PlantState state = m.make_state();
    for (std::size_t ri = 0; ri < data.runs.size(); ++ri) {
      const RunData& r = data.runs[ri];
      free_run(m, r, data.ts, state, residual_[ri], lss_run_[ri]);
      for (std::size_t i = 0; i < r.l.size(); ++i) residual_[ri][i] = r.l[i] - residual_[ri][i];
    }
  }

  // Adds the best term to `m` if it lowers the error's mean square by hysteresis_min_gain.
  void run(PlantModel& m) {
    double sse0 = 0.0;
    for (const std::vector<double>& e : residual_)
      for_pairs(e.size(), [&](std::size_t i, std::size_t j) {
        const double d = pred_steps_ > 0 ? e[j] - e[i] : e[i];
        sse0 += d * d;
      });
    double best_sse = sse0;
    Eigen::VectorXd best_w;
    double best_ph = m.hysteresis_pressure_kpa;
    for (double ph_fraction : {0.05, 0.1, 0.2, 0.4, 0.8}) {
      const double ph = ph_fraction * data_.p_max;
      const Eigen::VectorXd w = weights(ph);
      const double sse = sse0 - 2.0 * w.dot(bh_) + w.dot(Gs_ * w);
      if (sse < best_sse) {
        best_sse = sse;
        best_w = w;
        best_ph = ph;
      }
    }
    if (best_w.size() != kPlays || best_sse > (1.0 - settings_.hysteresis_min_gain) * sse0) return;
    for (int j = 0; j < kPlays; ++j)
      if (best_w(j) > 1e-9) {
        m.hysteresis_play_mm.push_back(plays_[j]);
        m.hysteresis_weights.push_back(best_w(j));
      }
    m.hysteresis_pressure_kpa = best_ph;
  }

 private:
  // Pairs (i, j) whose error counts: changes over the horizon's quarters, or levels.
  template <class Use>
  void for_pairs(std::size_t n, Use&& use) const {
    for (std::size_t i = 0; i < n; ++i) {
      if (pred_steps_ <= 0) {
        use(i, i);
        continue;
      }
      for (int q = 1; q <= 4; ++q) {
        const std::size_t j = i + static_cast<std::size_t>(q * pred_steps_ / 4);
        if (j >= n) break;
        use(i, j);
      }
    }
  }
  // The weights at the pressure scale ph by NNLS on the residual (normal equations kept in
  // Gs_ and bh_).
  Eigen::VectorXd weights(double ph) {
    Gh_.setZero();
    bh_.setZero();
    for (std::size_t ri = 0; ri < data_.runs.size(); ++ri) {
      const RunData& r = data_.runs[ri];
      const std::vector<double>& e = residual_[ri];
      feat_.resize(kPlays, static_cast<Eigen::Index>(r.l.size()));
      zh_.setConstant(lss_run_[ri][0]);
      for (std::size_t i = 0; i < r.l.size(); ++i) {
        const double lss = lss_run_[ri][i];
        const double pp = std::max(0.0, r.p[i]);
        for (int j = 0; j < kPlays; ++j) {
          zh_(j) = std::clamp(zh_(j), lss - plays_[j], lss + plays_[j]);
          feat_(j, static_cast<Eigen::Index>(i)) = pp / (pp + ph) * (zh_(j) - lss);
        }
      }
      for_pairs(e.size(), [&](std::size_t i, std::size_t j) {
        const auto ci = static_cast<Eigen::Index>(i);
        const auto cj = static_cast<Eigen::Index>(j);
        double d;
        if (pred_steps_ > 0) {
          df_ = feat_.col(cj) - feat_.col(ci);
          d = e[j] - e[i];
        } else {
          df_ = feat_.col(ci);
          d = e[i];
        }
        Gh_.selfadjointView<Eigen::Lower>().rankUpdate(df_);
        bh_ += d * df_;
      });
    }
    Gs_ = Gh_.selfadjointView<Eigen::Lower>();
    Gs_.diagonal().array() += settings_.ridge * Gs_.diagonal().mean() + 1e-12;
    return nnls(Gs_, bh_, 0);
  }

  const FitData& data_;
  const IdentifySettings& settings_;
  int pred_steps_;
  double plays_[kPlays];
  std::vector<std::vector<double>> residual_, lss_run_;
  Eigen::MatrixXd Gh_, Gs_, feat_;
  Eigen::VectorXd bh_, zh_, df_;
};

}  // namespace

void fit_hysteresis(const FitData& data, const IdentifySettings& settings, PlantModel& m) {
  if (settings.fit_hysteresis) HysteresisFit(data, settings, m).run(m);
}

}  // namespace pamctl::identify
