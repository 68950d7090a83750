#pragma once
/// \file
/// The old path (before 0.2) of <pamctl/transport/transport.hpp>: existing code still compiles.
/// New code includes <pamctl/transport/transport.hpp>. Installed by pamctl_transport, not by the
/// core.
#include <pamctl/transport/transport.hpp>
