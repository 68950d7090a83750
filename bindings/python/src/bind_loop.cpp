// The closed loop and what it is made of: PID, references, safety settings, the grey-box plant
// model and its identification. ClosedLoop.run() and identify_plant() release the GIL.
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/error.hpp>
#include <pamctl/loop/closed_loop.hpp>
#include <pamctl/loop/pid_tuning.hpp>

#include <cmath>
#include <memory>

#include "common.hpp"

namespace pamctl::python {
namespace {

/// Trampoline: a Python reference implements at(time_s) and optionally jumps_between(t0, t1)
/// (default: False) and kind() (default "python").
class PyReference : public ReferenceSource {
 public:
  double at(double time_s) const noexcept override {
    return call_noexcept_override<double>(static_cast<const ReferenceSource*>(this),
                                          "ReferenceSource", "at", kNotMeasured, time_s);
  }
  bool jumps_between(double t0_s, double t1_s) const noexcept override {
    return call_noexcept_override<bool>(static_cast<const ReferenceSource*>(this), nullptr,
                                        "jumps_between", false, t0_s, t1_s);
  }
  std::string_view kind() const noexcept override {
    kind_ = call_noexcept_override<std::string>(static_cast<const ReferenceSource*>(this), nullptr,
                                                "kind", std::string("python"));
    return kind_;
  }

 private:
  mutable std::string kind_;
};

LoadProfile to_load(const py::object& load) {
  if (py::isinstance<LoadProfile>(load)) return load.cast<LoadProfile>();
  if (py::isinstance<py::float_>(load) || py::isinstance<py::int_>(load))
    return LoadProfile(load.cast<double>());
  return LoadProfile(load.cast<std::vector<std::pair<double, double>>>());
}

py::dict summary_dict(const LoopSummary& s) {
  py::dict d;
  s.for_each_scalar([&](const char* name, auto v) { d[name] = v; });
  py::list steps;
  for (const auto& m : s.steps) {
    py::dict step;
    for_each_field(m, [&](const char* name, double v) { step[name] = v; });
    steps.append(step);
  }
  d["steps"] = steps;
  return d;
}

template <class F>
py::object vectorised(const py::object& x, F f) {
  if (py::isinstance<py::float_>(x) || py::isinstance<py::int_>(x))
    return py::float_(f(x.cast<double>()));
  std::vector<double> v = to_vector(x, "values");
  for (double& e : v) e = f(e);
  return to_numpy(std::move(v));
}

}  // namespace

void bind_loop(py::module_& m) {
  // ---------------------------------------------------------------- PID
  py::enum_<AntiWindup>(m, "AntiWindup")
      .value("BACK_CALCULATION", AntiWindup::kBackCalculation)
      .value("CONDITIONAL", AntiWindup::kConditional);

  def_fields(
      py::class_<PidGains>(m, "PidGains",
                           "PID gains and limits (units in the names); simulated_rig() is the "
                           "preset tuned on the simulator."))
      .def(py::init<>())
      .def("validate", &PidGains::validate)
      .def_static("simulated_rig", &PidGains::simulated_rig)
      .def_static("for_plant", &PidGains::for_plant, py::arg("model"),
                  py::arg_v("base", PidGains::simulated_rig(), "PidGains.simulated_rig()"),
                  "`base` with the kp, ki, kd and lead tuned for `model` (identify --tune-pid), "
                  "if it has them.");

  // ---------------------------------------------------------------- plant model
  def_fields(py::class_<PlantModel>(m, "PlantModel",
                                    "Grey-box prediction model of the rig (dead time, lags, static "
                                    "map) used by the PID feedforward and the MPC."))
      .def(py::init<>())
      .def("regulator_step_kpa", &PlantModel::regulator_step_kpa, py::arg("pressure_kpa"),
           py::arg("command_kpa"), py::arg("h_s"),
           "The model regulator's pressure after h_s [s] at a constant (delayed) command.")
      .def_static("nominal", &PlantModel::nominal)
      .def_static("simulated_rig", &PlantModel::simulated_rig)
      .def("validate", &PlantModel::validate)
      .def(
          "static_length_mm",
          [](const PlantModel& pm, const py::object& p, double load_n) {
            return vectorised(p, [&](double v) { return pm.static_length_mm(v, load_n); });
          },
          py::arg("pressure_kpa"), py::arg("load_n"),
          "Steady-state length [mm] at a pressure or array of pressures [kPa].")
      .def(
          "static_slope_mm_per_kpa",
          [](const PlantModel& pm, const py::object& p, double load_n) {
            return vectorised(p, [&](double v) { return pm.static_slope_mm_per_kpa(v, load_n); });
          },
          py::arg("pressure_kpa"), py::arg("load_n"))
      .def(
          "inverse_static_kpa",
          [](const PlantModel& pm, const py::object& l, double load_n, double lo, double hi) {
            return vectorised(l,
                              [&](double v) { return pm.inverse_static_kpa(v, load_n, lo, hi); });
          },
          py::arg("length_mm"), py::arg("load_n"), py::arg("min_kpa") = 0.0,
          py::arg("max_kpa") = 300.0, "Pressure [kPa] whose steady-state length is length_mm.")
      .def("to_json", [](const PlantModel& pm) { return to_json(pm); })
      .def(
          "save", [](const PlantModel& pm, const std::string& path) { save_plant_model(pm, path); },
          py::arg("path"), "Writes the plant file atomically (IoError).");
  m.def("load_plant_model", &load_plant_model, py::arg("path"),
        "Reads a plant file (ModelError naming file and field).");
  m.def("parse_plant_model", &parse_plant_model, py::arg("text"), py::arg("name") = "<string>");

  def_fields(py::class_<IdentifySettings>(m, "IdentifySettings"))
      .def(py::init([](double max_dead_time_s, int basis_size, double ridge) {
             IdentifySettings s;
             s.max_dead_time_s = max_dead_time_s;
             s.basis_size = basis_size;
             s.ridge = ridge;
             return s;
           }),
           py::arg("max_dead_time_s") = 1.0, py::arg("basis_size") = 9, py::arg("ridge") = 1e-6)
      .def("validate", &IdentifySettings::validate);
  m.def(
      "identify_plant",
      [](const Dataset& data, const std::string& name, const IdentifySettings& settings) {
        py::gil_scoped_release release;
        return identify_plant(data, name, settings);
      },
      py::arg("data"), py::arg("name") = "<data>",
      py::arg_v("settings", IdentifySettings{}, "IdentifySettings()"),
      "Fits a PlantModel to rig data (command_kpa, pressure_kpa, length_mm, load_n); GIL "
      "released.");

  def_fields(
      py::class_<PidTuningSettings>(m, "PidTuningSettings", "How tune_pid() scores and searches."))
      .def(py::init<>())
      .def("validate", &PidTuningSettings::validate);
  py::class_<PidTuning>(m, "PidTuning", "What tune_pid() found.")
      .def_readonly("gains", &PidTuning::gains)
      .def_readonly("score_mm", &PidTuning::score_mm)
      .def_readonly("start_score_mm", &PidTuning::start_score_mm)
      .def_readonly("runs", &PidTuning::runs);
  m.def(
      "tune_pid",
      [](const PlantModel& model, const PidGains& start, const PidTuningSettings& settings) {
        py::gil_scoped_release release;
        return tune_pid(model, start, settings);
      },
      py::arg("model"), py::arg_v("start", PidGains::simulated_rig(), "PidGains.simulated_rig()"),
      py::arg_v("settings", PidTuningSettings{}, "PidTuningSettings()"),
      "Tunes kp, ki, kd and the feedforward lead of `start` for a plant model by closed loops "
      "around it and three variants (as `pamctl identify`); GIL released. Returns a PidTuning.");

  py::class_<ModelPlant, Plant, std::shared_ptr<ModelPlant>>(
      m, "ModelPlant", "A Plant that simulates a PlantModel (for MPC-vs-model checks).")
      .def(py::init<PlantModel, double, double>(), py::arg("model"),
           py::arg("length_noise_mm") = 0.0, py::arg("pressure_noise_kpa") = 0.0);

  // ---------------------------------------------------------------- controllers
  py::class_<PidController, Controller, std::shared_ptr<PidController>>(
      m, "PidController",
      "PID on the length error with anti-windup, optional feedforward from a PlantModel.")
      .def(py::init([](const PidGains& gains, std::optional<PlantModel> model) {
             // The C++ message names the C++ types; say what to pass from Python.
             if ((gains.feedforward || gains.gain_schedule) && !model)
               throw ConfigError(
                   gains.feedforward ? "PidGains.feedforward" : "PidGains.gain_schedule",
                   "the feedforward and the gain schedule (both on in "
                   "PidGains.simulated_rig()) need a plant model: pass "
                   "model=pamctl.PlantModel.simulated_rig() (the simulator's), "
                   "identify_plant(data) or load_plant_model(path), or set "
                   "gains.feedforward = gains.gain_schedule = False");
             return std::make_shared<PidController>(gains, std::move(model));
           }),
           py::arg_v("gains", PidGains::simulated_rig(), "PidGains.simulated_rig()"),
           py::arg("model") = py::none(),
           "gains.feedforward and gains.gain_schedule (on in the preset) need a model (ConfigError "
           "otherwise).")
      .def_property("gains", &PidController::gains, &PidController::set_gains)
      .def("integral_kpa", &PidController::integral_kpa)
      .def("feedforward_kpa", &PidController::feedforward_kpa)
      .def("schedule_factor", &PidController::schedule_factor);

  // ---------------------------------------------------------------- references
  def_fields(
      py::class_<ReferenceSettings>(m, "ReferenceSettings", "Shape of the built-in references."))
      .def(py::init([](double min_mm, double max_mm, double frequency_hz, double hold_s,
                       std::uint64_t seed, double step_slope_mm_per_s) {
             ReferenceSettings s;
             s.min_mm = min_mm;
             s.max_mm = max_mm;
             s.frequency_hz = frequency_hz;
             s.hold_s = hold_s;
             s.seed = seed;
             s.step_slope_mm_per_s = step_slope_mm_per_s;
             return s;
           }),
           py::arg("min_mm") = 85.0, py::arg("max_mm") = 99.0, py::arg("frequency_hz") = 0.05,
           py::arg("hold_s") = 6.0, py::arg("seed") = 1,
           py::arg("step_slope_mm_per_s") = ReferenceSettings{}.step_slope_mm_per_s)
      .def("validate", &ReferenceSettings::validate);

  py::class_<ReferenceSource, PyReference, std::shared_ptr<ReferenceSource>>(
      m, "ReferenceSource",
      "A wanted length over time. Subclass it in Python (call super().__init__()) and "
      "implement at(time_s) [mm]; jumps_between(t0_s, t1_s) (default False) and kind() are "
      "optional.")
      .def(py::init<>())
      .def("at", &ReferenceSource::at, py::arg("time_s"), "Wanted length [mm] at time_s [s].")
      .def(
          "__call__",
          [](const ReferenceSource& r, const py::object& t) {
            return vectorised(t, [&](double v) { return r.at(v); });
          },
          py::arg("time_s"), "Wanted length [mm] at a time or array of times [s].")
      .def("jumps_between", &ReferenceSource::jumps_between, py::arg("t0_s"), py::arg("t1_s"))
      .def("kind", [](const ReferenceSource& r) { return std::string(r.kind()); })
      .def(
          "preview",
          [](const ReferenceSource& r, double t0_s, double dt_s, std::size_t n) {
            std::vector<double> out(n);
            r.preview(t0_s, dt_s, n, out.data());
            return to_numpy(std::move(out));
          },
          py::arg("t0_s"), py::arg("dt_s"), py::arg("n"),
          "The reference at t0_s + k dt_s, k = 0..n-1 [mm].");
  py::class_<StepReference, ReferenceSource, std::shared_ptr<StepReference>>(m, "StepReference")
      .def(py::init<const ReferenceSettings&>(),
           py::arg_v("settings", ReferenceSettings{}, "ReferenceSettings()"));
  py::class_<TriangleReference, ReferenceSource, std::shared_ptr<TriangleReference>>(
      m, "TriangleReference")
      .def(py::init<const ReferenceSettings&>(),
           py::arg_v("settings", ReferenceSettings{}, "ReferenceSettings()"));
  py::class_<SineReference, ReferenceSource, std::shared_ptr<SineReference>>(m, "SineReference")
      .def(py::init<const ReferenceSettings&>(),
           py::arg_v("settings", ReferenceSettings{}, "ReferenceSettings()"));
  py::class_<RandomReference, ReferenceSource, std::shared_ptr<RandomReference>>(m,
                                                                                 "RandomReference")
      .def(py::init<const ReferenceSettings&, bool>(),
           py::arg_v("settings", ReferenceSettings{}, "ReferenceSettings()"),
           py::arg("smooth") = false);
  py::class_<CsvReference, ReferenceSource, std::shared_ptr<CsvReference>>(m, "CsvReference")
      .def(py::init<const std::string&, double>(), py::arg("path"),
           py::arg("step_slope_mm_per_s") = ReferenceSettings{}.step_slope_mm_per_s)
      .def(py::init<std::vector<std::pair<double, double>>, const std::string&, double>(),
           py::arg("points"), py::arg("name") = "<points>",
           py::arg("step_slope_mm_per_s") = ReferenceSettings{}.step_slope_mm_per_s,
           "Rows changing faster than step_slope_mm_per_s [mm/s] (or jumping) make a step "
           "for the step metrics.")
      .def_property_readonly("points", &CsvReference::points)
      .def_property_readonly("step_times_s", &CsvReference::step_times_s);
  m.def(
      "make_reference",
      [](const std::string& spec, const ReferenceSettings& settings) {
        return std::shared_ptr<ReferenceSource>(make_reference(spec, settings));
      },
      py::arg("spec"), py::arg_v("settings", ReferenceSettings{}, "ReferenceSettings()"),
      "A reference from its command-line spec (as `pamctl track --reference`).");

  // ---------------------------------------------------------------- the loop
  def_fields(
      py::class_<SafetySettings>(m, "SafetySettings", "Command limits, rate limit and hold time."))
      .def(py::init<>())
      .def("validate", &SafetySettings::validate);

  def_fields(
      py::class_<ClosedLoopSettings>(m, "ClosedLoopSettings", "Settings of a closed-loop run."))
      .def(py::init([](double rate_hz, double duration_s, double preroll_s) {
             ClosedLoopSettings s;
             s.rate_hz = rate_hz;
             s.duration_s = duration_s;
             s.preroll_s = preroll_s;
             return s;
           }),
           py::arg("rate_hz") = 10.0, py::arg("duration_s") = 60.0, py::arg("preroll_s") = 5.0)
      .def("validate", &ClosedLoopSettings::validate);

  py::class_<TickRecord>(m, "TickRecord", "One logged tick of the loop.")
      .def_readonly("time_s", &TickRecord::time_s)
      .def_readonly("reference_mm", &TickRecord::reference_mm)
      .def_readonly("length_mm", &TickRecord::length_mm)
      .def_readonly("length_est_mm", &TickRecord::length_est_mm)
      .def_readonly("command_kpa", &TickRecord::command_kpa)
      .def_readonly("applied_kpa", &TickRecord::applied_kpa)
      .def_readonly("pressure_kpa", &TickRecord::pressure_kpa)
      .def_readonly("fiber", &TickRecord::fiber)
      .def_readonly("load_n", &TickRecord::load_n)
      .def_readonly("solve_ms", &TickRecord::solve_ms)
      .def_readonly("status", &TickRecord::status)
      .def_readonly("estimate_status", &TickRecord::estimate_status)
      .def_readonly("saturated", &TickRecord::saturated)
      .def_readonly("seq", &TickRecord::seq)
      .def_readonly("run", &TickRecord::run);

  py::class_<LoopSummary>(m, "LoopSummary", "Summary metrics of a run (see to_dict()).")
      .def_readonly("ticks", &LoopSummary::ticks)
      .def_readonly("tracking_rmse_mm", &LoopSummary::tracking_rmse_mm)
      .def_readonly("estimation_rmse_mm", &LoopSummary::estimation_rmse_mm)
      .def_readonly("max_error_mm", &LoopSummary::max_error_mm)
      .def_readonly("saturation_s", &LoopSummary::saturation_s)
      .def_readonly("solve_ms_median", &LoopSummary::solve_ms_median)
      .def_readonly("solve_ms_p99", &LoopSummary::solve_ms_p99)
      .def_readonly("solve_ms_max", &LoopSummary::solve_ms_max)
      .def_readonly("fallback_ticks", &LoopSummary::fallback_ticks)
      .def_readonly("safety_ticks", &LoopSummary::safety_ticks)
      .def_readonly("max_overshoot_mm", &LoopSummary::max_overshoot_mm)
      .def_readonly("max_settling_s", &LoopSummary::max_settling_s)
      .def_readonly("max_estimate_overshoot_mm", &LoopSummary::max_estimate_overshoot_mm)
      .def_readonly("max_estimate_settling_s", &LoopSummary::max_estimate_settling_s)
      .def_property_readonly(
          "steps",
          [](const LoopSummary& s) -> py::object {
            // a new object: an accessor into the temporary dict would dangle
            return summary_dict(s)["steps"];
          },
          "One dict per reference jump: time_s, from_mm, to_mm, overshoot_mm, settling_s, "
          "estimate_overshoot_mm, estimate_settling_s.")
      .def("to_dict", &summary_dict)
      .def("__repr__", [](const LoopSummary& s) {
        return "LoopSummary(" + std::string(py::str(summary_dict(s))) + ")";
      });

  py::class_<ClosedLoop>(m, "ClosedLoop",
                         "Plant -> Estimator -> Controller -> Plant at a fixed rate with the "
                         "safety policy. Any of plant, estimator, controller and reference may "
                         "be a Python subclass; the loop keeps them alive.")
      .def(py::init<Plant&, Estimator&, Controller&, const ReferenceSource&,
                    const ClosedLoopSettings&>(),
           py::arg("plant"), py::arg("estimator"), py::arg("controller"), py::arg("reference"),
           py::arg_v("settings", ClosedLoopSettings{}, "ClosedLoopSettings()"),
           py::keep_alive<1, 2>(), py::keep_alive<1, 3>(), py::keep_alive<1, 4>(),
           py::keep_alive<1, 5>())
      .def(
          "reset",
          [](ClosedLoop& loop, std::uint64_t seed, const py::object& load) {
            const LoadProfile profile = to_load(load);
            PendingError::clear();
            {
              py::gil_scoped_release release;
              loop.reset(seed, profile);
            }
            PendingError::rethrow_if_any();
          },
          py::arg("seed"), py::arg("load"),
          "Resets everything, applies `load` (N, LoadProfile or (time_s, load_n) points), runs "
          "the pre-roll.")
      .def(
          "tick",
          [](ClosedLoop& loop) {
            PendingError::clear();
            TickRecord r;
            {
              py::gil_scoped_release release;
              r = loop.tick();
            }
            PendingError::rethrow_if_any();
            return r;
          },
          "One tick; returns its record.")
      .def(
          "run",
          [](ClosedLoop& loop, std::uint64_t seed, const py::object& load) {
            const LoadProfile profile = to_load(load);
            PendingError::clear();
            LoopSummary s;
            {
              py::gil_scoped_release release;
              s = loop.run(seed, profile);
            }
            PendingError::rethrow_if_any();
            return s;
          },
          py::arg("seed") = 1, py::arg("load") = 1.2,
          "reset(seed, load), then ticks for duration_s in C++ with the GIL released; returns "
          "the summary. An exception raised by a Python part is re-raised here.")
      .def("summary", &ClosedLoop::summary)
      .def("log", &ClosedLoop::log_dataset,
           "The log as a Dataset (time_s, reference_mm, length_mm, length_est_mm, command_kpa, "
           "pressure_kpa, fiber, load_n, solve_ms, status, estimate_status; command_kpa is the "
           "command each row's sample was reached under, metadata command_timing=ending, "
           "docs/rig-log.md), ready for write_rig_log().")
      .def_property_readonly("settings", &ClosedLoop::settings)
      .def_property_readonly("dt_s", &ClosedLoop::dt_s);
}

}  // namespace pamctl::python
