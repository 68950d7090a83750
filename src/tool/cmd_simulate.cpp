// `pamctl simulate`: simulate one of the paper's data sets on the rig simulator (one muscle, or
// the antagonistic joint) and write it as a rig log.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <pamctl/rig_log.hpp>
#include <pamctl/sim/joint_protocols.hpp>
#include <pamctl/sim/protocols.hpp>

#include "field_options.hpp"
#include "tool.hpp"

namespace pamctl::tool {
namespace {

struct SimulateArgs {
  std::string protocol;
  std::string rig = "single";
  std::string out;
  SimulateOptions options;  // the options write into it (field_options.hpp)
  FieldOptions opts;
};

void run_simulate(const SimulateArgs& args) {
  const std::vector<std::string> sets = protocol_set_names();
  if (std::find(sets.begin(), sets.end(), args.protocol) == sets.end())
    refuse_name("--protocol", args.protocol, sets);
  const std::vector<std::string> rigs = {"single", "joint"};
  if (std::find(rigs.begin(), rigs.end(), args.rig) == rigs.end())
    refuse_name("--rig", args.rig, rigs);
  check_outputs({{"--out", args.out}}, {});  // before any work: a bad --out wastes none
  const ProtocolSet set = protocol_set_from_string(args.protocol);
  const SimulateOptions& options = args.options;
  args.opts.validate(options);
  const std::size_t runs = protocol_runs(set).size();
  Progress progress("simulate " + args.protocol, runs);
  progress.update(0);
  const SimulateProgress report = [&progress](std::size_t done, std::size_t) {
    progress.update(done);
  };
  Dataset data;
  if (args.rig == "joint") {
    JointSimulateOptions joint;
    joint.seed = options.seed;
    joint.rate_hz = options.rate_hz;
    joint.rest_s = options.rest_s;
    joint.validate();
    data = simulate_joint_set(set, joint, report);
  } else {
    data = simulate_set(set, options, report);
  }
  progress.finish(std::to_string(data.rows()) + " rows");
  set_provenance_metadata(data.metadata, provenance());
  write_rig_log(args.out, data);
}

void setup_simulate(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Simulate a data set of the paper on the rig simulator; write a rig log");
  cmd->add_option("--protocol", args->protocol,
                  "Data set: train (3 patterns x 1.2/1.7/2.1/2.6 N), test (3 patterns x "
                  "1.4/1.9/2.4 N), manual (hand-turned regulator, 2 min at 1.5 N) or "
                  "train-rich (train, then dwell and glide x its loads: the holds, small moves "
                  "and reversals of a closed loop; docs/simulator.md)")
      ->required();
  cmd->add_option("--rig", args->rig,
                  "single (the paper's rig: one muscle under a weight) or joint (an antagonistic "
                  "pair on a pulley, the loads being payloads; columns per muscle, angle_deg; "
                  "docs/simulator.md)")
      ->capture_default_str();
  args->opts.add(cmd, "--seed", args->options, &SimulateOptions::seed, "deterministic")
      ->check(whole_number());
  args->opts.add(cmd, "--rate-hz", args->options, &SimulateOptions::rate_hz);
  cmd->add_option("--out", args->out, "Output rig-log CSV file ('-': standard output)")->required();
  cmd->callback([args] { run_simulate(*args); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("simulate", pamctl::tool::setup_simulate)
