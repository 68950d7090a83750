#include "training_data.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <pamctl/error.hpp>

namespace pamctl::detail {

Eigen::MatrixXd columns(const Dataset& data, const std::vector<std::string>& names) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(data.rows()),
                    static_cast<Eigen::Index>(names.size()));
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (!data.has_numeric(names[j]))
      throw DataError("", 0, names[j], "column is missing from the data (or is not numeric)");
    const auto& v = data.numeric(names[j]);
    for (std::size_t r = 0; r < v.size(); ++r)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j)) = v[r];
  }
  return m;
}

Eigen::MatrixXd filtered_inputs(const Dataset& data, const std::vector<std::string>& names,
                                std::size_t filter_window) {
  const Eigen::MatrixXd raw = columns(data, names);
  const Eigen::Index n = raw.cols();
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(raw.rows(), n, std::nan(""));
  Eigen::MatrixXd ring(static_cast<Eigen::Index>(filter_window), n);
  for (const RunRange& run : data.runs()) {
    std::size_t seen = 0;
    Eigen::Index pos = 0;
    for (std::size_t r = run.begin; r < run.end; ++r) {
      const auto row = raw.row(static_cast<Eigen::Index>(r));
      if (!row.allFinite()) continue;
      if (seen == 0) {
        ring.rowwise() = row;
        pos = 0;
      } else {
        pos = (pos + 1) % static_cast<Eigen::Index>(filter_window);
        ring.row(pos) = row;
      }
      ++seen;
      for (Eigen::Index i = 0; i < n; ++i) {
        double sum = 0.0;
        for (Eigen::Index k = 0; k < ring.rows(); ++k) sum += ring(k, i);
        out(static_cast<Eigen::Index>(r), i) = sum / static_cast<double>(filter_window);
      }
    }
  }
  return out;
}

void fit_normalisation(const Eigen::MatrixXd& m, std::vector<double>& mean,
                       std::vector<double>& std) {
  mean.assign(static_cast<std::size_t>(m.cols()), 0.0);
  std.assign(static_cast<std::size_t>(m.cols()), 1.0);
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    double sum = 0.0, sum2 = 0.0;
    std::size_t n = 0;
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      const double v = m(r, j);
      if (!std::isfinite(v)) continue;
      sum += v;
      ++n;
    }
    if (n == 0) continue;
    const double mu = sum / static_cast<double>(n);
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      const double v = m(r, j);
      if (std::isfinite(v)) sum2 += (v - mu) * (v - mu);
    }
    const double sd = std::sqrt(sum2 / static_cast<double>(n));
    mean[static_cast<std::size_t>(j)] = mu;
    std[static_cast<std::size_t>(j)] = sd > 1e-9 * std::max(1.0, std::abs(mu)) ? sd : 1.0;
  }
}

void fit_input_range(const Dataset& data, const std::vector<std::string>& names, double margin,
                     Preprocessing& p) {
  const Eigen::MatrixXd m = columns(data, names);
  std::vector<double> lo(names.size()), hi(names.size());
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    double a = std::numeric_limits<double>::infinity(), b = -a;
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      const double v = m(r, j);
      if (!std::isfinite(v)) continue;
      a = std::min(a, v);
      b = std::max(b, v);
    }
    if (!(a <= b)) {
      p.input_min.clear();
      p.input_max.clear();
      return;
    }
    const double span = b - a > 0.0 ? b - a : std::max(1.0, std::abs(a));
    lo[static_cast<std::size_t>(j)] = a - margin * span;
    hi[static_cast<std::size_t>(j)] = b + margin * span;
  }
  p.input_min = std::move(lo);
  p.input_max = std::move(hi);
  p.range_margin = margin;
}

ModelInfo make_info(const std::string& kind, const std::vector<std::string>& inputs,
                    const std::vector<std::string>& targets, std::size_t filter_window,
                    std::size_t lookback) {
  ModelInfo info;
  info.kind = kind;
  info.inputs = signals_from_names(inputs);
  info.targets = signals_from_names(targets);
  info.preprocessing.filter_window = filter_window;
  info.lookback = lookback;
  return info;
}

}  // namespace pamctl::detail
