#pragma once
// The controllers the shared suite runs over. Adding a controller = adding a line here.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <pamctl/controllers/controller.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>

namespace pamctl {

struct ControllerFactory {
  std::string name;
  std::function<std::unique_ptr<Controller>()> make;
  double bumpless_tolerance_kpa = 1e-6;  ///< how close the first command is to reset's value
};

inline std::vector<ControllerFactory> all_controller_factories() {
  std::vector<ControllerFactory> f;
  f.push_back({"pid_simulated_rig", [] {
                 return std::make_unique<PidController>(PidGains::simulated_rig(),
                                                        PlantModel::simulated_rig());
               }});
  f.push_back({"pid_plain", [] {
                 PidGains g;
                 g.feedforward = false;
                 return std::make_unique<PidController>(g);
               }});
  f.push_back({"mpc_simulated_rig",
               [] {
                 MpcSettings s = MpcSettings::simulated_rig();
                 s.deadline_ms = 10000.0;  // deterministic on a loaded machine
                 return std::make_unique<MpcController>(PlantModel::simulated_rig(), s);
               },
               1e-3});
  return f;
}

}  // namespace pamctl
