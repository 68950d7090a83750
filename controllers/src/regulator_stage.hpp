#pragma once
// The regulator model's exact step at a constant command, with first and second derivatives:
// shared by PlantModel (simulation, identification) and the MPC's constraint rows. Internal to
// pamctl; not installed.

#include <cmath>

namespace pamctl::detail {

/// q(p, u) after h seconds at the constant command u from pressure p, and its derivatives.
struct RegulatorStage {
  double q = 0.0;      ///< pressure after the stage [kPa]
  double dq_dp = 0.0;  ///< dq/dp
  double dq_du = 0.0;  ///< dq/du
  double d2_pp = 0.0;  ///< d^2q/dp^2 [1/kPa]
  double d2_pu = 0.0;  ///< d^2q/dp du [1/kPa]
  double d2_uu = 0.0;  ///< d^2q/du^2 [1/kPa]
};

/// dp/dt = k(u - p) (u - p) with the rate k(e) = k_exhaust + (k_fill - k_exhaust) sigma(e / w)
/// (k = 1 / lag): the fill lag when the command is above the pressure, the exhaust lag below,
/// blended smoothly over a few `w` kPa. Integrated over h at the rate of the stage's start,
///   q = u - e exp(-h k(e)),   e = u - p,
/// which is exact for a hard switch (p approaches a constant u without crossing it, so the sign
/// of u - p stays) and reduces to the linear exact ZOH step q = a p + (1 - a) u, a = exp(-h k),
/// when k_fill = k_exhaust. Real-time safe.
inline RegulatorStage regulator_stage(double p, double u, double h, double k_fill, double k_exhaust,
                                      double w) noexcept {
  const double e = u - p;
  const double s = 1.0 / (1.0 + std::exp(-e / w));
  const double dk = k_fill - k_exhaust;
  const double k = k_exhaust + dk * s;
  const double k1 = dk * s * (1.0 - s) / w;                          // dk/de
  const double k2 = dk * s * (1.0 - s) * (1.0 - 2.0 * s) / (w * w);  // d2k/de2
  const double E = std::exp(-h * k);
  const double E1 = -h * k1 * E;
  const double E2 = -h * k2 * E + h * h * k1 * k1 * E;
  const double phi1 = E + e * E1;  // d(e E)/de
  const double phi2 = 2.0 * E1 + e * E2;
  RegulatorStage r;
  r.q = u - e * E;
  r.dq_dp = phi1;
  r.dq_du = 1.0 - phi1;
  r.d2_pp = -phi2;
  r.d2_uu = -phi2;
  r.d2_pu = phi2;
  return r;
}

/// The same stage with the regulator's slew-rate limit |dp/dt| <= rate (value only): while
/// k |u - p| > rate the pressure ramps at the limit, then it follows the lag (exact for a
/// constant k). Real-time safe.
inline double regulator_stage_limited(double p, double u, double h, double k_fill, double k_exhaust,
                                      double w, double rate) noexcept {
  const RegulatorStage free = regulator_stage(p, u, h, k_fill, k_exhaust, w);
  if (!(rate < 1e300)) return free.q;
  const double e = u - p;
  const double k = k_exhaust + (k_fill - k_exhaust) / (1.0 + std::exp(-e / w));
  const double sign = e >= 0.0 ? 1.0 : -1.0;
  if (std::abs(e) * k <= rate) return free.q;
  const double t_ramp = (std::abs(e) - rate / k) / rate;  // until k |e| = rate
  if (t_ramp >= h) return p + sign * rate * h;
  return u - sign * (rate / k) * std::exp(-k * (h - t_ramp));
}

/// A first-order lag x' = (v - x) / lag over one period h with the input v moving linearly
/// from v0 to v1 (first-order hold): x1 = a x0 + w0 v0 + w1 v1, exact for the ramp. (Holding
/// v1 over the whole period, x1 = a x0 + (1 - a) v1, makes the length answer a pressure change
/// up to a period early: with a 0.11 s lag at 10 Hz it puts 0.67 on v1 instead of 0.25.)
struct HoldWeights {
  double a = 0.0;   ///< exp(-h / lag)
  double w0 = 0.0;  ///< weight of the input at the period's start
  double w1 = 0.0;  ///< weight of the input at its end
  /// x1 from x0 with the input moving from v0 to v1.
  double step(double x0, double v0, double v1) const noexcept { return a * x0 + w0 * v0 + w1 * v1; }
};
inline HoldWeights first_order_hold(double lag_s, double h_s) noexcept {
  HoldWeights w;
  w.a = std::exp(-h_s / lag_s);
  w.w1 = 1.0 - (lag_s / h_s) * (1.0 - w.a);
  w.w0 = (1.0 - w.a) - w.w1;
  return w;
}

}  // namespace pamctl::detail
