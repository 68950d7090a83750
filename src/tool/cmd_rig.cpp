// `pamctl rig record` and `pamctl rig calibrate`: a short recording of a real rig's raw counts
// through a staircase of regulator setpoints, and the rig config fitted from it against known
// reference values (docs/board-protocol.md, "Calibrating a rig").
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <pamctl/board/board_plant.hpp>
#include <pamctl/board/calibration.hpp>
#include <pamctl/board/rig_recording.hpp>
#include <pamctl/names.hpp>
#include <pamctl/rig_log.hpp>

#include "field_options.hpp"
#include "tool.hpp"

namespace pamctl::tool {
namespace {

// The one rule of both rig commands for an output that already holds a file (docs/errors.md,
// "Data safety"): a recording of a real rig and the config a rig runs on are not replaced
// unless the user says so.
void check_not_replacing(const char* command, const std::string& out, bool force) {
  if (force || !holds_result(out)) return;
  throw UsageError(std::string("--out '") + out + "': the file exists; pamctl rig " + command +
                   " does not replace it without --force (write to a new name, or add --force)");
}

std::FILE* report_stream(const std::string& out) { return out == "-" ? stderr : stdout; }

// ------------------------------------------------------------------------------ rig record

struct RecordArgs {
  std::string driver, rig_config, out;
  std::vector<double> levels_kpa;
  double hold_s = 3.0;
  bool force = false;
};

void run_record(const CLI::App& cmd, const RecordArgs& a) {
  if (a.driver.rfind("serial:", 0) != 0)
    throw UsageError(
        "--driver: expected serial:DEVICE[,baud=N] (a board's raw counts; the "
        "simulator has none), found '" +
        a.driver + "'");
  const auto [device, baud] = parse_serial_driver(a.driver.substr(7));
  if (cmd.count("--rig-config") > 0) check_input_file("--rig-config", a.rig_config);
  check_outputs({{"--out", a.out}}, {{"--rig-config", a.rig_config}});
  check_not_replacing("record", a.out, a.force);
  board::RigConfig config =
      a.rig_config.empty() ? board::RigConfig{} : board::load_rig_config(a.rig_config);
  if (baud != 0) config.baud = baud;
  board::StaircaseSettings stairs;
  stairs.levels_kpa = cmd.count("--levels-kpa") > 0
                          ? a.levels_kpa
                          : board::StaircaseSettings::default_levels_kpa(config);
  stairs.hold_s = a.hold_s;
  try {
    stairs.validate(config);
  } catch (const ConfigError& e) {
    const bool hold = e.field() == "StaircaseSettings.hold_s";
    throw UsageError(std::string(hold ? "--hold-s" : "--levels-kpa") + ": " + e.what());
  }

  std::FILE* report = report_stream(a.out);
  auto plant = std::make_unique<board::BoardPlant>(device, config);
  const board::Hello& h = plant->status().hello;
  std::fprintf(report, "rig record: board firmware %u.%u.%u on %s: %u channels at %u Hz\n",
               h.firmware_major, h.firmware_minor, h.firmware_patch, device.c_str(),
               h.channel_count, h.rate_hz);
  std::fprintf(report, "rig record: %zu levels x %g s:", stairs.levels_kpa.size(), stairs.hold_s);
  for (const double l : stairs.levels_kpa) std::fprintf(report, " %g", l);
  std::fprintf(report, " kPa\n");
  std::fflush(report);
  StopSignals stop({SIGINT, SIGTERM});
  Dataset rec;
  try {
    rec = board::record_staircase(*plant, stairs, &stop.flag());
  } catch (const IoError& e) {
    throw IoError("rig record: " + device + ": " + e.what());
  }
  plant.reset();  // vents and lets go of the line
  if (stop.stop_requested()) {
    std::fprintf(stderr,
                 "rig record: stopped by %s after %zu samples: nothing written (the board is "
                 "vented)\n",
                 stop.signal_name(), rec.rows());
    std::exit(stop.exit_code());
  }
  stop.restore();
  rec.metadata.emplace_back("device", device);
  std::vector<ProvenanceInput> inputs;
  if (!a.rig_config.empty()) inputs.push_back(describe_input(a.rig_config, "rig"));
  set_provenance_metadata(rec.metadata, provenance(inputs));
  write_rig_log(a.out, rec);
  std::fprintf(report, "rig record: %zu samples over %.1f s (%s missed) written to %s\n",
               rec.rows(), rec.rows() > 0 ? rec.numeric(col::kTime).back() : 0.0,
               rec.meta("missed_samples", "0").c_str(), a.out.c_str());
}

void setup_record(CLI::App& rig) {
  auto a = std::make_shared<RecordArgs>();
  CLI::App* cmd = rig.add_subcommand(
      "record",
      "drive a real rig's regulator through a staircase of setpoints and record the board's "
      "raw counts (a rig log for `pamctl rig calibrate`)");
  cmd->add_option("--driver", a->driver,
                  "serial:DEVICE[,baud=N]: the sensor board with the reference firmware "
                  "(docs/board-protocol.md), e.g. serial:/dev/ttyACM0")
      ->required();
  cmd->add_option("--rig-config", a->rig_config,
                  "RIG.json: the board's channels, rate, watchdog and regulator (default: the "
                  "reference wiring); its regulator kPa per count turns the levels into counts");
  cmd->add_option("--levels-kpa", a->levels_kpa,
                  "the staircase, comma-separated [kPa], each 0 ... max_kpa (default: 0, 20, 40, "
                  "60 and 80 % of the rig config's max_kpa)")
      ->delimiter(',');
  cmd->add_option("--hold-s", a->hold_s, "how long each level is held [s], 0.1 ... 600")
      ->capture_default_str();
  cmd->add_option("--out", a->out,
                  "the recording: a rig log of time_s, board_time_us, flags, setpoint_counts, "
                  "command_kpa and one <channel>_counts column per board channel ('-': "
                  "standard output)")
      ->required();
  cmd->add_flag("--force", a->force, "replace an existing --out file");
  cmd->callback([cmd, a] { run_record(*cmd, *a); });
}

// --------------------------------------------------------------------------- rig calibrate

struct CalibrateArgs {
  std::string recording, rig_config, out;
  std::vector<std::string> known;
  bool fit_regulator = false, force = false;
  board::CalibrationSettings settings;  // --settle-s is read into it
  double max_residual_pct = 1.0;        // settings.max_rms_fraction, in %
  FieldOptions opts;
};

std::vector<board::KnownColumn> parse_known(const std::vector<std::string>& specs) {
  std::vector<board::KnownColumn> known;
  for (const std::string& spec : specs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw UsageError("--known: expected CHANNEL=COLUMN (e.g. pressure_kpa=ref_kpa), found '" +
                       spec + "'");
    board::KnownColumn k{spec.substr(0, eq), spec.substr(eq + 1)};
    if (board::find_rig_channel(k.channel) == nullptr)
      refuse_name("--known", k.channel, board::rig_channel_names());
    for (const auto& other : known)
      if (other.channel == k.channel)
        throw UsageError("--known: channel '" + k.channel + "' is given twice; expected each once");
    known.push_back(std::move(k));
  }
  return known;
}

// The rig config and, beside its fields, what it was fitted from (the loader reads the
// fields and ignores "calibration").
std::string calibrated_config_text(const board::RigCalibration& cal, const Provenance& prov) {
  auto j = nlohmann::ordered_json::parse(board::format_rig_config(cal.config));
  const auto fit_json = [](const board::LineFit& f) {
    return nlohmann::ordered_json{{"points", f.points},
                                  {"levels", f.levels},
                                  {"counts_min", f.x_min},
                                  {"counts_max", f.x_max},
                                  {"residual_rms", f.rms},
                                  {"residual_max", f.max_abs},
                                  {"r2", f.r2},
                                  {"value_span", f.value_span}};
  };
  nlohmann::ordered_json c;
  for (const auto& ch : cal.channels) {
    auto f = fit_json(ch.fit);
    f["counts_column"] = ch.counts_column;
    f["known_column"] = ch.known_column;
    f["unit"] = ch.unit;
    c["channels"][ch.channel] = f;
  }
  if (cal.regulator_fitted) {
    auto f = fit_json(cal.regulator.fit);
    f["settled_rows"] = cal.regulator.rows;
    c["regulator"] = f;
  }
  c["provenance"] = nlohmann::ordered_json::parse(provenance_to_json(prov));
  j["calibration"] = c;
  return j.dump(2) + "\n";
}

void print_fit(std::FILE* to, const char* what, const char* from, const board::LineFit& f,
               const char* unit) {
  std::fprintf(to,
               "  %-13s scale %.9g  offset %.9g %s  (%s: %zu points, %zu levels, counts %g ... "
               "%g; residual RMS %.4g max %.4g %s, R^2 %.7f)\n",
               what, f.scale, f.offset, unit, from, f.points, f.levels, f.x_min, f.x_max, f.rms,
               f.max_abs, unit, f.r2);
}

void run_calibrate(const CLI::App& cmd, const CalibrateArgs& a) {
  const std::vector<board::KnownColumn> known = parse_known(a.known);
  if (known.empty() && !a.fit_regulator)
    throw UsageError(
        "rig calibrate: nothing to fit; expected --known CHANNEL=COLUMN (e.g. "
        "--known pressure_kpa=ref_kpa) and/or --fit-regulator");
  if (cmd.count("--settle-s") > 0 && !a.fit_regulator)
    throw UsageError("--settle-s: only used with --fit-regulator");
  // The option is in %, the field a fraction: its range, from the field list, said in %.
  const auto fraction = find_field(&board::CalibrationSettings::max_rms_fraction);
  check_option_range("--max-residual-pct", a.max_residual_pct, 100.0 * fraction.lo.value,
                     100.0 * fraction.hi.value, "%");
  board::CalibrationSettings settings = a.settings;
  settings.max_rms_fraction = a.max_residual_pct / 100.0;
  a.opts.validate(settings);
  check_input_file("RECORDING", a.recording);
  if (cmd.count("--rig-config") > 0) check_input_file("--rig-config", a.rig_config);
  check_outputs({{"--out", a.out}}, {{"RECORDING", a.recording}, {"--rig-config", a.rig_config}});
  check_not_replacing("calibrate", a.out, a.force);

  const board::RigConfig base =
      a.rig_config.empty() ? board::RigConfig{} : board::load_rig_config(a.rig_config);
  // Every column used must be there and finite in every row: the reader names the line.
  std::vector<std::string> required;
  for (const auto& k : known) {
    required.push_back(board::counts_column_of(k.channel));
    required.push_back(k.column);
  }
  if (a.fit_regulator)
    for (const char* c : {"setpoint_counts", "pressure_counts"}) required.push_back(c);
  std::vector<std::string> unique;
  for (const auto& r : required)
    if (r != col::kTime && std::find(unique.begin(), unique.end(), r) == unique.end())
      unique.push_back(r);
  const Dataset rec = read_rig_log(a.recording, RigLogReadOptions::requiring(unique));
  const board::RigCalibration cal =
      board::calibrate_rig(rec, a.recording, known, a.fit_regulator, base, settings);

  std::vector<ProvenanceInput> inputs = {
      describe_input(a.recording, "data", static_cast<long long>(rec.rows()))};
  if (!a.rig_config.empty()) inputs.push_back(describe_input(a.rig_config, "rig"));
  write_output(a.out, calibrated_config_text(cal, provenance(inputs)));

  std::FILE* report = report_stream(a.out);
  std::fprintf(report, "rig calibrate: %s (%zu rows) -> %s\n", a.recording.c_str(), rec.rows(),
               a.out.c_str());
  for (const auto& c : cal.channels) {
    const std::string from = c.known_column + " vs " + c.counts_column;
    print_fit(report, c.channel.c_str(), from.c_str(), c.fit, c.unit.c_str());
  }
  if (cal.regulator_fitted) {
    const std::string from = "settled pressure of " + std::to_string(cal.regulator.fit.points) +
                             " steps (" + std::to_string(cal.regulator.rows) +
                             " rows) vs setpoint_counts";
    std::fprintf(report,
                 "  %-13s kpa_per_count %.9g  (%s; residual RMS %.4g max %.4g kPa, R^2 %.7f)\n",
                 "regulator", cal.regulator.fit.scale, from.c_str(), cal.regulator.fit.rms,
                 cal.regulator.fit.max_abs, cal.regulator.fit.r2);
  }
}

void setup_calibrate(CLI::App& rig) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = rig.add_subcommand(
      "calibrate",
      "fit a rig config's per-channel scale and offset (value = scale * counts + offset) from "
      "a recording against columns of known values, by least squares");
  cmd->add_option("RECORDING", a->recording,
                  "a rig log with <channel>_counts columns (from `pamctl rig record`) and the "
                  "known values' columns")
      ->required();
  cmd->add_option("--known", a->known,
                  "CHANNEL=COLUMN, repeatable: fit CHANNEL (pressure_kpa, fiber, load_n or "
                  "length_mm, from pressure_counts, fiber_counts, load_counts, laser_counts) "
                  "against the recording's COLUMN of reference values, e.g. "
                  "--known pressure_kpa=ref_kpa --known load_n=ref_n")
      ->allow_extra_args(false);  // one per --known: RECORDING may follow
  cmd->add_flag("--fit-regulator", a->fit_regulator,
                "also fit regulator.kpa_per_count: settled pressure (through the fitted or the "
                "base pressure map) against setpoint_counts, one point per staircase step");
  a->opts.add(cmd, "--settle-s", a->settings, &board::CalibrationSettings::settle_s,
              "with --fit-regulator");
  cmd->add_option("--max-residual-pct", a->max_residual_pct,
                  "refuse a fit whose residual RMS exceeds this % of the span of its known "
                  "values, 0.0001 ... 100")
      ->capture_default_str();
  a->opts.also("--max-residual-pct", &board::CalibrationSettings::max_rms_fraction);
  cmd->add_option("--rig-config", a->rig_config,
                  "BASE.json: the config whose other fields the output keeps (default: the "
                  "reference wiring)");
  cmd->add_option("--out", a->out,
                  "the fitted rig config (JSON, for --rig-config of `pamctl node rig`; '-': "
                  "standard output, the report then goes to stderr)")
      ->required();
  cmd->add_flag("--force", a->force, "replace an existing --out file");
  cmd->callback([cmd, a] { run_calibrate(*cmd, *a); });
}

void setup_rig(CLI::App& app) {
  auto* rig = app.add_subcommand(
      "rig", "calibrate a real rig: record its board's raw counts, fit its rig config");
  rig->require_subcommand(1);
  setup_record(*rig);
  setup_calibrate(*rig);
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("rig", pamctl::tool::setup_rig)
