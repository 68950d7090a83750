#pragma once
/// @file
/// One time step of a rig: what the sensors measured and what was commanded.

#include <limits>

namespace pamctl {

/// Not-a-number, used for "not measured".
inline constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

/// One row of a rig log. Fields the rig did not measure are NaN (kNotMeasured).
struct Sample {
  double time_s = kNotMeasured;        ///< time since the start of the run [s]
  double pressure_kpa = kNotMeasured;  ///< measured pressure in the muscle [kPa gauge]
  double fiber = kNotMeasured;         ///< optical fiber sensor output [any unit, e.g. V]
  double load_n = kNotMeasured;        ///< force gauge: load on the muscle [N]
  double length_mm = kNotMeasured;     ///< laser ground truth of the muscle length [mm]
  double command_kpa = kNotMeasured;   ///< pressure commanded to the E/P regulator [kPa]
};

}  // namespace pamctl
