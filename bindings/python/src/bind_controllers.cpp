// Controllers: the Controller interface (subclassable in Python), its input and output.
#include <pamctl/controllers/controller.hpp>

#include "common.hpp"

namespace pamctl::python {
namespace {

/// Trampoline for Python controllers. update() is noexcept in C++: a Python exception there
/// vents the muscle (command 0 kPa, VENTED) and is re-raised by the caller of the loop.
class PyController : public Controller {
 public:
  ControlOutput update(const ControlInput& in) noexcept override {
    return call_noexcept_override<ControlOutput>(static_cast<const Controller*>(this), "Controller",
                                                 "update", ControlOutput{0.0, Status::kVented, 0.0},
                                                 in);
  }
  void reset(double initial_command_kpa) noexcept override {
    call_noexcept_override_void(static_cast<const Controller*>(this), "reset", initial_command_kpa);
  }
  std::string_view kind() const noexcept override {
    kind_ = call_noexcept_override<std::string>(static_cast<const Controller*>(this), nullptr,
                                                "kind", std::string("python"));
    return kind_;
  }

 private:
  mutable std::string kind_;
};

}  // namespace

void bind_controllers(py::module_& m) {
  def_fields(py::class_<ControlInput>(m, "ControlInput", "What a controller sees at one tick."))
      .def(py::init([](double time_s, double dt_s, double reference_mm, double length_est_mm,
                       double pressure_kpa, double load_n, Status estimate_status) {
             return ControlInput{time_s,       dt_s,   reference_mm,   length_est_mm,
                                 pressure_kpa, load_n, estimate_status};
           }),
           py::arg("time_s") = 0.0, py::arg("dt_s") = 0.1, py::arg("reference_mm") = 100.0,
           py::arg("length_est_mm") = 100.0, py::arg("pressure_kpa") = 0.0, py::arg("load_n") = 0.0,
           py::arg("estimate_status") = Status::kOk)
      .def_property_readonly(
          "preview_mm",
          [](const ControlInput& in) {
            std::vector<double> v;
            if (in.preview_mm != nullptr) v.assign(in.preview_mm, in.preview_mm + in.preview_size);
            return to_numpy(std::move(v));
          },
          "Reference preview [mm] (a copy): entry k is the wanted length at time_s + (k + 1) "
          "dt_s. Empty when the loop gives none.");

  def_fields(
      py::class_<ControlOutput>(m, "ControlOutput", "What a controller commands at one tick."))
      .def(py::init([](double command_kpa, Status status, double solve_ms) {
             return ControlOutput{command_kpa, status, solve_ms};
           }),
           py::arg("command_kpa") = 0.0, py::arg("status") = Status::kOk, py::arg("solve_ms") = 0.0)
      .def("__repr__", [](const ControlOutput& o) {
        return "ControlOutput(command_kpa=" + std::to_string(o.command_kpa) +
               ", status=" + to_string(o.status) + ", solve_ms=" + std::to_string(o.solve_ms) + ")";
      });

  py::class_<Controller, PyController, std::shared_ptr<Controller>>(
      m, "Controller",
      "A length controller. Subclass it in Python (call super().__init__()) and implement "
      "update(ControlInput) -> ControlOutput and reset(initial_command_kpa); kind() defaults "
      "to 'python'. An exception in update() vents the muscle and is re-raised by the loop's "
      "caller.")
      .def(py::init<>())
      .def("update", &Controller::update, py::arg("input"), "One tick.")
      .def("reset", &Controller::reset, py::arg("initial_command_kpa") = 0.0,
           "Forgets history; the next command starts from `initial_command_kpa` [kPa].")
      .def("kind", [](const Controller& c) { return std::string(c.kind()); })
      .def("preview_ticks", &Controller::preview_ticks, py::arg("loop_dt_s"),
           "Reference preview entries the controller reads at this loop period (an MPC: its "
           "whole horizon); ClosedLoop hands over at least this many.");
}

}  // namespace pamctl::python
