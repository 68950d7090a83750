// Calibration of the simulator against the paper's Table 2: the multiple linear regression of
// Eq. 2 must be as bad as on the real rig (about 1.0-1.5 mm per pattern), while the length
// stays learnable from 30 samples (3 s) of pressure and fiber history.
// GCC 12 reports false "(maybe-)uninitialized" warnings inside Eigen's AVX-512 kernels
// (-march=native, with and without sanitizers); they are not ours and -Werror would turn them
// into errors.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <pamctl/sim/protocols.hpp>

namespace pamctl {
namespace {

constexpr int kLookback = 30;

/// RMSE per pattern of `pred` against the laser length.
std::map<std::string, double> rmse_per_pattern(const Dataset& d, const Eigen::VectorXd& pred) {
  std::map<std::string, std::pair<double, int>> acc;
  const auto& len = d.numeric(col::kLength);
  const auto& pat = d.text(col::kPattern);
  for (std::size_t i = 0; i < d.rows(); ++i) {
    const double e = pred[static_cast<Eigen::Index>(i)] - len[i];
    acc[pat[i]].first += e * e;
    acc[pat[i]].second += 1;
  }
  std::map<std::string, double> out;
  for (const auto& [k, v] : acc) out[k] = std::sqrt(v.first / v.second);
  return out;
}

Eigen::VectorXd lengths(const Dataset& d) {
  return Eigen::Map<const Eigen::VectorXd>(d.numeric(col::kLength).data(),
                                           static_cast<Eigen::Index>(d.rows()));
}

/// Eq. 2 design matrix [s, p, 1].
Eigen::MatrixXd linear_design(const Dataset& d) {
  Eigen::MatrixXd x(static_cast<Eigen::Index>(d.rows()), 3);
  x.col(0) = d.matrix({col::kFiber}).col(0);
  x.col(1) = d.matrix({col::kPressure}).col(0);
  x.col(2).setOnes();
  return x;
}

/// Nonlinear features of the last kLookback samples (within the run) of normalised p and s:
/// current values, their changes over 1, 3, 10 and 29 samples and the distance to the
/// window's extremes, with all products of degree 2. A ridge on these is a cheap stand-in for
/// a lookback-30 network (the paper's LSTM); tests/sim/learnability_check.py is its twin.
struct Norm {
  double p_mean, p_std, s_mean, s_std;
};
Eigen::MatrixXd window_design(const Dataset& d, const Norm& n) {
  const auto& p = d.numeric(col::kPressure);
  const auto& s = d.numeric(col::kFiber);
  std::vector<double> z;
  std::vector<double> row;
  Eigen::MatrixXd x;
  Eigen::Index r = 0;
  for (const RunRange& run : d.runs()) {
    for (std::size_t i = run.begin; i < run.end; ++i) {
      auto at = [&](int k, const std::vector<double>& v, double m, double sd) {
        const std::size_t j = i >= run.begin + k ? i - k : run.begin;
        return (v[j] - m) / sd;
      };
      const double x0 = at(0, p, n.p_mean, n.p_std), y0 = at(0, s, n.s_mean, n.s_std);
      z = {x0, y0, x0 * x0, x0 * y0, y0 * y0};
      for (int k : {1, 3, 10, kLookback - 1}) {
        z.push_back(3.0 * (x0 - at(k, p, n.p_mean, n.p_std)));
        z.push_back(3.0 * (y0 - at(k, s, n.s_mean, n.s_std)));
      }
      double pmax = x0, pmin = x0, smax = y0, smin = y0;
      for (int k = 1; k < kLookback; ++k) {
        pmax = std::max(pmax, at(k, p, n.p_mean, n.p_std));
        pmin = std::min(pmin, at(k, p, n.p_mean, n.p_std));
        smax = std::max(smax, at(k, s, n.s_mean, n.s_std));
        smin = std::min(smin, at(k, s, n.s_mean, n.s_std));
      }
      z.insert(z.end(), {3 * (pmax - x0), 3 * (x0 - pmin), 3 * (smax - y0), 3 * (y0 - smin)});
      row = {1.0};
      row.insert(row.end(), z.begin(), z.end());
      for (std::size_t a = 0; a < z.size(); ++a)
        for (std::size_t b = a; b < z.size(); ++b) row.push_back(z[a] * z[b]);
      if (x.size() == 0) x.resize(static_cast<Eigen::Index>(d.rows()), row.size());
      x.row(r++) = Eigen::Map<const Eigen::RowVectorXd>(row.data(), row.size());
    }
  }
  return x;
}

class Calibration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SimulateOptions o;
    o.seed = 1;
    train_ = new Dataset(simulate_set(ProtocolSet::kTrain, o));
    o.seed = 2;
    test_ = new Dataset(simulate_set(ProtocolSet::kTest, o));
  }
  static void TearDownTestSuite() {
    delete train_;
    delete test_;
  }
  static Dataset* train_;
  static Dataset* test_;
};
Dataset* Calibration::train_ = nullptr;
Dataset* Calibration::test_ = nullptr;

TEST_F(Calibration, LinearRegressionOfEq2ScoresLikeThePaper) {
  const Eigen::MatrixXd x = linear_design(*train_);
  const Eigen::VectorXd coef = x.colPivHouseholderQr().solve(lengths(*train_));
  EXPECT_GT(coef[0], 0.0) << "more light must mean a longer muscle";
  for (const Dataset* d : {train_, test_}) {
    const auto rmse = rmse_per_pattern(*d, linear_design(*d) * coef);
    ASSERT_EQ(rmse.size(), 3u);
    for (const auto& [pattern, e] : rmse) {
      EXPECT_GT(e, 0.9) << pattern << " (" << d->meta("set") << "): Eq. 2 is too good";
      EXPECT_LT(e, 1.6) << pattern << " (" << d->meta("set") << "): Eq. 2 is too bad";
    }
  }
}

TEST_F(Calibration, LengthIsLearnableFromThreeSecondsOfHistory) {
  const auto& p = train_->numeric(col::kPressure);
  const auto& s = train_->numeric(col::kFiber);
  auto mean_std = [](const std::vector<double>& v) {
    const Eigen::Map<const Eigen::VectorXd> m(v.data(), static_cast<Eigen::Index>(v.size()));
    const double mean = m.mean();
    return std::pair{mean, std::sqrt((m.array() - mean).square().mean())};
  };
  const auto [pm, ps] = mean_std(p);
  const auto [sm, ss] = mean_std(s);
  const Norm n{pm, ps, sm, ss};
  const Eigen::MatrixXd x = window_design(*train_, n);
  Eigen::MatrixXd a = x.transpose() * x;
  a.diagonal().array() += 1e-2;
  const Eigen::VectorXd w = a.ldlt().solve(x.transpose() * lengths(*train_));
  for (const Dataset* d : {train_, test_}) {
    const auto rmse = rmse_per_pattern(*d, window_design(*d, n) * w);
    EXPECT_LT(rmse.at("step"), 0.5) << d->meta("set");
    EXPECT_LT(rmse.at("triangle"), 0.5) << d->meta("set");
    EXPECT_LT(rmse.at("random"), 0.75) << d->meta("set");
  }
}

}  // namespace
}  // namespace pamctl
