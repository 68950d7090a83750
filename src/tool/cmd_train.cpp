// `pamctl train`: fits a linear, MLP or LSTM estimator on rig logs and writes its model file.

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "field_options.hpp"
#include "tool.hpp"

namespace pamctl::tool {
namespace {

struct TrainArgs {
  std::string model;
  std::vector<std::string> data;
  std::string out;
  std::string preset = "paper";
  // Each value is used only when its option was given, and then whatever it is: validate()
  // names the option, the value and the range. The settings fields are read into `given`
  // (field_options.hpp) and copied onto the preset (FieldOptions::apply_given).
  TrainSettings given = TrainSettings::paper();
  FieldOptions opts;
  int hidden = 0;
  int layers = 0;
  int lookback = 0;
  int filter = 0;
  int command_shift = 0;  // rows, on top of each log's command_timing (read_rig_logs)
  std::string log;
  std::string init;
};

std::string format_num(double v, const char* fmt) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// `--init`: the model to fine-tune, checked to be an MLP or LSTM of the kind asked for; its
// architecture becomes the settings' starting point.
std::shared_ptr<const ModelEstimator> load_init(const TrainArgs& a, EstimatorKind kind,
                                                TrainSettings& s) {
  if (kind == EstimatorKind::kLinear)
    throw UsageError(
        "--init: a linear model is fitted in one step (least squares) and has no weights to "
        "start from; train it without --init on all the data");
  std::shared_ptr<const Estimator> loaded = load_estimator(a.init);
  auto model = std::dynamic_pointer_cast<const ModelEstimator>(loaded);
  if (!model || model->kind() != a.model)
    throw UsageError("--init " + a.init + ": its kind is " + std::string(loaded->kind()) +
                     ", --model " + a.model + " asks for another (fine-tuning keeps the kind)");
  s.take_architecture_from(*model);
  return model;
}

// A setting that differs from the --init model's, named by its option.
void check_init_compatible(const TrainArgs& a, const TrainSettings& s) {
  try {
    s.validate();
  } catch (const ConfigError& e) {
    if (!s.init) throw;
    // The settings the --init model fixes: its architecture and columns, and the model itself.
    static const char* const kFixedByInit[] = {"inputs",   "targets",       "hidden",
                                               "lookback", "filter_window", "init"};
    for (const char* name : kFixedByInit)
      if (e.field() == std::string("TrainSettings.") + name) {
        std::string detail = e.what();
        const std::string prefix = "setting '" + e.field() + "': ";
        if (detail.rfind(prefix, 0) == 0) detail = detail.substr(prefix.size());
        throw UsageError(*a.opts.option_of(e.field()) + ": " + detail + " (--init " + a.init + ")");
      }
    throw;
  }
}

// Fewer training windows than this per trainable parameter gets a warning (docs/estimators.md).
// The paper's own set-up (3 x 150 LSTM, 453 601 parameters) on the simulator's train set (7400
// rows) has 0.016 and trains well, fast()'s 2 x 64 LSTM (50 433) 0.15; a tenth of the paper's
// data is where a network this size starts to fit noise. A linear fit below 10 rows per
// coefficient has little to average over.
constexpr double kMinWindowsPerParameterNeural = 0.01;
constexpr double kMinRowsPerCoefficientLinear = 10.0;

void warn_small_data(EstimatorKind kind, const TrainSettings& s, std::size_t windows) {
  const std::size_t params = trainable_parameters(kind, s);
  const bool linear = kind == EstimatorKind::kLinear;
  const double threshold = linear ? kMinRowsPerCoefficientLinear : kMinWindowsPerParameterNeural;
  const double per = static_cast<double>(windows) / static_cast<double>(params);
  if (per >= threshold) return;
  std::fprintf(stderr,
               "train: warning: %zu training rows for %zu trainable parameters (%.3g per "
               "parameter, below %g): the data is too small for this %s, which can fit its noise; "
               "%s\n",
               windows, params, per, threshold, to_string(kind),
               linear ? "record more rows"
                      : "record more runs or use a smaller network (--hidden, --layers)");
}

// Reads the rig logs; a column the user named in --inputs / --target that a file lacks is
// that option's typo more likely than the file's: the message names the option and suggests
// the file's nearest column.
Dataset read_training_data(const TrainArgs& a, const std::vector<std::string>& needed,
                           std::vector<std::size_t>* rows_per_file) {
  try {
    return read_rig_logs(a.data, needed, rows_per_file, a.command_shift);
  } catch (const DataError& e) {
    // the columns the user named (not the preset's)
    const auto named_in = [&e, &a](const char* option, const std::vector<std::string>& v) {
      return a.opts.given(option) && std::find(v.begin(), v.end(), e.column()) != v.end();
    };
    const char* option = named_in("--inputs", a.given.inputs)    ? "--inputs"
                         : named_in("--target", a.given.targets) ? "--target"
                                                                 : nullptr;
    const std::string what = e.what();
    if (option == nullptr || what.find("required column is missing") == std::string::npos) throw;
    const std::string near = nearest_found_column(what);
    throw DataError(
        e.file(), e.line(), e.column(),
        std::string(option) + " names column '" + e.column() + "', which this file lacks" +
            (near.empty() ? "" : " (did you mean '" + near + "'?)") + found_columns(what, false));
  }
}

void run_train(const TrainArgs& a, const CLI::App& cmd) {
  const auto given = [&cmd](const char* option) { return cmd.count(option) > 0; };
  if (a.model != "linear" && a.model != "mlp" && a.model != "lstm")
    refuse_name("--model", a.model, {"linear", "mlp", "lstm"});
  const EstimatorKind kind = parse_estimator_kind(a.model);
  TrainSettings s;
  if (a.preset == "paper")
    s = TrainSettings::paper();
  else if (a.preset == "fast")
    s = TrainSettings::fast();
  else
    refuse_name("--preset", a.preset, {"paper", "fast"});
  // The --init model is read first: its architecture is what the given options are checked
  // against (check_init_compatible below).
  if (given("--init")) check_input_file("--init", a.init);
  std::shared_ptr<const ModelEstimator> init;
  if (!a.init.empty()) init = load_init(a, kind, s);
  a.opts.apply_given(s);  // --inputs, --target, --epochs, --batch, --lr, ..., --threads
  // the schedule's floor follows a smaller given rate (a NaN or negative rate is refused)
  if (given("--lr") && s.lr > 0.0 && s.lr_min > s.lr) s.lr_min = s.lr;
  // size-typed settings: a negative count cannot be represented, refuse it here
  const auto count = [](int v, const char* option) {
    if (v < 0)
      throw UsageError(std::string(option) + ": expected a count >= 1, found " + std::to_string(v));
    return static_cast<std::size_t>(v);
  };
  if (given("--layers")) s.hidden.resize(count(a.layers, "--layers"), s.hidden.back());
  if (given("--hidden"))
    for (int& h : s.hidden) h = a.hidden;
  if (given("--lookback")) s.lookback = count(a.lookback, "--lookback");
  if (given("--filter")) s.filter_window = count(a.filter, "--filter");
  s.init = init;
  // check_init_compatible() names a setting the --init model fixes; opts.validate_with() the
  // rest.
  a.opts.validate_with([&] { check_init_compatible(a, s); });
  // Then every input exists and no output replaces one, before any data is read or epoch runs.
  check_option_range("--command-shift", a.command_shift, -10, 10, "rows");
  for (const std::string& path : a.data) check_input_file("--data", path);
  {
    std::vector<NamedPath> inputs;
    for (const auto& d : a.data) inputs.push_back({"--data", d});
    inputs.push_back({"--init", a.init});  // fine-tuning in place would replace the start
    std::vector<NamedPath> outputs = {{"--out", a.out}};
    if (!a.log.empty()) outputs.push_back({"--log", a.log});
    check_outputs(outputs, inputs);
  }
  std::vector<std::string> needed = s.inputs;
  needed.insert(needed.end(), s.targets.begin(), s.targets.end());
  std::vector<std::size_t> rows_per_file;
  const Dataset data = read_training_data(a, needed, &rows_per_file);
  std::fprintf(stderr, "train: %s on %zu rows in %zu runs from %zu file(s)%s\n", a.model.c_str(),
               data.rows(), data.runs().size(), a.data.size(),
               init ? (", fine-tuning " + a.init).c_str() : "");
  // Every row of the data has finite inputs and targets (read_rig_logs): each is a window.
  warn_small_data(kind, s, data.rows());
  std::vector<ProvenanceInput> inputs;
  for (std::size_t i = 0; i < a.data.size(); ++i)
    inputs.push_back(describe_input(a.data[i], "data", static_cast<long long>(rows_per_file[i])));
  if (init) inputs.push_back(describe_input(a.init, "init"));

  std::unique_ptr<Progress> progress;
  // Ctrl-C (SIGINT) stops neural training after the current batch with the best weights so
  // far; a second Ctrl-C ends the process at once. Linear fits are not interruptible.
  std::optional<StopSignals> stop_signals;
  const std::string unit = unit_from_name(s.targets.front());
  // A log file grows in partial_path(--log), rewritten atomically after every epoch: whenever
  // the process stops (Ctrl-C, kill), that file is a complete CSV of the epochs done, and an
  // earlier log at --log is untouched until the run ends. A stream (`-`, a device, a FIFO)
  // gets the whole log once at the end. Linear fits have no epochs: their log is the header.
  std::vector<std::pair<std::string, std::string>> log_metadata;
  set_provenance_metadata(log_metadata, provenance(inputs));
  TrainingLog log(s.targets.front(), log_metadata);
  const bool log_to_file = !a.log.empty() && resolve_output(a.log).kind != OutputKind::kStream;
  const std::string growing_log = log_to_file ? partial_path(a.log) : std::string();
  if (log_to_file) log.write(growing_log);
  if (kind != EstimatorKind::kLinear) {
    progress = std::make_unique<Progress>("train " + a.model, static_cast<std::size_t>(s.epochs));
    s.on_epoch = [&](const EpochProgress& e) {
      // words, not nan, when there is no validation split
      const std::string val = std::isfinite(e.val_rmse) ? format_num(e.val_rmse, "%.3f") +
                                                              (unit.empty() ? "" : " " + unit)
                                                        : std::string("none (--val-split 0)");
      std::string extra = "loss " + format_num(e.train_loss, "%.4g") + "  val_rmse " + val +
                          "  lr " + format_num(e.lr, "%.2g") + (e.best ? "  *" : "");
      progress->update(static_cast<std::size_t>(e.epoch), extra);
      if (!a.log.empty()) log.append(e);
      if (log_to_file) log.write(growing_log);
    };
    stop_signals.emplace(std::initializer_list<int>{SIGINT, SIGTERM});
    s.stop = &stop_signals->flag();
  }
  TrainSummary summary;
  const auto model = train_estimator(kind, data, s, &summary);
  const int interrupt_exit_code = stop_signals ? stop_signals->exit_code() : 0;
  stop_signals.reset();  // from here Ctrl-C ends the process the usual way
  // An interrupted or early-stopped run ends the bar where it stopped, not at the planned end.
  if (progress && summary.epochs_run == s.epochs) progress->finish();
  progress.reset();
  model->set_provenance(provenance(std::move(inputs)));
  // Interrupted: an earlier model (or log) at the output stays; the best weights so far go
  // beside it (interrupted_output()).
  const std::string out = summary.interrupted ? interrupted_output(a.out) : a.out;
  model->save(out);
  if (log_to_file)
    finish_growing_output(growing_log, summary.interrupted ? interrupted_output(a.log) : a.log);
  else if (!a.log.empty())
    log.write(a.log);
  std::ostringstream msg;
  msg << "train: wrote " << out << " (" << a.model;
  if (kind != EstimatorKind::kLinear) {
    msg << ", " << summary.epochs_run << " epochs, best epoch " << summary.best_epoch
        << (s.val_split > 0.0 ? ", validation RMSE " : ", training RMSE (no validation split) ");
    if (init) msg << format_num(summary.init_val_rmse, "%.3f") << " at the start, ";
    if (std::isfinite(summary.best_val_rmse))
      msg << format_num(summary.best_val_rmse, "%.3f") << " " << unit;
    else
      msg << "not measured";
    if (summary.interrupted) msg << ", interrupted: best weights so far";
    if (summary.stopped_early) msg << ", stopped early";
  }
  msg << ", " << format_num(summary.elapsed_s, "%.1f") << " s)";
  std::fprintf(stderr, "%s\n", msg.str().c_str());
  if (out != a.out)
    std::fprintf(stderr,
                 "train: interrupted: %s keeps the earlier model; the best weights so far are in "
                 "%s\n",
                 a.out.c_str(), out.c_str());
  // Interrupted: the files are complete, but the training did not run to its end; scripts see
  // the shell's usual status for SIGINT (128 + 2).
  if (summary.interrupted) {
    std::fflush(stderr);
    std::exit(interrupt_exit_code != 0 ? interrupt_exit_code : 128 + SIGINT);
  }
}

void setup_train(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* c = app.add_subcommand("train", "Train a length estimator on rig logs");
  c->add_option("--model", a->model, "linear | mlp | lstm")->required();
  c->add_option("--data", a->data, "rig log(s) to train on (repeat for more)")->required();
  c->add_option("--out", a->out, "model file to write (JSON; '-': standard output)")->required();
  c->add_option("--preset", a->preset, "paper (Table 1, default) or fast");
  using S = TrainSettings;
  S& g = a->given;  // shown defaults: the paper preset's
  a->opts.add(c, "--epochs", g, &S::epochs);
  a->opts.add(c, "--batch", g, &S::batch, "the minibatch size");
  a->opts.add(c, "--lr", g, &S::lr);
  a->opts.also("--lr", &S::lr_min);  // follows a smaller --lr
  c->add_option("--hidden", a->hidden, "units per hidden layer");
  c->add_option("--layers", a->layers, "number of hidden layers");
  c->add_option("--lookback", a->lookback, "LSTM lookback window [samples]");
  c->add_option("--filter", a->filter, "moving-average window on the inputs [samples]");
  a->opts.also("--hidden/--layers", &S::hidden);  // converted in run_train
  a->opts.also("--lookback", &S::lookback);
  a->opts.also("--filter", &S::filter_window);
  a->opts.add(c, "--val-split", g, &S::val_split);
  a->opts.add(c, "--patience", g, &S::patience);
  a->opts.add(c, "--seed", g, &S::seed)->check(whole_number());
  a->opts.add(c, "--threads", g, &S::threads);
  a->opts.add(c, "--inputs", g, &S::inputs, "default pressure_kpa,fiber");
  a->opts.add(c, "--target", g, &S::targets, "default length_mm");
  a->opts.also("--init", "TrainSettings.init");  // a model, not a listed field
  c->add_option("--init", a->init,
                "fine-tune this mlp / lstm model file: same kind, inputs, targets and "
                "architecture (taken from it); its normalisation is kept")
      ->check(CLI::ExistingFile);
  c->add_option("--command-shift", a->command_shift,
                "rows command_kpa (as an input) is delayed by, on top of each log's "
                "command_timing: 1 for a log of another tool whose rows hold the command of the "
                "following interval (docs/rig-log.md, Command timing) [rows], -10 ... 10")
      ->capture_default_str();
  c->add_option("--log", a->log,
                "per-epoch CSV (epoch,train_loss,val_loss,val_rmse_mm,lr,elapsed_s,best); "
                "while training it is L.partial.csv, complete after every epoch");
  c->footer(
      "Defaults shown are the paper preset's; --preset fast has its own (TrainSettings::fast).\n"
      "Ctrl-C (SIGINT) or SIGTERM stops mlp / lstm training after the current batch: the\n"
      "model (best weights so far) and the log are written, exit 130 / 143. An existing --out\n"
      "(or --log) is kept: the interrupted model then goes beside it, M.interrupted.json (stderr\n"
      "says where). A second signal ends it at once. The log grows in L.partial.csv and takes\n"
      "its name when training ends.\n"
      "--init M.json starts from M's weights (e.g. to add closed-loop runs): the preset's\n"
      "epochs, lr and schedule apply (a smaller --lr disturbs less); the start counts as epoch\n"
      "0, so the result is never worse on the validation windows; --epochs 0 scores M only.\n"
      "Linear models are refitted, not fine-tuned.");
  c->callback([a, c] { run_train(*a, *c); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("train", pamctl::tool::setup_train)
