// The Plant interface (subclassable in Python), LoadProfile and an open-loop driver that runs a
// command sequence through any plant in C++ with the GIL released.
#include <pamctl/dataset.hpp>
#include <pamctl/error.hpp>
#include <pamctl/plant.hpp>

#include <cmath>
#include <cstdint>
#include <string>

#include "common.hpp"

namespace pamctl::python {
namespace {

/// Trampoline: a Python subclass of pamctl.Plant implements reset, step, set_load,
/// set_load_profile and time_s. step() and time_s() are called from C++ loops through
/// call_noexcept_override (GIL taken per call, exceptions deferred to the loop's caller).
class PyPlant : public Plant {
 public:
  void reset(std::uint64_t seed) override { PYBIND11_OVERRIDE_PURE(void, Plant, reset, seed); }
  Sample step(double command_kpa, double dt_s) noexcept override {
    Sample fallback;  // a plant that could not read its sensors: NaN fields
    fallback.command_kpa = command_kpa;
    return call_noexcept_override<Sample>(static_cast<const Plant*>(this), "Plant", "step",
                                          fallback, command_kpa, dt_s);
  }
  // The loop sets a run's load with set_load_profile(). A plant that implements only one of
  // the two load methods gets the other through it; a time-varying profile never reaches a
  // plant that can only take a constant load (refused, not silently turned into one value).
  void set_load(double load_n) override {
    py::gil_scoped_acquire gil;
    if (py::function f = py::get_override(static_cast<const Plant*>(this), "set_load")) {
      f(load_n);
      return;
    }
    if (py::function f = py::get_override(static_cast<const Plant*>(this), "set_load_profile")) {
      f(LoadProfile(load_n));
      return;
    }
    throw py::type_error(no_load_method());
  }
  void set_load_profile(const LoadProfile& profile) override {
    py::gil_scoped_acquire gil;
    if (py::function f = py::get_override(static_cast<const Plant*>(this), "set_load_profile")) {
      f(profile);
      return;
    }
    py::function f = py::get_override(static_cast<const Plant*>(this), "set_load");
    if (!f) throw py::type_error(no_load_method());
    const auto& pts = profile.points();
    for (const auto& pt : pts)
      if (pt.second != pts.front().second)
        throw ConfigError("load", class_name() +
                                      " implements set_load(load_n) only, and this run's load "
                                      "changes over time: implement set_load_profile(profile) "
                                      "(profile.at(time_s) is the load [N] at a plant time)");
    f(pts.front().second);
  }
  double time_s() const noexcept override {
    return call_noexcept_override<double>(static_cast<const Plant*>(this), "Plant", "time_s",
                                          kNotMeasured);
  }
  std::int64_t sample_time_ns() const noexcept override {  // optional: 0 when not given
    return call_noexcept_override<std::int64_t>(static_cast<const Plant*>(this), nullptr,
                                                "sample_time_ns", std::int64_t{0});
  }

 private:
  // The Python subclass's name (the GIL is held).
  std::string class_name() const {
    const py::object self = py::cast(static_cast<const Plant*>(this));
    return py::str(py::type::handle_of(self).attr("__name__"));
  }
  std::string no_load_method() const {
    return class_name() +
           " implements neither set_load_profile(profile) nor set_load(load_n): the loop "
           "sets each run's load through them (a rig whose load is a real weight implements "
           "set_load_profile(self, profile) and reads or ignores profile.at(time_s))";
  }
};

Dataset run_open_loop(Plant& plant, const py::handle& commands, double dt_s,
                      const py::object& reset_seed, std::int64_t run, const std::string& pattern) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s))
    throw ConfigError("dt_s", "expected a finite step > 0 s, got " + std::to_string(dt_s));
  const std::vector<double> cmd = to_vector(commands, "commands_kpa");
  if (!reset_seed.is_none()) plant.reset(reset_seed.cast<std::uint64_t>());
  PendingError::clear();
  Dataset out;
  {
    py::gil_scoped_release release;
    for (double c : cmd) {
      out.append(plant.step(c, dt_s), run, pattern);
      if (PendingError::any()) break;
    }
  }
  PendingError::rethrow_if_any();
  return out;
}

}  // namespace

void bind_plant(py::module_& m) {
  py::class_<LoadProfile>(m, "LoadProfile",
                          "A load on the muscle over time [N]: piecewise linear through "
                          "(time_s, load_n) points, constant outside them.")
      .def(py::init<>())
      .def(py::init<double>(), py::arg("load_n"), "A constant load [N].")
      .def(py::init<std::vector<std::pair<double, double>>>(), py::arg("points"),
           "From (time_s, load_n) pairs with strictly increasing times (ConfigError).")
      .def("at", &LoadProfile::at, py::arg("time_s"), "The load at `time_s` [N].")
      .def(
          "__call__",
          [](const LoadProfile& p, const py::handle& times) {
            std::vector<double> t = to_vector(times, "time_s");
            for (double& v : t) v = p.at(v);
            return to_numpy(std::move(t));
          },
          py::arg("time_s"), "The load [N] at each time of an array [s].")
      .def_property_readonly("points", &LoadProfile::points);

  py::class_<Plant, PyPlant, std::shared_ptr<Plant>>(
      m, "Plant",
      "A rig: E/P regulator, muscle and sensors. Subclass it in Python (call "
      "super().__init__()) and implement reset(seed), step(command_kpa, dt_s) -> Sample, "
      "set_load_profile(profile) (ClosedLoop sets each run's load through it; "
      "profile.at(time_s) [N]) and time_s() to put your own model or hardware driver in "
      "pamctl's C++ loops. set_load(load_n) is optional: without it a constant profile is "
      "passed on; with it alone, a constant load reaches it and a changing one is refused "
      "(ConfigError). An exception raised in step() or time_s() stops the loop and is "
      "re-raised by the call that ran it.")
      .def(py::init<>())
      .def("reset", &Plant::reset, py::arg("seed"),
           "Back to the initial state; `seed` fixes every random element.")
      .def("step", &Plant::step, py::arg("command_kpa"), py::arg("dt_s"),
           "Applies `command_kpa` [kPa] for `dt_s` [s]; returns the sensors at the end.")
      .def("set_load", &Plant::set_load, py::arg("load_n"), "A constant load [N] from now on.")
      .def("set_load_profile", &Plant::set_load_profile, py::arg("profile"),
           "A load profile over plant time.")
      .def("time_s", &Plant::time_s, "Plant time since reset [s].")
      .def("sample_time_ns", &Plant::sample_time_ns,
           "Optional: when the last step()'s sensors were read, as time.monotonic_ns() (the "
           "C++ steady clock); 0 (the default) for the moment step() returned. A rig node's "
           "sensor -> command latency starts here.");

  m.def("run_open_loop", &run_open_loop, py::arg("plant"), py::arg("commands_kpa"), py::arg("dt_s"),
        py::arg("reset_seed") = py::none(), py::arg("run") = 0, py::arg("pattern") = "",
        "Steps `plant` once per command [kPa] of a 1-D array, `dt_s` [s] each, in C++ with the "
        "GIL released (a Python plant takes it per step), and returns the samples as a Dataset "
        "(row k = the sample step k returned). Resets the plant first when `reset_seed` is "
        "given. Re-raises an exception raised by a Python plant's step().");
}

}  // namespace pamctl::python
