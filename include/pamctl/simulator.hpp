#pragma once
/// \file
/// The old path (before 0.2) of <pamctl/sim/simulator.hpp>: existing code still compiles.
/// New code includes <pamctl/sim/simulator.hpp>. Installed by pamctl_sim, not by the core.
#include <pamctl/sim/simulator.hpp>
