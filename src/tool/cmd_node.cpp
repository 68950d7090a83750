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
  static double load_n = 1.2;
  static std::uint64_t seed = 1;
  auto* rig = node->add_subcommand(
      "rig",
      "the simulated regulator and sensor board: publishes SensorSample at the rate, "
      "applies PressureCommand, vents when commands stop");
  add_common(rig, rig_common);
  rig->add_option("--load-n", load_n, "load on the muscle [N], 0 ... 3")->capture_default_str();
  rig->add_option("--seed", seed, "simulator seed")->capture_default_str()->check(whole_number());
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
  static double command_kpa = 0.0;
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
  control->add_option("--command-kpa", command_kpa, "pressure of --controller constant [kPa]");
  ctl_opts.add(control, "--log", ctl_settings, &transport::ControlNodeSettings::log_path,
               "it grows in LOG.partial.csv (flushed every 0.2 s) and takes its name when the "
               "node stops, so an earlier LOG survives a killed node; '-': standard output "
               "(state lines then go to stderr)");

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
    check_option_range("--load-n", load_n, 0.0, kMaxLoadN, "N (the paper's maximum)");
    const auto topts = transport_options(rig_common, rig_common.rig, rig_common.rate_hz);
    const auto dopts = dds_options(rig_common, "rig", rig_common.rig);
    const std::unique_ptr<Plant> plant =
        make_rig_plant(*rig, driver, rig_config, rig_common.rate_hz, load_n, seed);
    // SIGINT / SIGTERM end run() cleanly (log complete, exit 0); a second one kills at once.
    StopSignals stop_signals({SIGINT, SIGTERM});
    apply_realtime(rig_common.realtime_priority);
    auto bus = transport::make_fastdds_transport(topts, dopts);
    {
      transport::RigNode node(*bus, *plant);
      node.run(stop_signals.flag(), stdout, rig_common.duration_s);
    }
    if (const auto* board = dynamic_cast<const board::BoardPlant*>(plant.get()))
      print_board_summary(board->status());
    bus.reset();  // deletes the participant before exit
  });
  control->callback([control] {
    // Every option before any file is read or any participant made.
    check_common(ctl_common);
    const auto topts = transport_options(ctl_common, ctl_common.rig, ctl_common.rate_hz);
    const auto dopts = dds_options(ctl_common, "control", ctl_common.rig);
    if (controller_spec != "pid" && controller_spec != "mpc" && controller_spec != "constant")
      refuse_name("--controller", controller_spec, {"pid", "mpc", "constant"});
    if (controller_spec == "constant")
      check_option_range("--command-kpa", command_kpa, 0.0, 300.0, "kPa");
    else if (control->count("--command-kpa") > 0)
      throw UsageError("--command-kpa: only used by --controller constant (given " +
                       controller_spec + ")");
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
    const std::string& log_path = settings.log_path;
    // a given "" is refused, not taken for "not given"
    if (control->count("--reference") > 0) check_reference_option("--reference", reference_spec);
    if (estimator_spec != "truth") check_input_file("--estimator", estimator_spec);
    if (control->count("--plant") > 0) check_input_file("--plant", plant_path);
    // The files the node reads: for check_outputs() and the log's provenance.
    std::vector<NamedPath> inputs;
    if (estimator_spec != "truth") inputs.push_back({"--estimator", estimator_spec});
    inputs.push_back({"--plant", plant_path});
    inputs.push_back(reference_input(reference_spec));
    if (control->count("--log") > 0)  // an output never replaces an input
      check_outputs({{"--log", log_path}}, inputs);

    std::unique_ptr<Estimator> estimator = estimator_spec == "truth"
                                               ? std::make_unique<TruthEstimator>()
                                               : load_estimator(estimator_spec);
    warn_slower_than_trained("node control", estimator_spec, *estimator, 1.0 / ctl_common.rate_hz,
                             "the node");
    std::unique_ptr<Controller> controller;
    if (controller_spec == "constant") {
      controller = std::make_unique<ConstantController>(command_kpa);
    } else {
      const PlantModel model =
          plant_path.empty() ? PlantModel::simulated_rig() : load_plant_model(plant_path);
      if (controller_spec == "pid")
        controller = std::make_unique<PidController>(PidGains::for_plant(model), model);
      else
        controller = std::make_unique<MpcController>(model, ms);
    }
    std::unique_ptr<ReferenceSource> reference;
    if (!reference_spec.empty()) {
      ReferenceSettings rs;
      rs.seed = reference_seed;
      reference = make_reference(reference_spec, rs);
    }
    set_provenance_metadata(settings.log_metadata, provenance(describe_inputs(inputs)));
    // SIGINT / SIGTERM end run() cleanly (log complete, exit 0); a second one kills at once.
    StopSignals stop_signals({SIGINT, SIGTERM});
    apply_realtime(ctl_common.realtime_priority);
    auto bus = transport::make_fastdds_transport(topts, dopts);
    {
      transport::ControlNode node(*bus, *estimator, *controller, settings, reference.get());
      // With the log on standard output, the node's state lines go to stderr.
      node.run(stop_signals.flag(), log_path == "-" ? stderr : stdout, ctl_common.duration_s);
    }
    bus.reset();
  });
#endif
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("node", pamctl::tool::setup_node)
