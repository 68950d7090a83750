#pragma once
// Internal to pamctl_sim: helpers of the parameter checks and of the simulators' step().
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <pamctl/sim/simulator.hpp>

namespace pamctl::sim_detail {

/// "%g" of `v`, for messages.
std::string num(double v);

/// The elements of a play operator array (not in a field list's ranges): finite and >= 0.
/// `field` is the array's full name ("SimulatorParams.muscle.friction_play_mm").
void check_elements(const std::array<double, kHysteresisElements>& values,
                    const std::string& field);

/// The longest a simulator's step() advances in one call [s]: bounds the work of one call.
inline constexpr double kMaxStepS = 3600.0;

/// Splits `dt_s` (capped at kMaxStepS) into the fewest equal internal steps h <= 1 / rate_hz
/// and calls substep(h) for each; nothing for a non-finite or non-positive dt_s. Real-time safe.
template <class Substep>
void for_each_substep(double dt_s, double rate_hz, Substep&& substep) noexcept {
  if (!(std::isfinite(dt_s) && dt_s > 0.0)) return;
  dt_s = std::min(dt_s, kMaxStepS);
  const double n_real = std::ceil(dt_s * rate_hz - 1e-9);
  const long n = std::max(1L, static_cast<long>(n_real));
  const double h = dt_s / static_cast<double>(n);
  for (long k = 0; k < n; ++k) substep(h);
}

}  // namespace pamctl::sim_detail
