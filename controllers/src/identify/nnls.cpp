// Bounded least squares for the static map's and the hysteresis term's weights.

#include <Eigen/Cholesky>
#include <algorithm>
#include <vector>

#include "identify.hpp"

namespace pamctl::identify {
namespace {

// The unconstrained minimiser over the passive variables, the others at 0.
Eigen::VectorXd solve_passive(const Eigen::MatrixXd& G, const Eigen::VectorXd& b,
                              const std::vector<bool>& passive) {
  const int n = static_cast<int>(b.size());
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if (passive[static_cast<std::size_t>(i)]) idx.push_back(i);
  Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
  if (idx.empty()) return s;
  const int k = static_cast<int>(idx.size());
  Eigen::MatrixXd Gp(k, k);
  Eigen::VectorXd bp(k);
  for (int a = 0; a < k; ++a) {
    bp(a) = b(idx[static_cast<std::size_t>(a)]);
    for (int c = 0; c < k; ++c)
      Gp(a, c) = G(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(c)]);
  }
  const Eigen::VectorXd sp = Gp.ldlt().solve(bp);
  for (int a = 0; a < k; ++a) s(idx[static_cast<std::size_t>(a)]) = sp(a);
  return s;
}

}  // namespace

Eigen::VectorXd nnls(const Eigen::MatrixXd& G, const Eigen::VectorXd& b, int n_free) {
  const int n = static_cast<int>(b.size());
  std::vector<bool> passive(static_cast<std::size_t>(n), false);
  for (int i = 0; i < n_free; ++i) passive[static_cast<std::size_t>(i)] = true;
  Eigen::VectorXd x = solve_passive(G, b, passive);
  const double tol = 1e-12 * (1.0 + b.cwiseAbs().maxCoeff());
  for (int outer = 0; outer < 10 * n; ++outer) {
    const Eigen::VectorXd w = b - G * x;
    int best = -1;
    double best_w = tol;
    for (int i = n_free; i < n; ++i)
      if (!passive[static_cast<std::size_t>(i)] && w(i) > best_w) {
        best_w = w(i);
        best = i;
      }
    if (best < 0) break;
    passive[static_cast<std::size_t>(best)] = true;
    for (int inner = 0; inner < 10 * n; ++inner) {
      const Eigen::VectorXd s = solve_passive(G, b, passive);
      double alpha = 1.0;
      int drop = -1;
      for (int i = n_free; i < n; ++i) {
        if (passive[static_cast<std::size_t>(i)] && s(i) <= 0.0) {
          const double a = x(i) / (x(i) - s(i));
          if (a < alpha) {
            alpha = a;
            drop = i;
          }
        }
      }
      if (drop < 0) {
        x = s;
        break;
      }
      x += alpha * (s - x);
      for (int i = n_free; i < n; ++i)
        if (passive[static_cast<std::size_t>(i)] && x(i) <= 1e-14) {
          passive[static_cast<std::size_t>(i)] = false;
          x(i) = 0.0;
        }
    }
  }
  for (int i = n_free; i < n; ++i) x(i) = std::max(0.0, x(i));
  return x;
}

}  // namespace pamctl::identify
