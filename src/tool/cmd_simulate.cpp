// `pamctl simulate`: simulate one of the paper's data sets on the rig simulator and write it
// as a rig log.
#include <cstdint>
#include <memory>
#include <string>

#include <pamctl/rig_log.hpp>
#include <pamctl/sim/protocols.hpp>

#include "tool.hpp"

namespace pamctl::tool {
namespace {

struct SimulateArgs {
  std::string protocol;
  std::uint64_t seed = 1;
  double rate_hz = 10.0;
  std::string out;
};

void run_simulate(const SimulateArgs& args) {
  if (args.protocol != "train" && args.protocol != "test" && args.protocol != "manual")
    refuse_name("--protocol", args.protocol, {"train", "test", "manual"});
  check_outputs({{"--out", args.out}}, {});  // before any work: a bad --out wastes none
  const ProtocolSet set = protocol_set_from_string(args.protocol);
  SimulateOptions options;
  options.seed = args.seed;
  options.rate_hz = args.rate_hz;
  validate_options([&options] { options.validate(); }, {{"SimulateOptions.rate_hz", "--rate-hz"}});
  const std::size_t runs = protocol_runs(set).size();
  Progress progress("simulate " + args.protocol, runs);
  progress.update(0);
  Dataset data = simulate_set(
      set, options, [&progress](std::size_t done, std::size_t) { progress.update(done); });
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
                  "1.4/1.9/2.4 N) or manual (hand-turned regulator, 2 min at 1.5 N)")
      ->required();
  cmd->add_option("--seed", args->seed, "Seed of noise and random patterns (deterministic)")
      ->capture_default_str()
      ->check(whole_number());
  cmd->add_option("--rate-hz", args->rate_hz, "Output sample rate [Hz], (0, 1000]")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Output rig-log CSV file ('-': standard output)")->required();
  cmd->callback([args] { run_simulate(*args); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("simulate", pamctl::tool::setup_simulate)
