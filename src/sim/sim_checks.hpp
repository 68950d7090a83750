#pragma once
// Internal to pamctl_sim: helpers of the parameter checks.
#include <array>
#include <string>

#include <pamctl/sim/simulator.hpp>

namespace pamctl::sim_detail {

/// "%g" of `v`, for messages.
std::string num(double v);

/// The elements of a play operator array (not in a field list's ranges): finite and >= 0.
/// `field` is the array's full name ("SimulatorParams.muscle.friction_play_mm").
void check_elements(const std::array<double, kHysteresisElements>& values,
                    const std::string& field);

}  // namespace pamctl::sim_detail
