// The check of the commands' alignment on the data: the whole rows by which the measured
// pressure best follows the commands, from a linear one-step fit that knows nothing of the
// regulator's form (so it checks the convention independently of fit_regulator()).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "identify.hpp"

namespace pamctl::identify {

int command_delay_rows(const FitData& data, int max_rows) {
  constexpr int kMin = -2;
  max_rows = std::max(max_rows, 0);
  double best_sse = std::numeric_limits<double>::infinity();
  int best = PlantModel::kNoCommandDelay;
  for (int s = kMin; s <= max_rows; ++s) {
    // p[k+1] = a p[k] + b u[k-s] + c u[k+1-s] + e over the same rows k for every s (those
    // with both commands in the run at every s tried), so the sums compare.
    Eigen::Matrix4d G = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    double yy = 0.0;
    for (const RunData& r : data.runs) {
      const long n = static_cast<long>(r.p.size());
      for (long k = max_rows; k + 1 - kMin < n && k + 1 < n; ++k) {
        const Eigen::Vector4d x(r.p[static_cast<std::size_t>(k)],
                                r.u[static_cast<std::size_t>(k - s)],
                                r.u[static_cast<std::size_t>(k + 1 - s)], 1.0);
        const double y = r.p[static_cast<std::size_t>(k + 1)];
        G.noalias() += x * x.transpose();
        g += x * y;
        yy += y * y;
      }
    }
    if (G(3, 3) < 10.0) return PlantModel::kNoCommandDelay;  // too few rows to tell
    // A tiny ridge keeps a flat command (a singular G) solvable; it does not move the minimum.
    const Eigen::Matrix4d Gr = G + 1e-9 * G.trace() * Eigen::Matrix4d::Identity();
    const Eigen::Vector4d w = Gr.ldlt().solve(g);
    const double sse = yy - 2.0 * w.dot(g) + w.dot(G * w);
    if (sse < best_sse) {
      best_sse = sse;
      best = s;
    }
  }
  return best;
}

}  // namespace pamctl::identify
