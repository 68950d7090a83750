// The Ipopt MPC controller and its settings. Its update() runs inside the C++ loop
// (ClosedLoop.run releases the GIL); Ipopt stays behind the library's pimpl.
#include <pamctl/controllers/mpc.hpp>

#include "common.hpp"

namespace pamctl::python {

void bind_mpc(py::module_& m) {
  def_fields(
      py::class_<MpcSettings>(m, "MpcSettings",
                              "MPC horizon, weights, bounds and Ipopt budget (units in the names); "
                              "simulated_rig() is the preset tuned on the simulator."))
      .def(py::init<>())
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
