#pragma once
/// @file
/// Infrastructure of the `pamctl` command-line tool. Each subcommand lives in its own
/// `cmd_<name>.cpp` and registers itself with PAMCTL_REGISTER_COMMAND, so adding one touches
/// no other file.
///
/// Exit codes: 0 success, 2 bad input or usage (one line on stderr), 1 internal error.

#include <signal.h>  // sigaction (POSIX)
#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <pamctl/error.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/provenance.hpp>
#include <vector>

namespace pamctl {
class Dataset;
class Estimator;
}  // namespace pamctl

namespace pamctl::tool {

/// Adds one subcommand (with its options and callback) to the application.
using SetupFn = void (*)(CLI::App& app);

/// Registers a subcommand; called from static initialisers through PAMCTL_REGISTER_COMMAND.
bool register_command(const char* name, SetupFn setup);

/// Records the command line of this run once, from main(): "pamctl" and argv[1..], each word
/// quoted as a shell reads it back (quote_command_line).
void set_invocation(int argc, char** argv);
/// The command line recorded by set_invocation(); empty before it.
const std::string& invocation();
/// The provenance of an output of this run: the pamctl version, invocation(), `inputs` (in
/// the order the command read them) and the current UTC time. Every command passes it to the
/// writer of each file it writes.
Provenance provenance(std::vector<ProvenanceInput> inputs = {});

/// Bad usage detected inside a callback (contradictory options, ...): exit code 2.
class UsageError : public pamctl::Error {
 public:
  using pamctl::Error::Error;
};

/// Progress of long work on stderr: a live bar redrawn in place on a terminal, plain lines
/// (at most one every `plain_interval_s`) otherwise.
class Progress {
 public:
  /// @param what  label, e.g. "simulate" or "train"
  /// @param total number of units of work (0 when unknown)
  Progress(std::string what, std::size_t total, double plain_interval_s = 5.0);
  ~Progress();
  /// Reports `done` units finished, with an optional extra text (e.g. "loss 0.012").
  void update(std::size_t done, std::string_view extra = {});
  /// Ends the bar with a final line.
  void finish(std::string_view extra = {});
  /// finish() if a line or bar has been shown, else nothing: work that ended before the first
  /// line (a short run on a non-terminal) stays quiet.
  void finish_if_shown(std::string_view extra = {});

 private:
  std::string what_;
  std::size_t total_;
  double interval_s_;
  bool tty_;
  bool finished_ = false;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
};

/// Offline prediction extrapolates over rows whose inputs leave a trained model's plausible
/// range (ModelEstimator::rows_out_of_range), which a stream would refuse. When `model` is a
/// ModelEstimator and `data` has such rows, prints one line on stderr:
/// "<command>: warning: <model_path>: N of M rows have an input outside the model's plausible
/// range (input_range): the model extrapolates there ...". Silent otherwise.
void warn_rows_out_of_range(const char* command, const std::string& model_path,
                            const Estimator& model, const Dataset& data);

/// A trained model fed slower than it was trained (decimation handles faster data): when
/// `model` records a sample period and `data_period_s` is more than 1.5 times it, prints one
/// line on stderr: "<command>: warning: <model_path> was trained on samples every P s and
/// <what> gives one every D s: ...". Silent otherwise.
void warn_slower_than_trained(const char* command, const std::string& model_path,
                              const Estimator& model, double data_period_s, const char* what);

/// The MPC's prediction grid step for a loop at `rate_hz` (option `option`, e.g.
/// "--mpc-dt-s"): `requested_s` when given (not NaN), else the whole multiple of the loop
/// period nearest to 0.1 s (the grid the MPC preset is tuned on; the loop period itself below
/// 10 Hz). Throws UsageError naming the option unless the step is a whole multiple of the loop
/// period (to 1e-6) and at most 10 s. MpcSettings::dt_s.
double mpc_grid_step_s(const char* option, double rate_hz, double requested_s);
/// The options only --controller mpc uses (track and node control refuse them otherwise).
inline constexpr const char* kMpcOnlyOptions[] = {"--horizon", "--mpc-dt-s", "--deadline-ms",
                                                  "--move-blocks", "--mpc-full-program"};

/// Where a command stopped by a signal writes its result for the output `path`: `path` itself
/// when it holds no earlier result (a new file, `-`, a device or FIFO), else beside it at
/// interrupted_path(path) ("model.json" -> "model.interrupted.json"), so that a good result of
/// an earlier run is never replaced by an interrupted one (docs/errors.md, "Data safety").
std::string interrupted_output(const std::string& path);

/// The input file a `--reference` value names, for check_outputs(): {"--reference", spec} for
/// a CSV file, an empty path for the built-in references (step, triangle, sine, random,
/// smooth-random).
NamedPath reference_input(const std::string& spec);
/// The reader's list of the columns a file has and its suggestion, from a "required column is
/// missing" message: "; found the columns 'a', 'b'; expected ... (found 'fibre': did you mean
/// 'fiber'?)" (only "; found the columns 'a', 'b'" without `with_expectation`); "" when
/// `message` has none. For messages that name the model or option needing the column.
std::string found_columns(const std::string& message, bool with_expectation = true);

/// The file's column the reader called near the missing one ("fibre" in "(found 'fibre': did
/// you mean 'fiber'?)"); "" when it named none.
std::string nearest_found_column(const std::string& message);

/// A CLI11 check for options read into an unsigned integer (seeds): CLI11 would wrap "-1" to
/// 2^64 - 1, this refuses it: "--seed: expected a whole number >= 0, found '-1'".
const CLI::Validator& whole_number();

/// The largest load of `track --load-n` and `node rig --load-n` [N] (the paper's maximum).
constexpr double kMaxLoadN = 3.0;

/// Checks a `--reference` value before any work: a built-in name (step, triangle, sine,
/// random, smooth-random) passes, so does a readable file (check_input_file); a near miss of a
/// name is refused with the names and "did you mean"; anything else as a missing file:
/// "<option> '<spec>': no such file; expected step, ... or a CSV file (time_s,reference_mm)".
void check_reference_option(const char* option, const std::string& spec);

/// The device and baud rate of `--driver serial:DEVICE[,baud=N]`, from the text after
/// "serial:" (baud 0 when not given). Throws UsageError naming the option for a missing
/// device, another option than baud, or a baud that is not a whole number of bit/s.
std::pair<std::string, int> parse_serial_driver(const std::string& spec);

/// The one check of an input file (model, plant, reference, rig log) before any work: throws
/// UsageError "<option> '<path>': no such file" (or ": is a folder; expected a file", ": cannot
/// be read: <reason>") unless `path` is a readable file.
void check_input_file(const char* option, const std::string& path);

/// Throws UsageError "<option>: expected a, b or c, found '<value>' (did you mean 'b'?)" (the
/// suggestion only for a near miss, pamctl::did_you_mean).
[[noreturn]] void refuse_name(const char* option, const std::string& value,
                              const std::vector<std::string>& valid);

/// Runs `validate` (a settings struct's validate()); a ConfigError for one of the listed
/// fields (e.g. {"TrainSettings.lr", "--lr"}) becomes a UsageError that starts with the
/// option: "--lr: setting 'TrainSettings.lr': expected a value in (0, 1], found -1". Other
/// errors pass unchanged.
void validate_options(const std::function<void()>& validate,
                      std::initializer_list<std::pair<const char*, const char*>> options);

/// Throws UsageError "<option>: expected <lo> ... <hi> <unit>, found <value>" unless `value` is
/// finite and within [lo, hi].
void check_option_range(const char* option, double value, double lo, double hi,
                        const char* unit = "");

/// The message for CLI11's "The following argument(s) were not expected: ..." (ExtrasError):
/// "train: unknown option --lrr; --lrr: did you mean --lr? (see pamctl train --help)", the
/// nearest option (or subcommand) of the subcommand it was given to; CLI11's `message` when
/// no unexpected argument is an option.
std::string explain_unexpected_arguments(const CLI::App& app, const std::string& message);

/// The message for CLI11's "Could not convert: --epochs = abc" (ConversionError):
/// "--epochs: expected a whole number, found 'abc' (see pamctl train --help)".
std::string explain_conversion_error(const CLI::App& app, const std::string& message);

/// The provenance records of a command's input files, from the list it gives check_outputs()
/// (empty paths skipped). The role follows the option: --estimator and --model "model",
/// --plant "plant", --reference "reference", --regulator-from "regulator", --init "init",
/// --data "data".
std::vector<ProvenanceInput> describe_inputs(const std::vector<NamedPath>& inputs);

/// Graceful stop on SIGINT / SIGTERM for one long-running command (`train`, `track`, the
/// nodes). While an instance lives, the first of the given signals only raises a flag that the
/// command polls to finish its current step and write its output; it also puts every watched
/// signal back to its default action, so a second signal ends the process at once. The
/// destructor (or restore()) puts back the actions that were installed before.
///
/// The handler is async-signal-safe: it stores to two lock-free atomics and calls sigaction.
/// One instance at a time (the flag is process-wide); a second live instance is a logic_error.
class StopSignals {
 public:
  /// Installs the handler for `signals` (e.g. {SIGINT} or {SIGINT, SIGTERM}) and clears the flag.
  explicit StopSignals(std::initializer_list<int> signals);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// True once a watched signal arrived (also after restore()).
  bool stop_requested() const noexcept;
  /// The first signal that arrived, 0 while none did.
  int signal_number() const noexcept;
  /// "SIGINT", "SIGTERM", ... for the first signal; "" while none arrived.
  const char* signal_name() const noexcept;
  /// The shell's status for a process ended by that signal, 128 + signal (130 for SIGINT,
  /// 143 for SIGTERM); 0 while none arrived.
  int exit_code() const noexcept;
  /// The flag itself, for code that polls an atomic (TrainSettings::stop, Node::run).
  std::atomic<bool>& flag() noexcept;
  /// Puts the previous actions back now; later signals act as before the instance existed.
  /// The flag and signal number keep their values. Idempotent.
  void restore() noexcept;

 private:
  static constexpr int kMaxSignals = 4;
  int signals_[kMaxSignals] = {};
  struct sigaction previous_[kMaxSignals] = {};
  int count_ = 0;
  bool restored_ = false;
};

}  // namespace pamctl::tool

#define PAMCTL_TOOL_CONCAT2(a, b) a##b
#define PAMCTL_TOOL_CONCAT(a, b) PAMCTL_TOOL_CONCAT2(a, b)
/// Registers `setup` as the subcommand `name` of the pamctl tool.
#define PAMCTL_REGISTER_COMMAND(name, setup)                                     \
  namespace {                                                                    \
  [[maybe_unused]] const bool PAMCTL_TOOL_CONCAT(pamctl_registered_, __LINE__) = \
      ::pamctl::tool::register_command(name, setup);                             \
  }
