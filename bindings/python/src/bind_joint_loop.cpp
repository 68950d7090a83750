// The antagonistic joint's controller and closed loop: JointPidGains, JointPidController,
// JointLoopSettings, JointLoopSummary and JointLoop (run() with the GIL released).
#include <pamctl/controllers/joint_controller.hpp>
#include <pamctl/loop/joint_loop.hpp>
#include <pamctl/sim/joint.hpp>

#include <memory>
#include <string>

#include "common.hpp"

namespace pamctl::python {

void bind_joint_loop(py::module_& m) {
  def_fields(py::class_<JointPidGains>(m, "JointPidGains",
                                       "Gains and limits of the joint PID baseline (units in the "
                                       "names); simulated_joint() is the preset."))
      .def(py::init<>())
      .def("validate", &JointPidGains::validate)
      .def_static("simulated_joint", &JointPidGains::simulated_joint);

  py::class_<JointPidController, std::shared_ptr<JointPidController>>(
      m, "JointPidController",
      "The joint PID baseline: a PID on the angle error gives the pressure difference, split "
      "around the wanted co-contraction (docs/controllers.md).")
      .def(py::init<const JointPidGains&>(),
           py::arg_v("gains", JointPidGains::simulated_joint(), "JointPidGains.simulated_joint()"))
      .def(
          "update",
          [](JointPidController& c, double reference_deg, double angle_deg, double mean_kpa,
             double dt_s) {
            JointControlInput in;
            in.reference_deg = reference_deg;
            in.angle_est_deg = angle_deg;
            in.mean_pressure_kpa = mean_kpa;
            in.dt_s = dt_s;
            const JointControlOutput o = c.update(in);
            return py::make_tuple(o.command_kpa[0], o.command_kpa[1], o.status);
          },
          py::arg("reference_deg"), py::arg("angle_deg"), py::arg("mean_pressure_kpa") = 150.0,
          py::arg("dt_s") = 0.01, "One tick: (flexor_kpa, extensor_kpa, status).")
      .def(
          "reset",
          [](JointPidController& c, double flexor_kpa, double extensor_kpa) {
            c.reset({flexor_kpa, extensor_kpa});
          },
          py::arg("flexor_kpa") = std::nan(""), py::arg("extensor_kpa") = std::nan(""),
          "Forgets history; NaN: a cold start.")
      .def_property_readonly("gains", &JointPidController::gains)
      .def_property_readonly("kind",
                             [](const JointPidController& c) { return std::string(c.kind()); });

  def_fields(py::class_<JointLoopSettings>(m, "JointLoopSettings",
                                           "The joint loop's rate, length, angle reference and "
                                           "co-contraction."))
      .def(py::init<>())
      .def("validate", &JointLoopSettings::validate);

  py::class_<JointLoopSummary>(m, "JointLoopSummary", "How a joint run went (after the preroll).")
      .def_readonly("ticks", &JointLoopSummary::ticks)
      .def_readonly("angle_rmse_deg", &JointLoopSummary::angle_rmse_deg)
      .def_readonly("estimate_rmse_deg", &JointLoopSummary::estimate_rmse_deg)
      .def_readonly("co_contraction_max_error", &JointLoopSummary::co_contraction_max_error)
      .def_readonly("co_contraction_rms_error", &JointLoopSummary::co_contraction_rms_error)
      .def_readonly("held_ticks", &JointLoopSummary::held_ticks)
      .def_readonly("saturated_ticks", &JointLoopSummary::saturated_ticks)
      .def_readonly("stopped", &JointLoopSummary::stopped);

  py::class_<JointLoop>(m, "JointLoop",
                        "The closed loop of an antagonistic joint: JointLoop(joint, estimator, "
                        "controller, settings); estimator None: the encoder's angle.")
      .def(py::init([](JointSimulator& joint, const std::shared_ptr<Estimator>& estimator,
                       JointPidController& controller, const JointLoopSettings& settings) {
             return std::make_unique<JointLoop>(joint, estimator.get(), controller, settings);
           }),
           py::arg("joint"), py::arg("estimator"), py::arg("controller"),
           py::arg_v("settings", JointLoopSettings{}, "JointLoopSettings()"),
           // The loop holds references: the joint, estimator and controller live as long.
           py::keep_alive<1, 2>(), py::keep_alive<1, 3>(), py::keep_alive<1, 4>())
      .def(
          "run",
          [](JointLoop& loop, std::uint64_t seed, double payload_n) {
            py::gil_scoped_release release;
            return loop.run(seed, payload_n);
          },
          py::arg("seed") = 1, py::arg("payload_n") = 1.0,
          "Runs preroll + duration; the summary (GIL released).")
      .def("log", &JointLoop::log,
           "The last run's log as a Dataset (reference_deg, angle_deg, angle_est_deg, both "
           "muscles' columns, status).");
}

}  // namespace pamctl::python
