#pragma once
/// @file
/// The one owner of the command limits: the fields every settings struct that bounds a
/// pressure command lists (SafetySettings, PidGains, MpcSettings: min_kpa, max_kpa and a rate
/// limit) and of the reference rate limit (PidGains, MpcSettings), with their unit, help and
/// range written once. Each struct's fields() splices them in and keeps its own default (the
/// safety policy 2000 kPa/s, the MPC 500 kPa/s, the PID none) and the member names of its
/// public API. What differs is said where the field is spliced:
///   - the safety policy alone requires min_kpa >= 0 (it vents to min_kpa);
///   - the MPC's rate limit must be finite (it is a constraint of its program).
///
/// Where the limits live at run time: SafeController (safety.hpp) refuses a controller whose
/// command range (Controller::command_range()) is not inside the safety policy's; docs/
/// architecture.md, "Command limits".

#include <limits>

#include <pamctl/controllers/controller.hpp>
#include <pamctl/fields.hpp>

namespace pamctl {

/// The lowest command of `S` (its member `min_kpa`) [kPa]: any finite value; the struct adds
/// its own lower bound where it has one.
template <class S>
[[nodiscard]] Field<S, double> min_command_field(double S::*member) {
  return field("min_kpa", member, "kPa", "lowest command");
}

/// The highest command of `S` (its member `max_kpa`) [kPa]: above min_kpa, at most
/// kMaxCommandKpa.
template <class S>
[[nodiscard]] Field<S, double> max_command_field(double S::*member) {
  return field("max_kpa", member, "kPa", "highest command")
      .above([](const S& s) { return s.min_kpa; }, "min_kpa")
      .max(kMaxCommandKpa);
}

/// The rate limit of the command of `S`, named `name` in `S` ("rate_kpa_per_s",
/// "slew_kpa_per_s") [kPa/s]: > 0. infinity_allowed() where "no limit" is allowed.
template <class S>
[[nodiscard]] Field<S, double> command_rate_field(const char* name, double S::*member) {
  return field(name, member, "kPa/s", "largest command change per second").above(0.0);
}

/// The slope limit of the reference a controller of `S` tracks (its member
/// `reference_rate_mm_per_s`) [mm/s]: > 0, infinity for none.
template <class S>
[[nodiscard]] Field<S, double> reference_rate_field(double S::*member) {
  return field("reference_rate_mm_per_s", member, "mm/s", "reference rate limit")
      .above(0.0)
      .infinity_allowed();
}

}  // namespace pamctl
