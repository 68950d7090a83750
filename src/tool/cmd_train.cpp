// `pamctl train`: fits a linear, MLP or LSTM estimator on rig logs and writes its model file.

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tool.hpp"

namespace pamctl::tool {
namespace {

// "Option not given": any value a user gives, 0 and negatives too, reaches validate(), which
// names the field and the range.
constexpr int kUnset = std::numeric_limits<int>::min();

struct TrainArgs {
  std::string model;
  std::vector<std::string> data;
  std::string out;
  std::string preset = "paper";
  int epochs = kUnset;
  int batch = kUnset;
  double lr = 0.0;
  int hidden = kUnset;
  int layers = kUnset;
  int lookback = kUnset;
  int filter = kUnset;
  double val_split = -1.0;
  int patience = -1;
  long long seed = -1;
  int threads = kUnset;
  std::vector<std::string> inputs;
  std::vector<std::string> targets;
  std::string log;
};

std::string format_num(double v, const char* fmt) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void run_train(const TrainArgs& a) {
  {
    std::vector<NamedPath> inputs;
    for (const auto& d : a.data) inputs.push_back({"--data", d});
    std::vector<NamedPath> outputs = {{"--out", a.out}};
    if (!a.log.empty()) outputs.push_back({"--log", a.log});
    check_outputs(outputs, inputs);  // before any epoch runs
  }
  const EstimatorKind kind = parse_estimator_kind(a.model);
  TrainSettings s;
  if (a.preset == "paper")
    s = TrainSettings::paper();
  else if (a.preset == "fast")
    s = TrainSettings::fast();
  else
    throw UsageError("--preset: expected paper or fast, found '" + a.preset + "'");
  if (!a.inputs.empty()) s.inputs = a.inputs;
  if (!a.targets.empty()) s.targets = a.targets;
  // size-typed settings: a negative count cannot be represented, refuse it here
  const auto count = [](int v, const char* option) {
    if (v < 0)
      throw UsageError(std::string(option) + ": expected a count >= 1, found " + std::to_string(v));
    return static_cast<std::size_t>(v);
  };
  if (a.epochs != kUnset) s.epochs = a.epochs;
  if (a.batch != kUnset) s.batch = a.batch;
  if (a.lr > 0.0) {
    s.lr = a.lr;
    if (s.lr_min > s.lr) s.lr_min = s.lr;
  }
  if (a.layers != kUnset) s.hidden.resize(count(a.layers, "--layers"), s.hidden.back());
  if (a.hidden != kUnset)
    for (int& h : s.hidden) h = a.hidden;
  if (a.lookback != kUnset) s.lookback = count(a.lookback, "--lookback");
  if (a.filter != kUnset) s.filter_window = count(a.filter, "--filter");
  if (a.val_split >= 0.0) s.val_split = a.val_split;
  if (a.patience >= 0) s.patience = a.patience;
  if (a.seed >= 0) s.seed = static_cast<std::uint64_t>(a.seed);
  if (a.threads != kUnset) s.threads = a.threads;
  s.validate();

  std::vector<std::string> needed = s.inputs;
  needed.insert(needed.end(), s.targets.begin(), s.targets.end());
  const Dataset data = read_rig_logs(a.data, needed);
  std::fprintf(stderr, "train: %s on %zu rows in %zu runs from %zu file(s)\n", a.model.c_str(),
               data.rows(), data.runs().size(), a.data.size());

  std::unique_ptr<Progress> progress;
  // Ctrl-C (SIGINT) stops neural training after the current batch with the best weights so
  // far; a second Ctrl-C ends the process at once. Linear fits are not interruptible.
  std::optional<StopSignals> stop_signals;
  const std::string unit = unit_from_name(s.targets.front());
  // A log file grows in partial_path(--log), rewritten atomically after every epoch: whenever
  // the process stops (Ctrl-C, kill), that file is a complete CSV of the epochs done, and an
  // earlier log at --log is untouched until the run ends. A stream (`-`, a device, a FIFO)
  // gets the whole log once at the end. Linear fits have no epochs: their log is the header.
  TrainingLog log(s.targets.front());
  const bool log_to_file = !a.log.empty() && resolve_output(a.log).kind != OutputKind::kStream;
  const std::string growing_log = log_to_file ? partial_path(a.log) : std::string();
  if (log_to_file) log.write(growing_log);
  if (kind != EstimatorKind::kLinear) {
    progress = std::make_unique<Progress>("train " + a.model, static_cast<std::size_t>(s.epochs));
    s.on_epoch = [&](const EpochProgress& e) {
      std::string extra = "loss " + format_num(e.train_loss, "%.4g") + "  val_rmse " +
                          format_num(e.val_rmse, "%.3f") + (unit.empty() ? "" : " " + unit) +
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
        << ", validation RMSE " << format_num(summary.best_val_rmse, "%.3f") << " " << unit;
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
  c->add_option("--model", a->model, "linear | mlp | lstm")
      ->required()
      ->check(CLI::IsMember({"linear", "mlp", "lstm"}));
  c->add_option("--data", a->data, "rig log(s) to train on (repeat for more)")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--out", a->out, "model file to write (JSON; '-': standard output)")->required();
  c->add_option("--preset", a->preset, "paper (Table 1, default) or fast");
  c->add_option("--epochs", a->epochs, "training epochs");
  c->add_option("--batch", a->batch, "minibatch size");
  c->add_option("--lr", a->lr, "Adam learning rate");
  c->add_option("--hidden", a->hidden, "units per hidden layer");
  c->add_option("--layers", a->layers, "number of hidden layers");
  c->add_option("--lookback", a->lookback, "LSTM lookback window [samples]");
  c->add_option("--filter", a->filter, "moving-average window on the inputs [samples]");
  c->add_option("--val-split", a->val_split, "fraction of windows held out for validation");
  c->add_option("--patience", a->patience, "early stopping after N epochs without gain (0 off)");
  c->add_option("--seed", a->seed, "random seed");
  c->add_option("--threads", a->threads, "worker threads");
  c->add_option("--inputs", a->inputs, "input columns (default pressure_kpa,fiber)")
      ->delimiter(',');
  c->add_option("--target", a->targets, "target columns (default length_mm)")->delimiter(',');
  c->add_option("--log", a->log,
                "per-epoch CSV (epoch,train_loss,val_loss,val_rmse_mm,lr,elapsed_s,best); "
                "while training it is L.partial.csv, complete after every epoch");
  c->footer(
      "Ctrl-C (SIGINT) or SIGTERM stops mlp / lstm training after the current batch: the\n"
      "model (best weights so far) and the log are written, exit 130 / 143. An existing --out\n"
      "(or --log) is kept: the interrupted model then goes beside it, M.interrupted.json (stderr\n"
      "says where). A second signal ends it at once. The log grows in L.partial.csv and takes\n"
      "its name when training ends.");
  c->callback([a] { run_train(*a); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("train", pamctl::tool::setup_train)
