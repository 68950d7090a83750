// `pamctl track`: close the loop (rig -> estimator -> controller -> rig) on a reference, write
// the per-tick log and print the summary. The rig is the simulator, or a rig node on Fast DDS
// (`--rig dds:NAME`: a simulated, serial or Python rig; transport::RemotePlant). SIGINT / SIGTERM
// stop the loop after the current tick: the partial log is written (atomically) and the summary so
// far printed, then the process exits 128 + signal (130 / 143), as `pamctl train` does.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/loop/closed_loop.hpp>
#include <pamctl/loop/joint_loop.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/simulator.hpp>
#include <pamctl/transport/transport.hpp>

#include "field_options.hpp"
#include "node_options.hpp"
#include "tool.hpp"
#include "track_joint.hpp"

#ifdef PAMCTL_HAVE_FASTDDS
#include <pamctl/transport/fastdds.hpp>
#include <pamctl/transport/remote_plant.hpp>
#endif

namespace pamctl::tool {
namespace {

struct TrackArgs {
  std::string controller;
  std::string estimator;
  std::string reference;
  double load_n = 1.7;
  std::uint64_t seed = 1;
  std::string plant;
  std::string format = "text";
  std::string out;
  double mpc_dt_s = std::nan("");  // not given: mpc_grid_step_s's default
  bool checks_given = false;
  // The settings the options write into (field_options.hpp), from their defaults and presets.
  ClosedLoopSettings loop;
  SensorCheckSettings checks;
  PidGains gains = PidGains::simulated_rig();
  MpcSettings ms = MpcSettings::simulated_rig();
  FieldOptions opts;
  std::string rig = "sim";  // sim, joint or dds:NAME
  DdsOptions dds;
  // --rig joint only
  double angle_min_deg = -30.0;
  double angle_max_deg = 30.0;
  double co_contraction_kpa = 150.0;
};

// The options of the DDS rig, and of the sensor checks of a trained model.
constexpr const char* kDdsOptions[] = {"--domain", "--transport", "--ros2"};
constexpr const char* kSensorCheckOptions[] = {"--no-range-check", "--frozen-after-s",
                                               "--frozen-resolution", "--frozen-inputs"};

constexpr const char* kJointOnlyOptions[] = {"--angle-min-deg", "--angle-max-deg",
                                             "--co-contraction-kpa"};

// `track --rig joint`: what the joint's loop takes from the options, and the single-muscle
// options it refuses.
JointTrackRequest joint_request(const TrackArgs& a, const CLI::App& cmd) {
  JointTrackRequest r;
  r.controller = a.controller;
  r.estimator = a.estimator;
  r.reference = a.reference;
  r.out = a.out;
  r.format = a.format;
  r.load_n = a.load_n;
  r.load_given = cmd.count("--load-n") > 0;
  r.seed = a.seed;
  r.rate_hz = cmd.count("--rate-hz") > 0 ? a.loop.rate_hz : JointLoopSettings{}.rate_hz;
  r.duration_s = a.loop.duration_s;
  r.min_deg = a.angle_min_deg;
  r.max_deg = a.angle_max_deg;
  r.co_contraction_kpa = a.co_contraction_kpa;
  std::vector<std::string> single = {"--plant", "--reference-rate-mm-s"};
  single.insert(single.end(), std::begin(kSensorCheckOptions), std::end(kSensorCheckOptions));
  single.insert(single.end(), std::begin(kDdsOptions), std::end(kDdsOptions));
  single.insert(single.end(), std::begin(kMpcOnlyOptions), std::end(kMpcOnlyOptions));
  for (const std::string& o : single)
    if (cmd.count(o) > 0) r.single_muscle_options_given.push_back(o);
  return r;
}

// The rig name of `--rig dds:NAME`; empty for the simulator. Refuses anything else.
std::string dds_rig_name(const std::string& spec) {
  if (spec == "sim") return "";
  if (spec.rfind("dds:", 0) == 0 && spec.size() > 4) return spec.substr(4);
  throw UsageError(
      "--rig: expected sim, joint or dds:NAME (a rig node on Fast DDS, e.g. dds:rig1), "
      "found '" +
      spec + "'");
}

// The plant of the loop: the simulator, or the rig node `rig_name` on Fast DDS (its transport
// kept in `bus`, which must outlive the plant).
std::unique_ptr<Plant> make_track_plant(const TrackArgs& a, const std::string& rig_name,
                                        std::unique_ptr<transport::Transport>& bus) {
  if (rig_name.empty()) return std::make_unique<RigSimulator>(SimulatorParams::paper(), a.seed);
#ifdef PAMCTL_HAVE_FASTDDS
  bus = transport::make_fastdds_transport(transport_options(a.dds, rig_name, a.loop.rate_hz),
                                          dds_options(a.dds, "track", rig_name));
  return std::make_unique<transport::RemotePlant>(*bus);
#else
  (void)bus;
  throw UsageError("--rig dds:" + rig_name +
                   ": this pamctl was built without Fast DDS (configure with "
                   "-DPAMCTL_WITH_FASTDDS=ON and Fast DDS 2.x installed)");
#endif
}

std::unique_ptr<Estimator> make_estimator(const std::string& spec) {
  if (spec == "truth") return std::make_unique<TruthEstimator>();
  return load_estimator(spec);
}

double json_number(double v) { return std::isfinite(v) ? v : std::nan(""); }

}  // namespace

double mpc_grid_step_s(const char* option, double rate_hz, double requested_s) {
  const double period = 1.0 / rate_hz;
  if (std::isnan(requested_s))
    return period * static_cast<double>(std::max(1L, std::lround(0.1 / period)));
  const double ratio = requested_s / period;
  if (!(std::isfinite(requested_s) && requested_s <= 10.0 && ratio >= 1.0 - 1e-6 &&
        std::abs(ratio - std::round(ratio)) <= 1e-6 * ratio)) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "%s: expected a whole multiple of the loop period %g s, at most 10 s; got %g",
                  option, period, requested_s);
    throw UsageError(msg);
  }
  return period * std::round(ratio);
}

namespace {

// The files `track` reads: a model, a plant file, a reference CSV (not the built-in names);
// for check_outputs() and the log's provenance.
std::vector<NamedPath> track_input_paths(const TrackArgs& a) {
  std::vector<NamedPath> in;
  if (a.estimator != "truth") in.push_back({"--estimator", a.estimator});
  in.push_back({"--plant", a.plant});
  in.push_back(reference_input(a.reference));
  return in;
}

// A plant file records the pressures and loads it was identified on (fit.pressure_range_kpa,
// fit.load_range_n); a run at a load outside them predicts with an extrapolated load term.
// Likewise for pressures: the controllers command up to the safety policy's maximum, and a
// plant fitted on less than 90% of it extrapolates its static map at the top.
void warn_outside_fit(const std::string& path, const PlantModel& m, double load_n) {
  const double max_kpa = SafetySettings{}.max_kpa;
  if (std::isfinite(m.fit_pressure_max_kpa) && m.fit_pressure_max_kpa < 0.9 * max_kpa)
    std::fprintf(stderr,
                 "track: warning: %s was identified on pressures up to %.1f kPa and the "
                 "controller may command up to %.0f kPa: above %.1f kPa its prediction "
                 "extrapolates\n",
                 path.c_str(), m.fit_pressure_max_kpa, max_kpa, m.fit_pressure_max_kpa);
  if (!(std::isfinite(m.fit_load_min_n) && std::isfinite(m.fit_load_max_n))) return;
  constexpr double kTolerance = 1e-9;
  if (load_n >= m.fit_load_min_n - kTolerance && load_n <= m.fit_load_max_n + kTolerance) return;
  std::fprintf(stderr,
               "track: warning: %s was identified on loads %.2f ... %.2f N and --load-n %.2f N "
               "is outside them: its prediction extrapolates (identify it on data at this "
               "load)\n",
               path.c_str(), m.fit_load_min_n, m.fit_load_max_n, load_n);
}

/// What the options ask for, checked before any file is read (docs/errors.md, "Options").
struct TrackPlan {
  std::string rig_name;            // the DDS rig's name; empty: the simulator
  double load_n = kNotMeasured;    // the simulator's load; NaN: a DDS rig's own
  PidGains gains;                  // --controller pid
  MpcSettings ms;                  // --controller mpc
  double mpc_dt_s = kNotMeasured;  // the MPC's grid step (NaN: PID)
};

/// The rig options: the simulator needs --load-n, a DDS rig refuses it.
void check_rig_options(const TrackArgs& a, const CLI::App& cmd, TrackPlan& p) {
  p.rig_name = dds_rig_name(a.rig);
  if (p.rig_name.empty()) {
    if (cmd.count("--load-n") == 0)
      throw UsageError("--load-n is required: the load on the simulated muscle [N]");
    for (const char* option : kDdsOptions)
      if (cmd.count(option) > 0)
        throw UsageError(std::string(option) + ": only with --rig dds:NAME");
    check_option_range("--load-n", a.load_n, 0.0, kMaxLoadN, "N (the paper's maximum)");
    p.load_n = a.load_n;
  } else if (cmd.count("--load-n") > 0) {
    throw UsageError(
        "--load-n: a rig on DDS has its own load (the hung weight, or `pamctl node "
        "rig --load-n` where it runs); its samples report it");
  }
}

/// The controller's options: the MPC's only with --controller mpc.
void check_controller_options(const TrackArgs& a, const CLI::App& cmd, TrackPlan& p) {
  p.gains = a.gains;
  p.ms = a.ms;
  if (a.controller == "pid") {
    for (const char* option : kMpcOnlyOptions)
      if (cmd.count(option) > 0)
        throw UsageError(std::string(option) + ": only used by --controller mpc (given pid)");
    p.gains.reference_rate_mm_per_s = p.ms.reference_rate_mm_per_s;  // one option sets both
    a.opts.validate(p.gains);
  } else {
    if (cmd.count("--mpc-dt-s") > 0 && std::isnan(a.mpc_dt_s))
      throw UsageError("--mpc-dt-s: expected a whole multiple of the loop period, found nan");
    p.ms.dt_s = p.mpc_dt_s = mpc_grid_step_s("--mpc-dt-s", a.loop.rate_hz, a.mpc_dt_s);
    a.opts.validate(p.ms);
  }
}

TrackPlan check_track_options(const TrackArgs& a, const CLI::App& cmd) {
  if (a.controller != "pid" && a.controller != "mpc")
    refuse_name("--controller", a.controller, {"pid", "mpc"});
  if (a.format != "text" && a.format != "json") refuse_name("--format", a.format, {"text", "json"});
  TrackPlan p;
  check_rig_options(a, cmd, p);
  a.opts.validate(a.loop);
  a.opts.validate(a.checks);
  check_controller_options(a, cmd, p);
  check_reference_option("--reference", a.reference);
  if (a.estimator != "truth") check_input_file("--estimator", a.estimator);
  if (cmd.count("--plant") > 0) check_input_file("--plant", a.plant);  // "" too
  check_outputs({{"--out", a.out}}, track_input_paths(a));             // before any file is read
  return p;
}

/// The estimator of --estimator, with the sensor checks of a trained model.
std::unique_ptr<Estimator> make_track_estimator(const TrackArgs& a) {
  std::unique_ptr<Estimator> estimator = make_estimator(a.estimator);
  if (auto* model = dynamic_cast<ModelEstimator*>(estimator.get())) {
    a.opts.validate_with([&] { model->set_sensor_checks(a.checks); });
    // A faster loop is decimated to the model's rate; a slower one cannot be.
    warn_slower_than_trained("track", a.estimator, *model, 1.0 / a.loop.rate_hz, "the loop");
  } else if (a.checks_given) {
    throw UsageError(
        "--no-range-check, --frozen-*: the sensor checks belong to a trained model; '" +
        a.estimator + "' has none");
  }
  return estimator;
}

/// The controller of --controller on the --plant model (the simulated rig's by default).
std::unique_ptr<Controller> make_track_controller(const TrackArgs& a, const TrackPlan& p) {
  const PlantModel model =
      a.plant.empty() ? PlantModel::simulated_rig() : load_plant_model(a.plant);
  if (!a.plant.empty() && p.rig_name.empty()) warn_outside_fit(a.plant, model, a.load_n);
  if (a.controller == "pid") {  // with the gains `identify --tune-pid` wrote, if it did
    if (std::isfinite(model.pid_kp_kpa_per_mm))
      std::fprintf(stderr,
                   "track: PID gains tuned for %s at %g Hz: kp %.3g kPa/mm, ki %.3g kPa/(mm s), "
                   "kd %.3g kPa s/mm, feedforward lead %.3g s%s\n",
                   a.plant.c_str(), model.pid_rate_hz, model.pid_kp_kpa_per_mm,
                   model.pid_ki_kpa_per_mm_s, model.pid_kd_kpa_s_per_mm,
                   model.pid_feedforward_lead_s,
                   model.pid_rate_hz == a.loop.rate_hz ? "" : " (this loop runs at another rate)");
    return std::make_unique<PidController>(PidGains::for_plant(model, p.gains), model);
  }
  return std::make_unique<MpcController>(model, p.ms);  // sizes the loop's preview
}

/// What a run left: its summary and where its log went.
struct TrackRun {
  LoopSummary summary;
  std::size_t ticks = 0;  // ticks asked for
  std::string log_path;   // --out, or beside it when the run was stopped
  bool stopped = false;
};

/// Runs the loop until its end or the first SIGINT / SIGTERM (`stop_signals`), then writes the
/// log: with estimate_status, why a tick was held or vented.
TrackRun run_and_log(const TrackArgs& a, const TrackPlan& p, ClosedLoop& loop,
                     const StopSignals& stop_signals) {
  TrackRun r;
  r.ticks = static_cast<std::size_t>(std::ceil(a.loop.duration_s * a.loop.rate_hz));
  loop.reset(a.seed, LoadProfile(p.rig_name.empty() ? a.load_n : 0.0));  // a DDS rig ignores it
  // Progress on stderr as train and simulate show it; a short run ends before the first line.
  Progress progress("track", r.ticks);
  for (std::size_t k = 0; k < r.ticks && !stop_signals.stop_requested(); ++k) {
    (void)loop.tick();
    if (k + 1 < r.ticks) progress.update(k + 1);
  }
  progress.finish_if_shown();
  r.stopped = stop_signals.stop_requested();
  r.summary = loop.summary();
  Dataset log = loop.log_dataset();
  if (p.rig_name.empty())
    log.metadata.emplace_back("load_n", std::to_string(a.load_n));
  else
    log.metadata.emplace_back("rig", a.rig);
  log.metadata.emplace_back("seed", std::to_string(a.seed));
  if (r.stopped) log.metadata.emplace_back("interrupted", stop_signals.signal_name());
  set_provenance_metadata(log.metadata, provenance(describe_inputs(track_input_paths(a))));
  // Stopped: an earlier log at --out stays; the partial one goes beside it.
  r.log_path = r.stopped ? interrupted_output(a.out) : a.out;
  write_rig_log(r.log_path, log);
  return r;
}

void print_json_summary(std::FILE* out, const TrackArgs& a, const TrackPlan& p,
                        const Estimator& estimator, const ReferenceSource& reference,
                        const TrackRun& r) {
  nlohmann::json j;
  j["controller"] = a.controller;
  j["estimator"] = std::string(estimator.kind());
  j["reference"] = std::string(reference.kind());
  j["rig"] = a.rig;
  j["load_n"] = json_number(p.load_n);  // null: a DDS rig's own load
  j["rate_hz"] = a.loop.rate_hz;
  if (std::isfinite(p.mpc_dt_s)) j["mpc_dt_s"] = p.mpc_dt_s;
  j["duration_s"] = a.loop.duration_s;
  j["seed"] = a.seed;
  const auto put = [](nlohmann::json& o, const char* name, auto v) {
    if constexpr (std::is_floating_point_v<decltype(v)>)
      o[name] = json_number(v);  // non-finite (never settled, no truth) becomes null
    else
      o[name] = v;
  };
  r.summary.for_each_scalar([&](const char* name, auto v) { put(j, name, v); });
  nlohmann::json steps = nlohmann::json::array();
  for (const StepMetrics& m : r.summary.steps) {
    nlohmann::json step;
    for_each_field(m, [&](const char* name, double v) { put(step, name, v); });
    steps.push_back(step);
  }
  j["steps"] = steps;
  j["log"] = r.log_path;
  j["interrupted"] = r.stopped;
  std::fprintf(out, "%s\n", j.dump(2).c_str());
}

// A value that is not a number is said in words (never "nan" in the text summary).
std::string value(double v, const char* fmt, const char* words) {
  if (!std::isfinite(v)) return std::string(words);
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return std::string(buf);
}

/// The step metrics of the text summary, for the true length and for the estimate.
void print_step_lines(std::FILE* out, const LoopSummary& s) {
  if (s.steps.empty()) return;
  std::fprintf(out, "  steps            %zu, max overshoot %s, max 2%% settling %s\n",
               s.steps.size(), value(s.max_overshoot_mm, "%.3f mm", "not measured").c_str(),
               value(s.max_settling_s, "%.2f s", "not settled").c_str());
  std::fprintf(out,
               "  estimate steps   max overshoot %s, max 2%% settling %s (what the controller "
               "sees)\n",
               value(s.max_estimate_overshoot_mm, "%.3f mm", "not measured").c_str(),
               value(s.max_estimate_settling_s, "%.2f s", "not settled").c_str());
}

void print_text_summary(std::FILE* out, const TrackArgs& a, const TrackPlan& p,
                        const Estimator& estimator, const ReferenceSource& reference,
                        const TrackRun& r) {
  char where[160];  // the simulator's load, or the DDS rig
  if (p.rig_name.empty())
    std::snprintf(where, sizeof where, "load %.2f N", a.load_n);
  else
    std::snprintf(where, sizeof where, "rig %s (its own load)", a.rig.c_str());
  std::fprintf(out, "track: %s controller, %s estimator, %s reference, %s, %.0f s at %g Hz\n",
               a.controller.c_str(), std::string(estimator.kind()).c_str(),
               std::string(reference.kind()).c_str(), where, a.loop.duration_s, a.loop.rate_hz);
  const LoopSummary& s = r.summary;
  std::fprintf(out, "  tracking RMSE    %s (true length vs reference)\n",
               value(s.tracking_rmse_mm, "%.3f mm", "not measured").c_str());
  std::fprintf(out, "  estimation RMSE  %s\n",
               value(s.estimation_rmse_mm, "%.3f mm", "not measured (no true length)").c_str());
  std::fprintf(out, "  max error        %s\n",
               value(s.max_error_mm, "%.3f mm", "not measured").c_str());
  std::fprintf(out, "  saturation       %.1f s\n", s.saturation_s);
  std::fprintf(out, "  solve time       median %s, p99 %s, max %s",
               value(s.solve_ms_median, "%.3f ms", "none").c_str(),
               value(s.solve_ms_p99, "%.3f ms", "none").c_str(),
               value(s.solve_ms_max, "%.3f ms", "none").c_str());
  if (std::isfinite(p.mpc_dt_s) && p.mpc_dt_s * a.loop.rate_hz > 1.5)
    std::fprintf(out, " (one solve per %g s grid step)", p.mpc_dt_s);
  std::fprintf(out, "\n");
  if (s.fallback_ticks || s.safety_ticks)
    std::fprintf(out, "  fallback ticks   %zu, safety ticks %zu\n", s.fallback_ticks,
                 s.safety_ticks);
  print_step_lines(out, s);
  std::fprintf(out, "  log              %s\n", r.log_path.c_str());
  if (r.stopped) std::fprintf(out, "  interrupted      after %.1f s\n", s.ticks / a.loop.rate_hz);
}

void run_track(const TrackArgs& a, const CLI::App& cmd) {
  if (a.rig == "joint") {
    run_track_joint(joint_request(a, cmd));
    return;
  }
  for (const char* option : kJointOnlyOptions)
    if (cmd.count(option) > 0) throw UsageError(std::string(option) + ": only with --rig joint");
  const TrackPlan p = check_track_options(a, cmd);
  // With the log on standard output, the summary goes to stderr.
  std::FILE* const summary_out = a.out == "-" ? stderr : stdout;
  ReferenceSettings rs;
  rs.seed = a.seed;
  const std::unique_ptr<ReferenceSource> reference = make_reference(a.reference, rs);
  const std::unique_ptr<Estimator> estimator = make_track_estimator(a);
  const std::unique_ptr<Controller> controller = make_track_controller(a, p);
  std::unique_ptr<transport::Transport> bus;
  const std::unique_ptr<Plant> plant = make_track_plant(a, p.rig_name, bus);
  ClosedLoop loop(*plant, *estimator, *controller, *reference, a.loop);
  // The first SIGINT / SIGTERM stops the loop after the current tick; a second one ends the
  // process at once.
  StopSignals stop_signals({SIGINT, SIGTERM});
  const TrackRun r = run_and_log(a, p, loop, stop_signals);
  // From here a signal only makes the exit status say the run was stopped.
  if (a.format == "json")
    print_json_summary(summary_out, a, p, *estimator, *reference, r);
  else
    print_text_summary(summary_out, a, p, *estimator, *reference, r);
  std::fflush(stdout);
  stop_signals.restore();
  if (!stop_signals.stop_requested()) return;
  std::fprintf(stderr, "track: stopped by %s after %zu of %zu ticks; log and summary cover them\n",
               stop_signals.signal_name(), r.summary.ticks, r.ticks);
  if (r.log_path != a.out)
    std::fprintf(stderr, "track: interrupted: %s keeps the earlier log; this run's is in %s\n",
                 a.out.c_str(), r.log_path.c_str());
  std::fflush(stderr);
  std::exit(stop_signals.exit_code());  // the shell's status for a process ended by it
}

void setup_track(CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand(
      "track",
      "Run the closed loop on a rig: estimator + controller on a reference; the rig is the "
      "simulator or a rig node on Fast DDS (--rig dds:NAME)");
  cmd->add_option("--controller", a->controller, "pid or mpc")->required();
  cmd->add_option("--estimator", a->estimator,
                  "A model file (pamctl train) or 'truth' (the simulator's true length)")
      ->required();
  cmd->add_option(
         "--reference", a->reference,
         "step, triangle (0.05 Hz), sine, random (steps every 6 s), smooth-random, or a "
         "CSV file with columns time_s,reference_mm; all inside 85-99 mm (a file row outside "
         "is refused); a file's jumps and rows changing faster than 20 mm/s are steps for the "
         "step metrics")
      ->required();
  cmd->add_option("--load-n", a->load_n,
                  "Constant load on the simulated muscle [N], 0 ... 3 (required with --rig sim; "
                  "a DDS rig has its own)");
  cmd->add_option("--rig", a->rig,
                  "sim (the rig simulator), joint (the antagonistic joint simulator: --controller "
                  "pid, --estimator truth (the encoder) or an angle_deg model, an angle "
                  "--reference sine|triangle|step|random|smooth-random, --load-n the payload, "
                  "100 Hz unless --rate-hz; docs/controllers.md) or dds:NAME: the rig node NAME "
                  "on Fast DDS (pamctl node rig --rig NAME: simulated, a sensor board, or "
                  "pamctl.RigNode), paced by it at --rate-hz (the node's rate)")
      ->capture_default_str();
  auto* joint = cmd->add_option_group("Joint", "With --rig joint only");
  joint->add_option("--angle-min-deg", a->angle_min_deg, "Lowest wanted angle [deg], -60 ... 60")
      ->capture_default_str();
  joint->add_option("--angle-max-deg", a->angle_max_deg, "Highest wanted angle [deg], -60 ... 60")
      ->capture_default_str();
  joint
      ->add_option("--co-contraction-kpa", a->co_contraction_kpa,
                   "Wanted mean of the two pressures [kPa], 0 ... 300")
      ->capture_default_str();
  add_dds_options(cmd, a->dds);
  a->opts.add(cmd, "--duration-s", a->loop, &ClosedLoopSettings::duration_s);
  a->opts.add(cmd, "--rate-hz", a->loop, &ClosedLoopSettings::rate_hz);
  cmd->add_option("--seed", a->seed, "Seed of the simulator noise and random references")
      ->capture_default_str()
      ->check(whole_number());
  cmd->add_option("--plant", a->plant,
                  "Prediction model (pamctl identify); default: the built-in model identified "
                  "on the simulator");
  a->opts.add(cmd, "--horizon", a->ms, &MpcSettings::horizon, "MPC only");
  cmd->add_option("--mpc-dt-s", a->mpc_dt_s,
                  "MPC prediction grid step [s], a whole multiple of the loop period; a faster "
                  "loop holds each solved move over the step (default: the multiple nearest "
                  "0.1 s)");
  a->opts.add(cmd, "--deadline-ms", a->ms, &MpcSettings::deadline_ms, "MPC only");
  a->opts.add(cmd, "--move-blocks", a->ms, &MpcSettings::move_blocks,
              "MPC only; fewer than --horizon for long horizons on fine grids");
  a->opts.add_flag(cmd, "--mpc-full-program", a->ms, &MpcSettings::condensed, false,
                   "MPC only: solve the full program (states and slacks as variables), the "
                   "condensed one's baseline");
  a->opts.add(cmd, "--reference-rate-mm-s", a->ms, &MpcSettings::reference_rate_mm_per_s,
              "the slope limit of the reference the controller tracks: a step becomes a ramp, "
              "metrics still use the step");
  a->opts.also("--reference-rate-mm-s", &PidGains::reference_rate_mm_per_s);
  cmd->add_option("--format", a->format, "Summary format: text or json")->capture_default_str();
  auto* g = cmd->add_option_group("Sensor checks", "Plausibility checks of a trained model");
  a->opts.add_flag(g, "--no-range-check", a->checks, &SensorCheckSettings::check_range, false,
                   "Use inputs outside the plausible range stored in the model (default: such a "
                   "sample is out_of_range and the loop holds, then vents)");
  a->opts.add(g, "--frozen-after-s", a->checks, &SensorCheckSettings::frozen_after_s);
  a->opts.add(g, "--frozen-resolution", a->checks, &SensorCheckSettings::frozen_resolution);
  a->opts.add(g, "--frozen-inputs", a->checks, &SensorCheckSettings::frozen_inputs,
              "default: fiber; pressure reads 0 kPa at rest");
  cmd->add_option("--out", a->out,
                  "Per-tick log (CSV; '-': standard output, the summary then goes to stderr)")
      ->required();
  cmd->footer(
      "Log: the loop's columns (time_s, reference_mm, length_mm, length_est_mm, command_kpa,\n"
      "pressure_kpa, fiber, load_n, solve_ms, status) plus estimate_status, the estimator's own\n"
      "status of the tick (ok, warming_up, invalid_input, out_of_range, sensor_frozen): why a\n"
      "tick was held or vented. A row's command_kpa is the command its sample was reached\n"
      "under (the previous tick's; metadata command_timing=ending, docs/rig-log.md), so the\n"
      "log can be given to identify as it is. An unusable estimate holds the last command for\n"
      "0.5 s, then vents (docs/controllers.md).\n"
      "SIGINT / SIGTERM: the loop stops after the current tick, the partial log is written\n"
      "(metadata interrupted=SIGINT|SIGTERM) and the summary so far printed (json:\n"
      "\"interrupted\": true); exit 130 / 143. An existing --out is kept: the partial log then\n"
      "goes beside it, LOG.interrupted.csv (stderr says where). A second signal ends the\n"
      "process at once.");
  cmd->callback([a, cmd] {
    a->checks_given = std::any_of(std::begin(kSensorCheckOptions), std::end(kSensorCheckOptions),
                                  [&](const char* o) { return cmd->count(o) > 0; });
    run_track(*a, *cmd);
  });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("track", pamctl::tool::setup_track)
