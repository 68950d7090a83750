#pragma once
/// @file
/// One time step of a rig: what the sensors measured and what was commanded.

#include <limits>

#include <pamctl/fields.hpp>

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

  /// The fields (Python bindings): data of one tick, any value (NaN: not measured).
  [[nodiscard]] static auto fields() {
    using S = Sample;
    const auto x = [](const char* name, double S::*m, const char* unit, const char* help) {
      return field(name, m, unit, help).any_value();
    };
    return field_list<S>(
        "Sample", RangeNotation::kInterval,
        x("time_s", &S::time_s, "s", "time since the start of the run [s]"),
        x("pressure_kpa", &S::pressure_kpa, "kPa", "measured pressure [kPa gauge]"),
        x("fiber", &S::fiber, "", "optical fiber sensor output [V]"),
        x("load_n", &S::load_n, "N", "load on the muscle [N]"),
        x("length_mm", &S::length_mm, "mm", "laser ground truth of the length [mm]"),
        x("command_kpa", &S::command_kpa, "kPa", "pressure command [kPa]"));
  }
};

}  // namespace pamctl
