#pragma once
/// \file
/// The old path (before 0.2) of <pamctl/sim/protocols.hpp>: existing code still compiles.
/// New code includes <pamctl/sim/protocols.hpp>. Installed by pamctl_sim, not by the core.
#include <pamctl/sim/protocols.hpp>
