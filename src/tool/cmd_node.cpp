// `pamctl node rig ...` and `pamctl node control ...`: the rig and control nodes over Fast DDS
// (docs/transport.md); `node echo` and `node list` are in node_inspect.cpp. Without Fast DDS the
// command exists but says it is unavailable (exit 2).

#include <csignal>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/controllers/mpc.hpp>
#include <pamctl/transport/nodes.hpp>

#include "field_options.hpp"
#include "node_options.hpp"
#include "tool.hpp"

#ifdef PAMCTL_HAVE_FASTDDS
#include <algorithm>
#include <atomic>
#include <thread>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <pamctl/board/board_plant.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/sim/simulator.hpp>
#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/nodes.hpp>
#include <pamctl/transport/transport.hpp>
#endif

namespace pamctl::tool {
namespace {

#ifdef PAMCTL_HAVE_FASTDDS
// The plant behind `pamctl node rig`: the simulator, or a sensor board on a serial line.
std::unique_ptr<Plant> make_rig_plant(const CLI::App& cmd, const std::string& driver,
                                      const std::string& rig_config, double rate_hz, double load_n,
                                      std::uint64_t seed) {
  if (driver == "sim") {
    if (!rig_config.empty())
      throw UsageError("--rig-config: only with --driver serial:DEVICE (the simulator has none)");
    auto sim = std::make_unique<RigSimulator>(SimulatorParams::paper(), seed);
    sim->set_load(load_n);
    return sim;
  }
  if (driver.rfind("serial:", 0) != 0)
    throw UsageError("--driver: expected sim or serial:DEVICE[,baud=N], found '" + driver + "'");
  if (cmd.count("--load-n") + cmd.count("--seed") > 0)
    throw UsageError("--load-n, --seed: only with --driver sim (a real rig measures its load)");
  const auto [device, baud] = parse_serial_driver(driver.substr(7));
  board::RigConfig config =
      rig_config.empty() ? board::RigConfig{} : board::load_rig_config(rig_config);
  if (baud != 0) config.baud = baud;
  config.rate_hz = rate_hz;  // the board samples at the node's rate
  auto plant = std::make_unique<board::BoardPlant>(device, config);
  const board::Hello& h = plant->status().hello;
  std::printf(
      "rig: board firmware %u.%u.%u on %s: %u channels at %u Hz, watchdog %u ms, wire protocol "
      "%u\n",
      h.firmware_major, h.firmware_minor, h.firmware_patch, device.c_str(), h.channel_count,
      h.rate_hz, h.watchdog_ms, plant->status().wire_version);
  std::fflush(stdout);
  return plant;
}

// The line's counters at exit, beside the rig node's summary: what the latency does not show.
void print_board_summary(const board::BoardStatus& st) {
  std::printf(
      "rig: board: samples=%llu timeouts=%llu late=%llu resets=%llu frames=%llu "
      "frames_lost=%llu frames_dropped=%llu\n",
      static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(st.timeouts),
      static_cast<unsigned long long>(st.late), static_cast<unsigned long long>(st.resets),
      static_cast<unsigned long long>(st.link.frames),
      static_cast<unsigned long long>(st.link.lost),
      static_cast<unsigned long long>(st.link.dropped()));
  std::fflush(stdout);
}

// The log of each rig: `log` for one rig (or none: ""); for several, `log` with "{rig}"
// replaced by the rig's name, '-' for '/' (so two rigs never share a file).
std::vector<std::string> rig_log_paths(const std::string& log,
                                       const std::vector<std::string>& rigs) {
  if (rigs.size() == 1 || log.empty()) return std::vector<std::string>(rigs.size(), log);
  const std::size_t at = log.find("{rig}");
  if (at == std::string::npos)
    throw UsageError(
        "--log: with several --rig, expected a path holding {rig} (e.g. "
        "log_{rig}.csv: one log per rig), found '" +
        log + "'");
  std::vector<std::string> paths;
  for (std::string name : rigs) {
    std::replace(name.begin(), name.end(), '/', '-');
    paths.push_back(log.substr(0, at) + name + log.substr(at + 5));
  }
  return paths;
}

// Runs every node's run() (a RigNode or a ControlNode), each in a thread of its own so that one
// node's wait never delays another's, until `stop` or `duration_s`; the first in this thread.
template <class Node>
void run_each(const std::vector<std::unique_ptr<Node>>& nodes, const std::atomic<bool>& stop,
              std::FILE* out, double duration_s) {
  std::vector<std::thread> threads;
  for (std::size_t i = 1; i < nodes.size(); ++i)
    threads.emplace_back([&, i] { nodes[i]->run(stop, out, duration_s); });
  nodes.front()->run(stop, out, duration_s);
  for (auto& t : threads) t.join();
}

// An open-loop controller: a fixed pressure whatever the length (rig bring-up, tests of the
// transport). PID and MPC come from the controllers component.
class ConstantController final : public Controller {
 public:
  explicit ConstantController(double command_kpa) : command_kpa_(command_kpa) {}
  ControlOutput update(const ControlInput&) noexcept override {
    ControlOutput out;
    out.command_kpa = command_kpa_;
    return out;
  }
  void reset(double) noexcept override {}
  std::string_view kind() const noexcept override { return "constant"; }

 private:
  double command_kpa_;
};
#endif

void setup_node(CLI::App& app) {
  auto* node = app.add_subcommand(
      "node", "run a rig or control node on Fast DDS topics, or list and echo the topics");
  node->require_subcommand(1);
  add_node_inspection(node);

  static CommonOptions rig_common;
  static std::vector<double> load_n = {1.2};
  static std::vector<std::uint64_t> seed = {1};
  auto* rig = node->add_subcommand(
      "rig",
      "the simulated regulator and sensor board: publishes SensorSample at the rate, "
      "applies PressureCommand, vents when commands stop");
  add_common(rig, rig_common);
  rig->add_option("--load-n", load_n,
                  "load on the muscle [N], 0 ... 3; one for every --rig, or one per --rig")
      ->default_str("1.2")
      ->allow_extra_args(false);
  rig->add_option("--seed", seed,
                  "simulator seed; one per --rig, or one N for all: the i-th rig (from 0) "
                  "gets N + i")
      ->default_str("1")
      ->allow_extra_args(false)
      ->check(whole_number());
  static std::string driver = "sim", rig_config;
  rig->add_option("--driver", driver,
                  "sim (the rig simulator) or serial:DEVICE[,baud=N]: a sensor board with the "
                  "reference firmware (docs/board-protocol.md), e.g. serial:/dev/ttyACM0")
      ->capture_default_str();
  rig->add_option("--rig-config", rig_config,
                  "with --driver serial: RIG.json, the board's channels, scales and regulator "
                  "(docs/board-protocol.md; default: the reference wiring)");

  static CommonOptions ctl_common;
  static std::string estimator_spec, controller_spec, reference_spec, plant_path;
  static std::vector<double> command_kpa = {0.0};
  static double mpc_dt_s = std::nan("");
  static std::uint64_t reference_seed = 1;
  // The settings the options write into (field_options.hpp).
  static MpcSettings ctl_mpc = MpcSettings::simulated_rig();
  static transport::ControlNodeSettings ctl_settings;
  static FieldOptions ctl_opts;
  auto* control =
      node->add_subcommand("control",
                           "estimator and controller on the rig's topics: SensorSample in, "
                           "PressureCommand and LengthEstimate out");
  add_common(control, ctl_common);
  control->add_option("--estimator", estimator_spec, "MODEL.json or truth")->required();
  control
      ->add_option("--controller", controller_spec,
                   "pid, mpc, or constant (open loop at --command-kpa)")
      ->required();
  ctl_opts.add(control, "--horizon", ctl_mpc, &MpcSettings::horizon, "MPC only");
  control->add_option("--mpc-dt-s", mpc_dt_s,
                      "MPC prediction grid step [s], a whole multiple of the period; a faster "
                      "node holds each solved move over the step (default: the multiple "
                      "nearest 0.1 s)");
  ctl_opts.add(control, "--deadline-ms", ctl_mpc, &MpcSettings::deadline_ms,
               "MPC only; not given: the preset's, at most half the period");
  ctl_opts.add(control, "--move-blocks", ctl_mpc, &MpcSettings::move_blocks,
               "MPC only; fewer than --horizon for long horizons on fine grids");
  ctl_opts.add_flag(control, "--mpc-full-program", ctl_mpc, &MpcSettings::condensed, false,
                    "MPC only: solve the full program (states and slacks as variables), the "
                    "condensed one's baseline");
  control->add_option("--reference", reference_spec,
                      "step, triangle, sine, random, smooth-random or FILE.csv "
                      "(time_s,reference_mm); without it and --reference-mm the reference "
                      "topic is followed");
  ctl_opts.add(control, "--reference-mm", ctl_settings,
               &transport::ControlNodeSettings::initial_reference_mm, "a constant reference");
  control->add_option("--reference-seed", reference_seed, "seed of the random references")
      ->capture_default_str()
      ->check(whole_number());
  ctl_opts.add(control, "--preroll-s", ctl_settings, &transport::ControlNodeSettings::preroll_s,
               "with --reference");
  control->add_option("--plant", plant_path,
                      "PLANT.json from `pamctl identify` for the PID's feedforward and gain "
                      "schedule (default: the simulated rig's)");
  control
      ->add_option("--command-kpa", command_kpa,
                   "pressure of --controller constant [kPa]; one for every --rig, or one per "
                   "--rig")
      ->allow_extra_args(false);
  ctl_opts.add(control, "--log", ctl_settings, &transport::ControlNodeSettings::log_path,
               "it grows in LOG.partial.csv (flushed every 0.2 s) and takes its name when the "
               "node stops, so an earlier LOG survives a killed node; '-': standard output "
               "(state lines then go to stderr); with several --rig, LOG must hold {rig}, "
               "replaced by each rig's name with '-' for '/' (log_{rig}.csv)");

#ifndef PAMCTL_HAVE_FASTDDS
  auto unavailable = [] {
    throw UsageError(
        "`pamctl node` is unavailable: this pamctl was built without Fast DDS "
        "(configure with -DPAMCTL_WITH_FASTDDS=ON and Fast DDS 2.x installed)");
  };
  rig->callback(unavailable);
  control->callback(unavailable);
#else
  rig->callback([rig] {
    check_common(rig_common);
    const std::vector<std::string>& rigs = rig_common.rigs;
    const std::vector<double> loads = per_rig("--load-n", load_n, rigs.size());
    for (double l : loads)
      check_option_range("--load-n", l, 0.0, kMaxLoadN, "N (the paper's maximum)");
    std::vector<std::uint64_t> seeds = seed;
    if (seeds.size() == 1)
      for (std::size_t i = 1; i < rigs.size(); ++i) seeds.push_back(seed.front() + i);
    seeds = per_rig("--seed", seeds, rigs.size());
    if (driver != "sim" && rigs.size() > 1)
      throw UsageError("--rig: one rig per node with --driver " + driver + " (given " +
                       std::to_string(rigs.size()) + "); several only with --driver sim");
    std::vector<transport::TransportOptions> topts;
    for (const std::string& name : rigs)
      topts.push_back(transport_options(rig_common, name, rig_common.rate_hz));
    const auto dopts = dds_options(rig_common, "rig", rig_list(rigs));
    std::vector<std::unique_ptr<Plant>> plants;
    for (std::size_t i = 0; i < rigs.size(); ++i)
      plants.push_back(
          make_rig_plant(*rig, driver, rig_config, rig_common.rate_hz, loads[i], seeds[i]));
    // SIGINT / SIGTERM end run() cleanly (log complete, exit 0); a second one kills at once.
    StopSignals stop_signals({SIGINT, SIGTERM});
    apply_realtime(rig_common.realtime_priority);
    auto buses = transport::make_fastdds_transports(topts, dopts);
    {
      std::vector<std::unique_ptr<transport::RigNode>> nodes;
      for (std::size_t i = 0; i < rigs.size(); ++i)
        nodes.push_back(std::make_unique<transport::RigNode>(*buses[i], *plants[i]));
      run_each(nodes, stop_signals.flag(), stdout, rig_common.duration_s);
    }
    if (const auto* board = dynamic_cast<const board::BoardPlant*>(plants.front().get()))
      print_board_summary(board->status());
    buses.clear();  // deletes the participant before exit
  });
  control->callback([control] {
    // Every option before any file is read or any participant made.
    check_common(ctl_common);
    const std::vector<std::string>& rigs = ctl_common.rigs;
    std::vector<transport::TransportOptions> topts;
    for (const std::string& name : rigs)
      topts.push_back(transport_options(ctl_common, name, ctl_common.rate_hz));
    const auto dopts = dds_options(ctl_common, "control", rig_list(rigs));
    if (controller_spec != "pid" && controller_spec != "mpc" && controller_spec != "constant")
      refuse_name("--controller", controller_spec, {"pid", "mpc", "constant"});
    std::vector<double> command_kpas(rigs.size(), 0.0);
    if (controller_spec == "constant") {
      command_kpas = per_rig("--command-kpa", command_kpa, rigs.size());
      for (double p : command_kpas) check_option_range("--command-kpa", p, 0.0, 300.0, "kPa");
    } else if (control->count("--command-kpa") > 0) {
      throw UsageError("--command-kpa: only used by --controller constant (given " +
                       controller_spec + ")");
    }
    if (controller_spec == "mpc" && rigs.size() > 1)
      throw UsageError("--controller mpc: one --rig per node (given " +
                       std::to_string(rigs.size()) +
                       "): Ipopt's MUMPS solver is not thread-safe; run one node control per "
                       "muscle, or several with pid or constant");
    if (controller_spec != "mpc")
      for (const char* option : kMpcOnlyOptions)
        if (control->count(option) > 0)
          throw UsageError(std::string(option) + ": only used by --controller mpc (given " +
                           controller_spec + ")");
    MpcSettings ms = ctl_mpc;
    if (controller_spec == "mpc") {
      if (control->count("--mpc-dt-s") > 0 && std::isnan(mpc_dt_s))
        throw UsageError("--mpc-dt-s: expected a whole multiple of the period, found nan");
      ms.dt_s = mpc_grid_step_s("--mpc-dt-s", ctl_common.rate_hz, mpc_dt_s);
      // a solve must leave the node time to publish within the period
      if (control->count("--deadline-ms") == 0)
        ms.deadline_ms = std::min(ms.deadline_ms, 500.0 / ctl_common.rate_hz);
      ctl_opts.validate(ms);
    }
    if (control->count("--reference") > 0 && control->count("--reference-mm") > 0)
      throw UsageError("--reference and --reference-mm exclude each other");
    if (control->count("--reference") == 0 && control->count("--preroll-s") > 0)
      throw UsageError("--preroll-s: only used with --reference");
    if (control->count("--reference-mm") > 0) {
      const ReferenceSettings range;
      check_option_range("--reference-mm", ctl_settings.initial_reference_mm, range.min_mm,
                         range.max_mm, "mm (the lengths the loop can reach)");
    }
    transport::ControlNodeSettings settings = ctl_settings;
    ctl_opts.validate(settings);
    // One log per rig: LOG itself for one rig, LOG with {rig} filled in for several.
    const std::vector<std::string> log_paths = rig_log_paths(settings.log_path, rigs);
    // a given "" is refused, not taken for "not given"
    if (control->count("--reference") > 0) check_reference_option("--reference", reference_spec);
    if (estimator_spec != "truth") check_input_file("--estimator", estimator_spec);
    if (control->count("--plant") > 0) check_input_file("--plant", plant_path);
    // The files the node reads: for check_outputs() and the log's provenance.
    std::vector<NamedPath> inputs;
    if (estimator_spec != "truth") inputs.push_back({"--estimator", estimator_spec});
    inputs.push_back({"--plant", plant_path});
    inputs.push_back(reference_input(reference_spec));
    if (control->count("--log") > 0) {  // an output never replaces an input
      std::vector<NamedPath> outputs;
      for (const std::string& path : log_paths) outputs.push_back({"--log", path});
      check_outputs(outputs, inputs);
    }

    // Each rig has its own estimator, controller and reference: they keep per-run state.
    std::vector<std::unique_ptr<Estimator>> estimators;
    std::vector<std::unique_ptr<Controller>> controllers;
    std::vector<std::unique_ptr<ReferenceSource>> references;
    const PlantModel model = controller_spec == "constant" || plant_path.empty()
                                 ? PlantModel::simulated_rig()
                                 : load_plant_model(plant_path);
    for (std::size_t i = 0; i < rigs.size(); ++i) {
      estimators.push_back(estimator_spec == "truth" ? std::make_unique<TruthEstimator>()
                                                     : load_estimator(estimator_spec));
      if (controller_spec == "constant")
        controllers.push_back(std::make_unique<ConstantController>(command_kpas[i]));
      else if (controller_spec == "pid")
        controllers.push_back(std::make_unique<PidController>(PidGains::for_plant(model), model));
      else
        controllers.push_back(std::make_unique<MpcController>(model, ms));
      if (!reference_spec.empty()) {
        ReferenceSettings rs;
        rs.seed = reference_seed;
        references.push_back(make_reference(reference_spec, rs));
      } else {
        references.push_back(nullptr);
      }
    }
    warn_slower_than_trained("node control", estimator_spec, *estimators.front(),
                             1.0 / ctl_common.rate_hz, "the node");
    set_provenance_metadata(settings.log_metadata, provenance(describe_inputs(inputs)));
    // SIGINT / SIGTERM end run() cleanly (log complete, exit 0); a second one kills at once.
    StopSignals stop_signals({SIGINT, SIGTERM});
    apply_realtime(ctl_common.realtime_priority);
    auto buses = transport::make_fastdds_transports(topts, dopts);
    {
      std::vector<std::unique_ptr<transport::ControlNode>> nodes;
      for (std::size_t i = 0; i < rigs.size(); ++i) {
        transport::ControlNodeSettings rig_settings = settings;
        rig_settings.log_path = log_paths[i];
        nodes.push_back(std::make_unique<transport::ControlNode>(
            *buses[i], *estimators[i], *controllers[i], rig_settings, references[i].get()));
      }
      // With the log on standard output, the node's state lines go to stderr.
      run_each(nodes, stop_signals.flag(), settings.log_path == "-" ? stderr : stdout,
               ctl_common.duration_s);
    }
    buses.clear();
  });
#endif
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("node", pamctl::tool::setup_node)
