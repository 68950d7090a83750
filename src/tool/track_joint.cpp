// `pamctl track --rig joint` (called by cmd_track.cpp): the closed loop of the antagonistic joint
// (JointLoop) on the joint simulator: the joint PID on the encoder or on an angle estimator (a
// model file whose first target is angle_deg), an angle reference, a payload; one log of every
// channel.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <pamctl/controllers/joint_controller.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/loop/joint_loop.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sim/joint.hpp>

#include "tool.hpp"
#include "track_joint.hpp"

namespace pamctl::tool {

void run_track_joint(const JointTrackRequest& r) {
  for (const std::string& option : r.single_muscle_options_given)
    throw UsageError(option + ": not used with --rig joint (a single muscle's option)");
  if (r.controller != "pid")
    throw UsageError(
        "--controller: with --rig joint expected pid (the joint PID baseline; no "
        "joint MPC yet), found '" +
        r.controller + "'");
  if (r.format != "text" && r.format != "json") refuse_name("--format", r.format, {"text", "json"});
  if (!r.load_given)
    throw UsageError("--load-n is required: the payload's weight on the joint's link [N]");
  check_option_range("--load-n", r.load_n, 0.0, 2.0 * kMaxLoadN, "N (the payload's weight)");
  JointLoopSettings s;
  s.rate_hz = r.rate_hz;
  s.duration_s = r.duration_s;
  s.reference = r.reference;
  s.reference_seed = r.seed;
  s.min_deg = r.min_deg;
  s.max_deg = r.max_deg;
  s.mean_pressure_kpa = r.co_contraction_kpa;
  validate_options([&] { s.validate(); },
                   {{"JointLoopSettings.rate_hz", "--rate-hz"},
                    {"JointLoopSettings.duration_s", "--duration-s"},
                    {"JointLoopSettings.reference", "--reference"},
                    {"JointLoopSettings.min_deg", "--angle-min-deg"},
                    {"JointLoopSettings.max_deg", "--angle-max-deg"},
                    {"JointLoopSettings.mean_pressure_kpa", "--co-contraction-kpa"}});
  std::vector<NamedPath> inputs;
  if (r.estimator != "truth") {
    check_input_file("--estimator", r.estimator);
    inputs.push_back({"--estimator", r.estimator});
  }
  check_outputs({{"--out", r.out}}, inputs);  // before any file is read

  std::unique_ptr<Estimator> estimator;
  if (r.estimator != "truth") estimator = load_estimator(r.estimator);
  JointSimulator joint(JointSimulatorParams::paper(), r.seed);
  JointPidController pid(JointPidGains::simulated_joint());
  std::unique_ptr<JointLoop> loop;
  validate_options([&] { loop = std::make_unique<JointLoop>(joint, estimator.get(), pid, s); },
                   {{"estimator", "--estimator"}});
  // The first SIGINT / SIGTERM stops the loop after the current tick (the log and summary
  // cover the ticks run); a second one ends the process at once.
  StopSignals stop_signals({SIGINT, SIGTERM});
  Progress progress("track", loop->total_ticks());
  const JointLoopSummary sum =
      loop->run(r.seed, r.load_n, [&](std::size_t done, std::size_t total) {
        if (done > 0 && done < total) progress.update(done);
        return !stop_signals.stop_requested();
      });
  progress.finish_if_shown();
  Dataset log = loop->log();
  log.metadata.emplace_back("rig", "joint");
  log.metadata.emplace_back("payload_n", fields_detail::number(r.load_n));
  if (sum.stopped) log.metadata.emplace_back("interrupted", stop_signals.signal_name());
  set_provenance_metadata(log.metadata, provenance(describe_inputs(inputs)));
  // Stopped: an earlier log at --out stays; the partial one goes beside it.
  const std::string log_path = sum.stopped ? interrupted_output(r.out) : r.out;
  write_rig_log(log_path, log);

  std::FILE* const out = r.out == "-" ? stderr : stdout;
  const std::string kind = estimator ? std::string(estimator->kind()) : "encoder";
  if (r.format == "json") {
    nlohmann::json j;
    j["rig"] = "joint";
    j["controller"] = "joint-pid";
    j["estimator"] = kind;
    j["reference"] = s.reference;
    j["payload_n"] = r.load_n;
    j["rate_hz"] = s.rate_hz;
    j["duration_s"] = s.duration_s;
    j["seed"] = r.seed;
    j["co_contraction_kpa"] = s.mean_pressure_kpa;
    j["ticks"] = sum.ticks;
    j["angle_rmse_deg"] = sum.angle_rmse_deg;
    j["estimate_rmse_deg"] = sum.estimate_rmse_deg;
    j["co_contraction_max_error"] = sum.co_contraction_max_error;
    j["co_contraction_rms_error"] = sum.co_contraction_rms_error;
    j["held_ticks"] = sum.held_ticks;
    j["saturated_ticks"] = sum.saturated_ticks;
    j["log"] = log_path;
    j["interrupted"] = sum.stopped;
    std::fprintf(out, "%s\n", j.dump(2).c_str());
  } else {
    std::fprintf(out,
                 "track: joint PID on %s, %s %g ... %g deg, payload %g N, %g kPa "
                 "co-contraction, %g Hz, %g s\n",
                 kind.c_str(), s.reference.c_str(), s.min_deg, s.max_deg, r.load_n,
                 s.mean_pressure_kpa, s.rate_hz, s.duration_s);
    std::fprintf(out, "  angle RMSE       %.3f deg\n", sum.angle_rmse_deg);
    std::fprintf(out, "  estimate RMSE    %.3f deg\n", sum.estimate_rmse_deg);
    std::fprintf(out, "  co-contraction   max %.1f %%, RMS %.1f %% off %g kPa\n",
                 100.0 * sum.co_contraction_max_error, 100.0 * sum.co_contraction_rms_error,
                 s.mean_pressure_kpa);
    std::fprintf(out, "  held, saturated  %zu, %zu of %zu ticks\n", sum.held_ticks,
                 sum.saturated_ticks, sum.ticks);
    std::fprintf(out, "  log              %s\n", log_path.c_str());
  }
  std::fflush(out);
  stop_signals.restore();
  if (!sum.stopped) return;
  std::fprintf(stderr, "track: stopped by %s after %zu of %zu ticks; log and summary cover them\n",
               stop_signals.signal_name(), log.rows(), loop->total_ticks());
  if (log_path != r.out)
    std::fprintf(stderr, "track: interrupted: %s keeps the earlier log; this run's is in %s\n",
                 r.out.c_str(), log_path.c_str());
  std::fflush(stderr);
  std::exit(stop_signals.exit_code());  // the shell's status for a process ended by it
}

}  // namespace pamctl::tool
