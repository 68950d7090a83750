// The rig simulator (a Plant) with its parameter structs, and the paper's protocols and data
// sets. simulate_set() runs with the GIL released.
#include <pamctl/error.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

#include <initializer_list>
#include <optional>
#include <string>

#include "common.hpp"

namespace pamctl::python {
namespace {

// to_dict() for a parameter struct: {field: value}, nested structs as dicts.
template <class Class>
void add_to_dict(Class& c, std::initializer_list<const char*> names) {
  std::vector<std::string> fields(names.begin(), names.end());
  c.def(
      "to_dict",
      [fields](const py::object& self) {
        py::dict d;
        for (const auto& f : fields) {
          py::object v = self.attr(f.c_str());
          d[py::str(f)] = py::hasattr(v, "to_dict") ? v.attr("to_dict")() : v;
        }
        return d;
      },
      "The parameters as a dict (nested structs as dicts).");
  c.def("__repr__", [fields](const py::object& self) {
    std::string s = std::string(py::str(py::type::handle_of(self).attr("__name__"))) + "(";
    for (std::size_t i = 0; i < fields.size(); ++i)
      s += (i ? ", " : "") + fields[i] + "=" + std::string(py::repr(self.attr(fields[i].c_str())));
    return s + ")";
  });
}

Pattern to_pattern(const py::object& p) {
  if (py::isinstance<py::str>(p)) return pattern_from_string(p.cast<std::string>());
  return p.cast<Pattern>();
}

ProtocolSet to_set(const py::object& s) {
  if (py::isinstance<py::str>(s)) return protocol_set_from_string(s.cast<std::string>());
  return s.cast<ProtocolSet>();
}

}  // namespace

void bind_sim(py::module_& m) {
  {
    py::class_<RegulatorParams> c(
        m, "RegulatorParams",
        "E/P regulator and pneumatic line: dead time, first-order lag, rate limit. Units in the "
        "field names; ranges: pamctl/sim/simulator.hpp.");
    c.def(py::init<>());
    c.def_readwrite("dead_time_s", &RegulatorParams::dead_time_s);
    c.def_readwrite("fill_time_constant_s", &RegulatorParams::fill_time_constant_s);
    c.def_readwrite("exhaust_time_constant_s", &RegulatorParams::exhaust_time_constant_s);
    c.def_readwrite("rate_limit_kpa_per_s", &RegulatorParams::rate_limit_kpa_per_s);
    c.def_readwrite("max_pressure_kpa", &RegulatorParams::max_pressure_kpa);
    add_to_dict(c, {"dead_time_s", "fill_time_constant_s", "exhaust_time_constant_s",
                    "rate_limit_kpa_per_s", "max_pressure_kpa"});
  }
  {
    py::class_<MuscleParams> c(
        m, "MuscleParams",
        "The McKibben muscle: contraction, load effect, braid-friction hysteresis, mechanics. "
        "Units in the field names; ranges: pamctl/sim/simulator.hpp.");
    c.def(py::init<>());
    c.def_readwrite("rest_length_mm", &MuscleParams::rest_length_mm);
    c.def_readwrite("max_contraction_mm", &MuscleParams::max_contraction_mm);
    c.def_readwrite("threshold_kpa", &MuscleParams::threshold_kpa);
    c.def_readwrite("saturation_kpa", &MuscleParams::saturation_kpa);
    c.def_readwrite("load_contraction_loss_per_n", &MuscleParams::load_contraction_loss_per_n);
    c.def_readwrite("rest_compliance_mm_per_n", &MuscleParams::rest_compliance_mm_per_n);
    c.def_readwrite("stiffening_kpa", &MuscleParams::stiffening_kpa);
    c.def_readwrite("friction_play_mm", &MuscleParams::friction_play_mm);
    c.def_readwrite("friction_weights", &MuscleParams::friction_weights);
    c.def_readwrite("friction_pressure_kpa", &MuscleParams::friction_pressure_kpa);
    c.def_readwrite("creep_fraction", &MuscleParams::creep_fraction);
    c.def_readwrite("creep_time_constant_s", &MuscleParams::creep_time_constant_s);
    c.def_readwrite("natural_frequency_hz", &MuscleParams::natural_frequency_hz);
    c.def_readwrite("damping_ratio", &MuscleParams::damping_ratio);
    c.def_readwrite("held_stiffness_n_per_mm", &MuscleParams::held_stiffness_n_per_mm);
    add_to_dict(c, {"rest_length_mm", "max_contraction_mm", "threshold_kpa", "saturation_kpa",
                    "load_contraction_loss_per_n", "rest_compliance_mm_per_n", "stiffening_kpa",
                    "friction_play_mm", "friction_weights", "friction_pressure_kpa",
                    "creep_fraction", "creep_time_constant_s", "natural_frequency_hz",
                    "damping_ratio", "held_stiffness_n_per_mm"});
  }
  {
    py::class_<FiberParams> c(
        m, "FiberParams",
        "The optical fiber and photo detector: macrobending (Eq. 1), microbending, memory, noise. "
        "Units in the field names; ranges: pamctl/sim/simulator.hpp.");
    c.def(py::init<>());
    c.def_readwrite("r0_mm", &FiberParams::r0_mm);
    c.def_readwrite("l0_mm", &FiberParams::l0_mm);
    c.def_readwrite("theta0_deg", &FiberParams::theta0_deg);
    c.def_readwrite("macro_gain_db", &FiberParams::macro_gain_db);
    c.def_readwrite("macro_radius_mm", &FiberParams::macro_radius_mm);
    c.def_readwrite("load_gain_db_per_n", &FiberParams::load_gain_db_per_n);
    c.def_readwrite("load_saturation_n", &FiberParams::load_saturation_n);
    c.def_readwrite("load_pressure_coupling", &FiberParams::load_pressure_coupling);
    c.def_readwrite("pressure_gain_db", &FiberParams::pressure_gain_db);
    c.def_readwrite("pressure_exponent", &FiberParams::pressure_exponent);
    c.def_readwrite("reference_pressure_kpa", &FiberParams::reference_pressure_kpa);
    c.def_readwrite("micro_play_kpa", &FiberParams::micro_play_kpa);
    c.def_readwrite("micro_weights", &FiberParams::micro_weights);
    c.def_readwrite("creep_fraction", &FiberParams::creep_fraction);
    c.def_readwrite("creep_time_constant_s", &FiberParams::creep_time_constant_s);
    c.def_readwrite("memory_softening", &FiberParams::memory_softening);
    c.def_readwrite("memory_recovery_s", &FiberParams::memory_recovery_s);
    c.def_readwrite("led_volts", &FiberParams::led_volts);
    c.def_readwrite("led_drift_fraction", &FiberParams::led_drift_fraction);
    c.def_readwrite("led_drift_time_s", &FiberParams::led_drift_time_s);
    c.def_readwrite("detector_noise_v", &FiberParams::detector_noise_v);
    c.def_readwrite("adc_bits", &FiberParams::adc_bits);
    c.def_readwrite("adc_full_scale_v", &FiberParams::adc_full_scale_v);
    add_to_dict(c, {"r0_mm",
                    "l0_mm",
                    "theta0_deg",
                    "macro_gain_db",
                    "macro_radius_mm",
                    "load_gain_db_per_n",
                    "load_saturation_n",
                    "load_pressure_coupling",
                    "pressure_gain_db",
                    "pressure_exponent",
                    "reference_pressure_kpa",
                    "micro_play_kpa",
                    "micro_weights",
                    "creep_fraction",
                    "creep_time_constant_s",
                    "memory_softening",
                    "memory_recovery_s",
                    "led_volts",
                    "led_drift_fraction",
                    "led_drift_time_s",
                    "detector_noise_v",
                    "adc_bits",
                    "adc_full_scale_v"});
  }
  {
    py::class_<SensorParams> c(
        m, "SensorParams",
        "Noise and resolution of the pressure sensor, laser and force "
        "gauge. Units in the field names; ranges: pamctl/sim/simulator.hpp.");
    c.def(py::init<>());
    c.def_readwrite("pressure_noise_kpa", &SensorParams::pressure_noise_kpa);
    c.def_readwrite("pressure_resolution_kpa", &SensorParams::pressure_resolution_kpa);
    c.def_readwrite("laser_noise_mm", &SensorParams::laser_noise_mm);
    c.def_readwrite("laser_resolution_mm", &SensorParams::laser_resolution_mm);
    c.def_readwrite("force_noise_n", &SensorParams::force_noise_n);
    add_to_dict(c, {"pressure_noise_kpa", "pressure_resolution_kpa", "laser_noise_mm",
                    "laser_resolution_mm", "force_noise_n"});
  }
  {
    py::class_<SimulatorParams> c(m, "SimulatorParams",
                                  "Every parameter of the rig simulator; the defaults are the "
                                  "paper() preset. Change a nested field in place "
                                  "(params.muscle.max_contraction_mm = 20.0); assign array "
                                  "fields as whole lists.");
    c.def(py::init<>())
        .def_readwrite("regulator", &SimulatorParams::regulator)
        .def_readwrite("muscle", &SimulatorParams::muscle)
        .def_readwrite("fiber", &SimulatorParams::fiber)
        .def_readwrite("sensors", &SimulatorParams::sensors)
        .def_readwrite("internal_rate_hz", &SimulatorParams::internal_rate_hz)
        .def_static("paper", &SimulatorParams::paper,
                    "The preset calibrated against the paper (Figs. 4-6, Table 2).")
        .def("validate", &SimulatorParams::validate,
             "Raises ConfigError naming the field and its allowed range.");
    add_to_dict(c, {"regulator", "muscle", "fiber", "sensors", "internal_rate_hz"});
  }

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
  // str() is the C++ to_string(): the name the tool and the rig logs use ("train-rich").
  m.attr("Pattern").attr("__str__") =
      py::cpp_function([](Pattern p) { return std::string(to_string(p)); }, py::name("__str__"),
                       py::is_method(m.attr("Pattern")));
  m.attr("ProtocolSet").attr("__str__") =
      py::cpp_function([](ProtocolSet s) { return std::string(to_string(s)); }, py::name("__str__"),
                       py::is_method(m.attr("ProtocolSet")));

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

  def_fields(py::class_<SimulateOptions>(m, "SimulateOptions", "Options of simulate_set()."))
      .def(py::init([](std::uint64_t seed, double rate_hz, const SimulatorParams& params,
                       double rest_s) {
             SimulateOptions o;
             o.seed = seed;
             o.rate_hz = rate_hz;
             o.params = params;
             o.rest_s = rest_s;
             return o;
           }),
           py::arg("seed") = 1, py::arg("rate_hz") = 10.0,
           py::arg_v("params", SimulatorParams::paper(), "SimulatorParams.paper()"),
           py::arg("rest_s") = 10.0)
      .def("validate", &SimulateOptions::validate);

  m.def(
      "simulate_set",
      [](const py::object& set, const py::object& options, const py::object& progress) {
        const SimulateOptions o =
            options.is_none() ? SimulateOptions{} : options.cast<SimulateOptions>();
        const ProtocolSet s = to_set(set);
        Dataset out;
        if (progress.is_none()) {
          py::gil_scoped_release release;
          out = simulate_set(s, o);
        } else {
          py::function cb = progress.cast<py::function>();
          PendingError::clear();
          {
            py::gil_scoped_release release;
            out = simulate_set(s, o, [&cb](std::size_t done, std::size_t total) {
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
        }
        return out;
      },
      py::arg("set"), py::arg("options") = py::none(), py::arg("progress") = py::none(),
      "Simulates a data set of the paper (ProtocolSet or 'train'|'test'|'manual') as a Dataset "
      "with one run per (pattern, load), GIL released. `progress(done, total)` is called after "
      "each run.");
}

}  // namespace pamctl::python
