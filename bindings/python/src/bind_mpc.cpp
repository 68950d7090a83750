// The Ipopt MPC controller and its settings. Its update() runs inside the C++ loop
// (ClosedLoop.run releases the GIL); Ipopt stays behind the library's pimpl.
#include <pamctl/controllers/mpc.hpp>

#include "common.hpp"

namespace pamctl::python {

void bind_mpc(py::module_& m) {
  py::class_<MpcSettings>(m, "MpcSettings",
                          "MPC horizon, weights, bounds and Ipopt budget (units in the names); "
                          "simulated_rig() is the preset tuned on the simulator.")
      .def(py::init<>())
      .def_readwrite("horizon", &MpcSettings::horizon)
      .def_readwrite("dt_s", &MpcSettings::dt_s)
      .def_readwrite("weight_tracking", &MpcSettings::weight_tracking)
      .def_readwrite("weight_du", &MpcSettings::weight_du)
      .def_readwrite("weight_u", &MpcSettings::weight_u)
      .def_readwrite("weight_slack_l1", &MpcSettings::weight_slack_l1)
      .def_readwrite("weight_slack_l2", &MpcSettings::weight_slack_l2)
      .def_readwrite("min_kpa", &MpcSettings::min_kpa)
      .def_readwrite("max_kpa", &MpcSettings::max_kpa)
      .def_readwrite("rate_kpa_per_s", &MpcSettings::rate_kpa_per_s)
      .def_readwrite("length_min_mm", &MpcSettings::length_min_mm)
      .def_readwrite("length_max_mm", &MpcSettings::length_max_mm)
      .def_readwrite("disturbance_gain", &MpcSettings::disturbance_gain)
      .def_readwrite("nominal_load_n", &MpcSettings::nominal_load_n)
      .def_readwrite("deadline_ms", &MpcSettings::deadline_ms)
      .def_readwrite("max_iter", &MpcSettings::max_iter)
      .def_readwrite("tol", &MpcSettings::tol)
      .def_readwrite("warm_mu_init", &MpcSettings::warm_mu_init)
      .def_readwrite("reference_rate_mm_per_s", &MpcSettings::reference_rate_mm_per_s)
      .def("validate", &MpcSettings::validate)
      .def_static("simulated_rig", &MpcSettings::simulated_rig);

  py::class_<MpcSolveInfo>(m, "MpcSolveInfo", "What the last Ipopt solve did.")
      .def_readonly("iterations", &MpcSolveInfo::iterations)
      .def_readonly("ipopt_status", &MpcSolveInfo::ipopt_status)
      .def_readonly("solve_ms", &MpcSolveInfo::solve_ms)
      .def_readonly("objective", &MpcSolveInfo::objective)
      .def_readonly("warm", &MpcSolveInfo::warm)
      .def_readonly("disturbance_mm", &MpcSolveInfo::disturbance_mm);

  py::class_<MpcController, Controller, std::shared_ptr<MpcController>>(
      m, "MpcController", "Model predictive control on the length estimate (Ipopt).")
      .def(py::init<const PlantModel&, const MpcSettings&>(), py::arg("model"),
           py::arg_v("settings", MpcSettings::simulated_rig(), "MpcSettings.simulated_rig()"))
      .def_property_readonly("settings", &MpcController::settings)
      .def(
          "plan_kpa",
          [](const MpcController& c) { return to_numpy(std::vector<double>(c.plan_kpa())); },
          "The planned commands of the last solve [kPa].")
      .def(
          "predicted_length_mm",
          [](const MpcController& c) {
            return to_numpy(std::vector<double>(c.predicted_length_mm()));
          },
          "The predicted lengths of the last solve [mm].")
      .def("last_solve", &MpcController::last_solve)
      .def("forget_warm_start", &MpcController::forget_warm_start);
}

}  // namespace pamctl::python
