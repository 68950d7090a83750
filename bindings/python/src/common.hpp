#pragma once
/// @file
/// Shared helpers of the pamctl Python bindings: numpy conversions, the slot that carries a
/// Python exception out of a noexcept per-tick override, and the binding of a settings
/// struct's field list.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <exception>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/fields.hpp>

namespace pamctl::python {

namespace py = pybind11;

/// Binds every field of `S::fields()` as a read-write attribute whose docstring is the field's
/// help and allowed range, and the static `field_names()` (the list, in order, for tests): a
/// field cannot be missing from Python. Returns the class for further definitions.
template <class S, class... Options>
py::class_<S, Options...> def_fields(py::class_<S, Options...> c) {
  const auto list = S::fields();
  list.for_each([&c, &list](const auto& f) {
    c.def_readwrite(f.name, f.member, field_doc(f, list.notation).c_str());
  });
  c.def_static("field_names", &field_names<S>, "The names of the fields, in declaration order.");
  return c;
}

/// Binds every field of the struct `S` that `Outer` holds at `part` as a read-only attribute
/// of `Outer`, with its help (a report's figures: TrainSummary): none can be missing. Returns
/// the class for further definitions.
template <class S, class Outer, class... Options>
py::class_<Outer, Options...>& def_fields_readonly(py::class_<Outer, Options...>& c,
                                                   S Outer::*part) {
  const auto list = S::fields();
  list.for_each([&c, &list, part](const auto& f) {
    const auto member = f.member;
    c.def_property_readonly(
        f.name, [part, member](const Outer& o) { return (o.*part).*member; },
        field_doc(f, list.notation).c_str());
  });
  return c;
}

/// A 1-D float64 array owning `values` (moved, no copy).
py::array_t<double> to_numpy(std::vector<double>&& values);
/// A copy of a 1-D array-like as doubles (any numeric dtype is converted). Throws ValueError
/// naming `what` if the array is not 1-D.
std::vector<double> to_vector(const py::handle& obj, const char* what);

/// The per-tick calls (Plant::step, Estimator::update, Controller::update) are noexcept, so a
/// Python override that raises cannot unwind through the C++ loop calling it. The trampoline
/// stores the first such exception here and returns a "not measured"/failed value; the binding
/// that ran the loop re-raises it in Python once the loop has returned.
class PendingError {
 public:
  /// Stores the exception being handled (call from a catch block). Keeps the first one only.
  static void store_current() noexcept;
  /// True when an exception is waiting.
  static bool any() noexcept;
  /// Re-raises the stored exception (and clears it) if there is one.
  static void rethrow_if_any();
  /// Drops any stored exception (before a new loop starts).
  static void clear() noexcept;
};

/// Calls the Python override `name` of a noexcept virtual and converts its result to Ret.
/// Acquires the GIL (the C++ loop may run with it released). When the override raises or
/// returns the wrong type, or is missing and `type_name` is not null (a required method), the
/// exception goes to PendingError and `fallback` is returned; a missing optional override
/// (`type_name` null) just returns `fallback`.
template <class Ret, class Self, class... Args>
Ret call_noexcept_override(const Self* self, const char* type_name, const char* name, Ret fallback,
                           Args&&... args) noexcept {
  try {
    py::gil_scoped_acquire gil;
    try {
      py::function override = py::get_override(self, name);
      if (!override) {
        if (type_name == nullptr) return fallback;
        throw py::type_error(std::string(type_name) + "." + name +
                             "() is not implemented by the Python subclass");
      }
      py::object result = override(std::forward<Args>(args)...);
      try {
        return result.template cast<Ret>();
      } catch (const py::cast_error&) {
        throw py::type_error(std::string(name) + "() returned " +
                             std::string(py::str(py::type::handle_of(result).attr("__name__"))) +
                             ", expected " + py::type_id<Ret>());
      }
    } catch (...) {
      PendingError::store_current();
    }
  } catch (...) {
    // The GIL could not be taken (interpreter shutting down): nothing to report to.
  }
  return fallback;
}

/// As call_noexcept_override for a void virtual; a missing override does nothing.
template <class Self, class... Args>
void call_noexcept_override_void(const Self* self, const char* name, Args&&... args) noexcept {
  try {
    py::gil_scoped_acquire gil;
    try {
      py::function override = py::get_override(self, name);
      if (override) override(std::forward<Args>(args)...);
    } catch (...) {
      PendingError::store_current();
    }
  } catch (...) {
  }
}

void bind_errors(py::module_& m);
void bind_core(py::module_& m);
void bind_plant(py::module_& m);
void bind_estimators(py::module_& m);
void bind_controllers(py::module_& m);
void bind_sim(py::module_& m);
void bind_training(py::module_& m);
void bind_loop(py::module_& m);
void bind_joint_loop(py::module_& m);  // bind_joint_loop.cpp
void bind_transport(py::module_& m);   // bind_transport.cpp: RigNode (with Fast DDS)
/// Gives every bound class with read-write fields and no __repr__ of its own a repr listing
/// them, `PidGains(kp_kpa_per_mm=..., ...)` (call after all classes are bound).
void add_field_reprs(py::module_& m);

}  // namespace pamctl::python
