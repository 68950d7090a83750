// The rig simulator (a Plant) with its parameter structs, and the paper's protocols and data
// sets. simulate_set() runs with the GIL released.
#include <pamctl/error.hpp>
#include <pamctl/sim/joint_protocols.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

#include <optional>
#include <string>

#include "common.hpp"

namespace pamctl::python {
namespace {

// A parameter struct of the simulator bound from its field list (def_fields: attributes,
// docstrings with the ranges, field_names(), the repr of add_field_reprs()), with validate() and
// to_dict(): {field: value} in list order, nested structs as dicts.
template <class S>
py::class_<S> def_params(py::module_& m, const char* name, const char* doc) {
  py::class_<S> c = def_fields(py::class_<S>(m, name, doc));
  c.def(py::init<>());
  c.def("validate", &S::validate, "Raises ConfigError naming the field and its allowed range.");
  c.def(
      "to_dict",
      [](const py::object& self) {
        py::dict d;
        for (const std::string& f : field_names<S>()) {
          py::object v = self.attr(f.c_str());
          d[py::str(f)] = py::hasattr(v, "to_dict") ? v.attr("to_dict")() : v;
        }
        return d;
      },
      "The parameters as a dict (nested structs as dicts).");
  return c;
}

// str() of the bound enum `name` is the C++ to_string(): the name the tool and the rig logs
// use ("train-rich").
template <class E>
void str_is_to_string(py::module_& m, const char* name) {
  py::object type = m.attr(name);
  type.attr("__str__") = py::cpp_function([](E v) { return std::string(to_string(v)); },
                                          py::name("__str__"), py::is_method(type));
}

Pattern to_pattern(const py::object& p) {
  if (py::isinstance<py::str>(p)) return pattern_from_string(p.cast<std::string>());
  return p.cast<Pattern>();
}

ProtocolSet to_set(const py::object& s) {
  if (py::isinstance<py::str>(s)) return protocol_set_from_string(s.cast<std::string>());
  return s.cast<ProtocolSet>();
}

// Runs `run(progress)` (a set's simulation) with the GIL released; a Python `progress(done,
// total)` is called with the GIL after each run, and what it raises is raised here.
template <class Run>
Dataset simulate_with_progress(const py::object& progress, Run run) {
  Dataset out;
  if (progress.is_none()) {
    py::gil_scoped_release release;
    out = run(SimulateProgress{});
    return out;
  }
  py::function cb = progress.cast<py::function>();
  PendingError::clear();
  {
    py::gil_scoped_release release;
    out = run([&cb](std::size_t done, std::size_t total) {
      if (PendingError::any()) return;
      py::gil_scoped_acquire gil;
      try {
        cb(done, total);
      } catch (...) {
        PendingError::store_current();
      }
    });
  }
  PendingError::rethrow_if_any();
  return out;
}

// The options of a set's simulation (SimulateOptions, JointSimulateOptions): attributes from
// the field list, a keyword constructor with the defaults, validate().
template <class O, class Params>
void def_simulate_options(py::module_& m, const char* name, const char* doc,
                          const char* params_repr) {
  def_fields(py::class_<O>(m, name, doc))
      .def(py::init([](std::uint64_t seed, double rate_hz, const Params& params, double rest_s) {
             O o;
             o.seed = seed;
             o.rate_hz = rate_hz;
             o.params = params;
             o.rest_s = rest_s;
             return o;
           }),
           py::arg("seed") = 1, py::arg("rate_hz") = 10.0,
           py::arg_v("params", Params::paper(), params_repr), py::arg("rest_s") = 10.0)
      .def("validate", &O::validate);
}

void bind_joint(py::module_& m);

}  // namespace

void bind_sim(py::module_& m) {
  def_params<RegulatorParams>(m, "RegulatorParams",
                              "E/P regulator and pneumatic line: dead time, first-order lag, rate "
                              "limit. Units in the field names, ranges in their docstrings.");
  def_params<MuscleParams>(m, "MuscleParams",
                           "The McKibben muscle: contraction, load effect, braid-friction "
                           "hysteresis, mechanics. Units in the field names, ranges in their "
                           "docstrings.");
  def_params<FiberParams>(m, "FiberParams",
                          "The optical fiber and photo detector: macrobending (Eq. 1), "
                          "microbending, memory, noise. Units in the field names, ranges in "
                          "their docstrings.");
  def_params<SensorParams>(m, "SensorParams",
                           "Noise and resolution of the pressure sensor, laser and force gauge. "
                           "Units in the field names, ranges in their docstrings.");
  def_params<SimulatorParams>(m, "SimulatorParams",
                              "Every parameter of the rig simulator; the defaults are the paper() "
                              "preset. Change a nested field in place "
                              "(params.muscle.max_contraction_mm = 20.0); assign array fields as "
                              "whole lists.")
      .def_static("paper", &SimulatorParams::paper,
                  "The preset calibrated against the paper (Figs. 4-6, Table 2).");

  py::class_<RigSimulator, Plant, std::shared_ptr<RigSimulator>>(
      m, "RigSimulator",
      "The digital twin of the paper's rig behind the Plant interface: step(command_kpa, dt_s) "
      "returns the sensors (pressure_kpa, fiber [V], load_n, length_mm = laser truth). "
      "Deterministic for a given params and seed.")
      .def(py::init<const SimulatorParams&, std::uint64_t>(),
           py::arg_v("params", SimulatorParams::paper(), "SimulatorParams.paper()"),
           py::arg("seed") = 1, "Validates `params` (ConfigError) and resets with `seed`.")
      .def_property_readonly("params", &RigSimulator::params)
      .def("hold_length", &RigSimulator::hold_length, py::arg("length_mm"),
           "Clamps both ends at `length_mm` [mm] (Fig. 6 experiment); None releases.")
      .def("true_pressure_kpa", &RigSimulator::true_pressure_kpa,
           "Noise-free muscle pressure [kPa].")
      .def("true_length_mm", &RigSimulator::true_length_mm, "Noise-free length [mm].")
      .def("true_fiber_v", &RigSimulator::true_fiber_v, "Noise-free fiber output before ADC [V].")
      .def(
          "bend_radius_mm",
          [](const RigSimulator& s, const py::object& length_mm) -> py::object {
            if (py::isinstance<py::float_>(length_mm) || py::isinstance<py::int_>(length_mm))
              return py::float_(s.bend_radius_mm(length_mm.cast<double>()));
            std::vector<double> l = to_vector(length_mm, "length_mm");
            for (double& v : l) v = s.bend_radius_mm(v);
            return to_numpy(std::move(l));
          },
          py::arg("length_mm"), "Bend radius of Eq. 1 [mm] at a length or array of lengths.");

  py::enum_<Pattern>(m, "Pattern", "A driving pattern of the muscle pressure (Section 3.1).")
      .value("STEP", Pattern::kStep, "0 -> 300 kPa in 50 kPa steps of 5 s, then back down")
      .value("TRIANGLE", Pattern::kTriangle, "0 -> 300 kPa over 30 s, back over 30 s")
      .value("RANDOM", Pattern::kRandom, "a uniform level in [10, 300] kPa every 4 s")
      .value("MANUAL", Pattern::kManual, "a hand-turned regulator: smooth random motion")
      .value("DWELL", Pattern::kDwell, "random levels (half small moves) held 2-15 s")
      .value("GLIDE", Pattern::kGlide, "smooth glides, half small reversals, with pauses");
  py::enum_<ProtocolSet>(m, "ProtocolSet", "A data set of the paper.")
      .value("TRAIN", ProtocolSet::kTrain, "3 patterns x 1.2, 1.7, 2.1, 2.6 N")
      .value("TEST", ProtocolSet::kTest, "3 patterns x 1.4, 1.9, 2.4 N")
      .value("MANUAL", ProtocolSet::kManual, "manual x 1.5 N, 2 minutes")
      .value("TRAIN_RICH", ProtocolSet::kTrainRich,
             "train's 12 runs, then dwell and glide x the same loads");
  str_is_to_string<Pattern>(m, "Pattern");
  str_is_to_string<ProtocolSet>(m, "ProtocolSet");

  py::class_<RunSpec>(m, "RunSpec", "One (pattern, load) run of a set.")
      .def_readonly("pattern", &RunSpec::pattern)
      .def_readonly("load_n", &RunSpec::load_n)
      .def("__repr__", [](const RunSpec& r) {
        return std::string("RunSpec(") + to_string(r.pattern) +
               ", load_n=" + std::to_string(r.load_n) + ")";
      });

  m.def(
      "command_profile",
      [](const py::object& pattern, double duration_s, double rate_hz, std::uint64_t seed) {
        return to_numpy(command_profile(to_pattern(pattern), duration_s, rate_hz, seed));
      },
      py::arg("pattern"), py::arg("duration_s"), py::arg("rate_hz") = 10.0, py::arg("seed") = 1,
      "Command profile [kPa] of a pattern (Pattern or 'step'|'triangle'|'random'|'manual'): "
      "value k is the command for t = k / rate_hz.");
  m.def(
      "run_duration_s", [](const py::object& p) { return run_duration_s(to_pattern(p)); },
      py::arg("pattern"), "Run length of a pattern in a data set [s].");
  m.def(
      "protocol_runs", [](const py::object& s) { return protocol_runs(to_set(s)); }, py::arg("set"),
      "The (pattern, load) runs of a set, in simulate_set() order.");

  def_simulate_options<SimulateOptions, SimulatorParams>(
      m, "SimulateOptions", "Options of simulate_set().", "SimulatorParams.paper()");

  m.def(
      "simulate_set",
      [](const py::object& set, const py::object& options, const py::object& progress) {
        const SimulateOptions o =
            options.is_none() ? SimulateOptions{} : options.cast<SimulateOptions>();
        const ProtocolSet s = to_set(set);
        return simulate_with_progress(
            progress, [&](const SimulateProgress& p) { return simulate_set(s, o, p); });
      },
      py::arg("set"), py::arg("options") = py::none(), py::arg("progress") = py::none(),
      "Simulates a data set of the paper (ProtocolSet or 'train'|'test'|'manual') as a Dataset "
      "with one run per (pattern, load), GIL released. `progress(done, total)` is called after "
      "each run.");
  bind_joint(m);
}

namespace {

void bind_joint(py::module_& m) {
  def_params<JointMuscleParams>(
      m, "JointMuscleParams",
      "One muscle of the antagonistic joint: the rig's parts (regulator, muscle, fiber, "
      "sensors) and the force law of a muscle on a cable (docs/simulator.md).")
      .def("stiffness_n_per_mm", &JointMuscleParams::stiffness_n_per_mm, py::arg("p_kpa"),
           "Stiffness at a pressure [N/mm].")
      .def("unloaded_length_mm", &JointMuscleParams::unloaded_length_mm, py::arg("p_kpa"),
           "Length at zero tension, without friction or creep [mm].");
  def_params<JointParams>(m, "JointParams", "The link, the pulley and the encoder.");
  def_params<JointSimulatorParams>(m, "JointSimulatorParams",
                                   "Every parameter of the joint simulator; the defaults are "
                                   "the paper() preset.")
      .def_static("paper", &JointSimulatorParams::paper,
                  "Two muscles of the paper's rig on a small elbow-like link.");
  py::enum_<JointMuscle>(m, "JointMuscle", "The two muscles of a joint.")
      .value("FLEXOR", JointMuscle::kFlexor, "shortening it raises the angle")
      .value("EXTENSOR", JointMuscle::kExtensor, "shortening it lowers the angle");
  str_is_to_string<JointMuscle>(m, "JointMuscle");

  py::class_<JointSample>(m, "JointSample", "What the joint's sensors read at the end of a step.")
      .def_readonly("time_s", &JointSample::time_s)
      .def_readonly("angle_deg", &JointSample::angle_deg, "the encoder [deg]")
      .def_property_readonly(
          "flexor", [](const JointSample& s) { return s.muscle[0]; },
          "the flexor's sensors (a Sample: load_n is its cable tension)")
      .def_property_readonly(
          "extensor", [](const JointSample& s) { return s.muscle[1]; },
          "the extensor's sensors (a Sample: load_n is its cable tension)")
      .def("__repr__", [](const JointSample& s) {
        return "JointSample(time_s=" + std::to_string(s.time_s) +
               ", angle_deg=" + std::to_string(s.angle_deg) + ")";
      });

  // A true value of one muscle, the muscle a JointMuscle or its name ("flexor").
  using TrueValue = double (JointSimulator::*)(JointMuscle) const noexcept;
  auto per_muscle = [](TrueValue f) {
    return [f](const JointSimulator& j, const py::object& m) {
      if (!py::isinstance<py::str>(m)) return (j.*f)(m.cast<JointMuscle>());
      const std::string name = m.cast<std::string>();
      for (JointMuscle jm : {JointMuscle::kFlexor, JointMuscle::kExtensor})
        if (name == to_string(jm)) return (j.*f)(jm);
      throw ConfigError("muscle", "expected 'flexor' or 'extensor', got '" + name + "'");
    };
  };
  py::class_<JointSimulator>(
      m, "JointSimulator",
      "An antagonistic joint of two smart muscles (docs/simulator.md): step(flexor_kpa, "
      "extensor_kpa, dt_s) returns a JointSample. Deterministic for a given params and seed.")
      .def(py::init<const JointSimulatorParams&, std::uint64_t>(),
           py::arg_v("params", JointSimulatorParams::paper(), "JointSimulatorParams.paper()"),
           py::arg("seed") = 1, "Validates `params` (ConfigError) and resets with `seed`.")
      .def("reset", &JointSimulator::reset, py::arg("seed"),
           "Both muscles vented, the link at rest, virgin fibers, time 0.")
      .def(
          "step",
          [](JointSimulator& j, double flexor_kpa, double extensor_kpa, double dt_s) {
            return j.step({flexor_kpa, extensor_kpa}, dt_s);
          },
          py::arg("flexor_kpa"), py::arg("extensor_kpa"), py::arg("dt_s"),
          "Applies both commands for dt_s seconds; the sensors at the end.")
      .def("set_load", &JointSimulator::set_load, py::arg("payload_n"),
           "A constant payload weight [N] from now on.")
      .def_property_readonly("time_s", &JointSimulator::time_s)
      .def_property_readonly("params", &JointSimulator::params)
      .def_property_readonly("payload_n", &JointSimulator::payload_n)
      .def("true_angle_deg", &JointSimulator::true_angle_deg)
      .def("true_velocity_deg_s", &JointSimulator::true_velocity_deg_s)
      .def("true_pressure_kpa", per_muscle(&JointSimulator::true_pressure_kpa), py::arg("muscle"))
      .def("true_length_mm", per_muscle(&JointSimulator::true_length_mm), py::arg("muscle"))
      .def("true_tension_n", per_muscle(&JointSimulator::true_tension_n), py::arg("muscle"))
      .def("true_fiber_v", per_muscle(&JointSimulator::true_fiber_v), py::arg("muscle"));

  def_simulate_options<JointSimulateOptions, JointSimulatorParams>(
      m, "JointSimulateOptions", "Options of simulate_joint_set().",
      "JointSimulatorParams.paper()");
  m.def(
      "simulate_joint_set",
      [](const py::object& set, const py::object& options, const py::object& progress) {
        const JointSimulateOptions o =
            options.is_none() ? JointSimulateOptions{} : options.cast<JointSimulateOptions>();
        const ProtocolSet s = to_set(set);
        return simulate_with_progress(
            progress, [&](const SimulateProgress& p) { return simulate_joint_set(s, o, p); });
      },
      py::arg("set"), py::arg("options") = py::none(), py::arg("progress") = py::none(),
      "Simulates a data set on the antagonistic joint (the loads are payloads) as a Dataset "
      "with both muscles' columns and angle_deg, GIL released.");
}

}  // namespace
}  // namespace pamctl::python
