// pamctl.RigNode: any Plant (a Python subclass: a lab's own driver) served as a rig node on the
// rig's DDS topics, so that `pamctl node control` or `pamctl track --rig dds:NAME` closes the
// loop on it. Built when pamctl has its Fast DDS transport.
#include "common.hpp"

#ifdef PAMCTL_HAVE_FASTDDS
#include <pamctl/plant.hpp>
#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/nodes.hpp>
#include <pamctl/transport/transport.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>
#endif

namespace pamctl::python {

#ifdef PAMCTL_HAVE_FASTDDS
namespace {

namespace pt = transport;

// The participant and the plant it serves; each run() is one run of a RigNode on them.
class PyRigNode {
 public:
  PyRigNode(std::shared_ptr<Plant> plant, const std::string& rig, double rate_hz, int domain,
            const std::string& profile, bool ros2)
      : plant_(std::move(plant)) {
    if (!plant_) throw py::type_error("RigNode: plant must be a pamctl.Plant, not None");
    pt::TransportOptions t;
    t.rig = rig;
    t.rate_hz = rate_hz;
    t.naming = ros2 ? pt::Naming::kRos2 : pt::Naming::kNative;
    t.validate();
    pt::FastDdsOptions d;
    d.domain_id = domain;
    d.profile = pt::parse_dds_profile(profile, "transport");
    d.participant_name = "pamctl_rig_" + rig;
    bus_ = pt::make_fastdds_transport(t, d);
  }
  ~PyRigNode() { bus_.reset(); }  // the participant goes before the plant

  // Runs the node until `duration_s` passes (0: until Ctrl-C) in a C++ thread with the GIL
  // released; a Python plant takes the GIL per step. Ctrl-C (or any signal Python turns into
  // an exception) stops the node cleanly, vented, and is re-raised; so is an exception raised
  // by the plant's step(), after the node stopped.
  py::dict run(double duration_s, bool verbose) {
    if (!(duration_s >= 0.0) || !std::isfinite(duration_s))
      throw ConfigError("duration_s",
                        "expected a finite time >= 0 s, got " + std::to_string(duration_s));
    PendingError::clear();
    std::atomic<bool> stop{false};
    std::atomic<bool> done{false};
    pt::RigStats stats;
    pt::NodeState state = pt::NodeState::kUnknown;
    bool interrupted = false;
    {
      py::gil_scoped_release release;
      std::thread worker([&] {
        pt::RigNode node(*bus_, *plant_);
        node.run(stop, verbose ? stdout : nullptr, duration_s);
        stats = node.stats();
        state = node.state();
        done = true;
      });
      while (!done.load()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          interrupted = true;
          stop = true;
          break;
        }
        if (PendingError::any()) stop = true;  // the plant failed: stop, then re-raise
      }
      worker.join();
    }
    if (interrupted) throw py::error_already_set();
    PendingError::rethrow_if_any();
    py::dict d;
    d["state"] = pt::to_string(state);
    d["ticks"] = stats.ticks;
    d["commands"] = stats.commands;
    d["vent_events"] = stats.vent_events;
    d["fault_events"] = stats.fault_events;
    d["overruns"] = stats.overruns;
    d["publish_failures"] = stats.publish_failures;
    d["incompatible_publishers"] = stats.incompatible_publishers;
    d["latency_count"] = stats.latency_count;
    d["latency_p50_us"] = stats.latency_p50_us;
    d["latency_p99_us"] = stats.latency_p99_us;
    d["latency_max_us"] = stats.latency_max_us;
    return d;
  }

  const pt::TransportOptions& options() const { return bus_->options(); }

 private:
  std::shared_ptr<Plant> plant_;
  std::unique_ptr<pt::Transport> bus_;
};

}  // namespace
#endif

void bind_transport(py::module_& m) {
#ifdef PAMCTL_HAVE_FASTDDS
  py::class_<PyRigNode>(
      m, "RigNode",
      "A Plant served as a rig node on Fast DDS, as `pamctl node rig` serves the simulator or "
      "a sensor board: every period it applies the newest PressureCommand, steps the plant "
      "one period and publishes the SensorSample; with no command for the deadline it vents "
      "(0 kPa). Any pamctl.Plant works, e.g. a Python subclass wrapping a lab's own driver. "
      "Options as those of `pamctl node rig` (--rig, --rate-hz, --domain, --transport "
      "default|loopback, --ros2).")
      .def(py::init<std::shared_ptr<Plant>, const std::string&, double, int, const std::string&,
                    bool>(),
           py::arg("plant"), py::arg("rig") = "rig1", py::arg("rate_hz") = 10.0,
           py::arg("domain") = 0, py::arg("transport") = "default", py::arg("ros2") = false,
           py::keep_alive<1, 2>())
      .def("run", &PyRigNode::run, py::arg("duration_s") = 0.0, py::arg("verbose") = true,
           "Serves the plant for `duration_s` seconds (0: until Ctrl-C), printing each state "
           "change when `verbose`; vents and stops cleanly at the end or on Ctrl-C (re-raised "
           "as KeyboardInterrupt). Re-raises an exception raised by the plant's step(). "
           "Returns the run's counters and final state as a dict.")
      .def_property_readonly(
          "rig", [](const PyRigNode& n) { return n.options().rig; }, "The rig name.")
      .def_property_readonly(
          "rate_hz", [](const PyRigNode& n) { return n.options().rate_hz; },
          "Sample and command rate [Hz].");
#else
  (void)m;
#endif
}

}  // namespace pamctl::python
