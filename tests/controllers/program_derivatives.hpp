#pragma once
// The MPC programs' derivatives against central finite differences: the gradient against f,
// the constraint Jacobian against g, and the Lagrangian's Hessian (lower triangle, as Ipopt
// wants it) against differences of the Lagrangian's gradient. Shared by the full program's
// tests (test_mpc.cpp) and the condensed one's (test_mpc_condensed.cpp).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "../../controllers/src/mpc_program.hpp"

namespace pamctl::test {

// One tick's data for the derivative tests: pressure 120 kPa, states near 91-92.5 mm, a
// disturbance, past commands falling by 3 kPa per step from 125 kPa, and a reference rising
// from 90 mm by 0.2 mm per step.
inline void set_example_tick(detail::MpcProgram& p) {
  detail::MpcTickData d;
  d.p0_kpa = 120.0;
  d.l0_mm = 91.0;
  d.creep0_mm = 92.5;
  d.disturbance_mm = 0.4;
  d.load_n = 1.7;
  d.u_prev_kpa = 130.0;
  std::vector<double> past(static_cast<std::size_t>(p.past_needed()));
  for (std::size_t j = 0; j < past.size(); ++j) past[j] = 125.0 - 3.0 * static_cast<double>(j);
  std::vector<double> ref(static_cast<std::size_t>(p.horizon()));
  for (std::size_t k = 0; k < ref.size(); ++k) ref[k] = 90.0 + 0.2 * static_cast<double>(k);
  p.set_tick(d, past.data(), ref.data());
}

// Dense Jacobian of g at x from the program's sparse values.
inline Eigen::MatrixXd dense_jacobian(const detail::MpcProgram& p, const std::vector<double>& x) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(p.m(), p.n());
  std::vector<double> v(static_cast<std::size_t>(p.nnz_jac()));
  p.jac_values(x.data(), v.data());
  for (int e = 0; e < p.nnz_jac(); ++e)
    J(p.jac_rows()[static_cast<std::size_t>(e)], p.jac_cols()[static_cast<std::size_t>(e)]) +=
        v[static_cast<std::size_t>(e)];
  return J;
}

// sigma grad f + J' lambda at x.
inline Eigen::VectorXd lagrangian_gradient(const detail::MpcProgram& p,
                                           const std::vector<double>& x, double sigma,
                                           const std::vector<double>& lambda) {
  std::vector<double> gf(static_cast<std::size_t>(p.n()));
  p.grad_f(x.data(), gf.data());
  const Eigen::VectorXd l = Eigen::Map<const Eigen::VectorXd>(lambda.data(), p.m());
  return sigma * Eigen::Map<const Eigen::VectorXd>(gf.data(), p.n()) +
         dense_jacobian(p, x).transpose() * l;
}

inline void expect_derivatives_match_finite_differences(const detail::MpcProgram& p,
                                                        const std::vector<double>& x, double sigma,
                                                        const std::vector<double>& lambda) {
  const int n = p.n();
  const int m = p.m();
  const double h = 1e-5;
  auto moved = [&](int i, double by) {
    std::vector<double> y = x;
    y[static_cast<std::size_t>(i)] += by;
    return y;
  };
  std::vector<double> g(static_cast<std::size_t>(n));
  p.grad_f(x.data(), g.data());
  const Eigen::MatrixXd J = dense_jacobian(p, x);
  std::vector<double> gp(static_cast<std::size_t>(m)), gm(static_cast<std::size_t>(m));
  for (int i = 0; i < n; ++i) {
    const std::vector<double> xp = moved(i, h), xm = moved(i, -h);
    const double fd = (p.f(xp.data()) - p.f(xm.data())) / (2 * h);
    EXPECT_NEAR(g[static_cast<std::size_t>(i)], fd, 1e-5 * (1 + std::abs(fd))) << "grad " << i;
    p.g(xp.data(), gp.data());
    p.g(xm.data(), gm.data());
    for (int r = 0; r < m; ++r) {
      const double fdj =
          (gp[static_cast<std::size_t>(r)] - gm[static_cast<std::size_t>(r)]) / (2 * h);
      EXPECT_NEAR(J(r, i), fdj, 1e-6 * (1 + std::abs(fdj))) << "jac " << r << "," << i;
    }
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  std::vector<double> hv(static_cast<std::size_t>(p.nnz_hess()));
  p.hess_values(x.data(), sigma, lambda.data(), hv.data());
  for (int e = 0; e < p.nnz_hess(); ++e) {
    const int r = p.hess_rows()[static_cast<std::size_t>(e)];
    const int c = p.hess_cols()[static_cast<std::size_t>(e)];
    ASSERT_GE(r, c) << "Ipopt wants the lower triangle";
    H(r, c) += hv[static_cast<std::size_t>(e)];
    if (r != c) H(c, r) += hv[static_cast<std::size_t>(e)];
  }
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd fd = (lagrangian_gradient(p, moved(i, h), sigma, lambda) -
                                lagrangian_gradient(p, moved(i, -h), sigma, lambda)) /
                               (2 * h);
    for (int r = 0; r < n; ++r)
      EXPECT_NEAR(H(r, i), fd(r), 1e-5 * (1 + std::abs(fd(r)))) << "hess " << r << "," << i;
  }
}

}  // namespace pamctl::test
