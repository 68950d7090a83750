// `pamctl train`: fits a linear, MLP or LSTM estimator on rig logs and writes its model file.

#include <algorithm>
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

struct TrainArgs {
  std::string model;
  std::vector<std::string> data;
  std::string out;
  std::string preset = "paper";
  // Each value is used only when its option was given (`given`), and then whatever it is:
  // validate() names the option, the value and the range.
  int epochs = 0;
  int batch = 0;
  double lr = 0.0;
  int hidden = 0;
  int layers = 0;
  int lookback = 0;
  int filter = 0;
  double val_split = 0.0;
  int patience = 0;
  long long seed = 0;
  int threads = 0;
  std::vector<std::string> inputs;
  std::vector<std::string> targets;
  std::string log;
};

std::string format_num(double v, const char* fmt) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// Reads the rig logs; a column the user named in --inputs / --target that a file lacks is
// that option's typo more likely than the file's: the message names the option and suggests
// the file's nearest column.
Dataset read_training_data(const TrainArgs& a, const std::vector<std::string>& needed) {
  try {
    return read_rig_logs(a.data, needed);
  } catch (const DataError& e) {
    const auto named_in = [&e](const std::vector<std::string>& v) {
      return std::find(v.begin(), v.end(), e.column()) != v.end();
    };
    const char* option = named_in(a.inputs)    ? "--inputs"
                         : named_in(a.targets) ? "--target"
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
  if (!a.inputs.empty()) s.inputs = a.inputs;
  if (!a.targets.empty()) s.targets = a.targets;
  // size-typed settings: a negative count cannot be represented, refuse it here
  const auto count = [](int v, const char* option) {
    if (v < 0)
      throw UsageError(std::string(option) + ": expected a count >= 1, found " + std::to_string(v));
    return static_cast<std::size_t>(v);
  };
  if (given("--epochs")) s.epochs = a.epochs;
  if (given("--batch")) s.batch = a.batch;
  if (given("--lr")) {
    s.lr = a.lr;
    // the schedule's floor follows a smaller given rate (a NaN or negative rate is refused)
    if (s.lr > 0.0 && s.lr_min > s.lr) s.lr_min = s.lr;
  }
  if (given("--layers")) s.hidden.resize(count(a.layers, "--layers"), s.hidden.back());
  if (given("--hidden"))
    for (int& h : s.hidden) h = a.hidden;
  if (given("--lookback")) s.lookback = count(a.lookback, "--lookback");
  if (given("--filter")) s.filter_window = count(a.filter, "--filter");
  if (given("--val-split")) s.val_split = a.val_split;
  if (given("--patience")) s.patience = a.patience;
  if (given("--seed")) {
    if (a.seed < 0)
      throw UsageError("--seed: expected an integer >= 0, found " + std::to_string(a.seed));
    s.seed = static_cast<std::uint64_t>(a.seed);
  }
  if (given("--threads")) s.threads = a.threads;
  validate_options([&s] { s.validate(); }, {{"TrainSettings.epochs", "--epochs"},
                                            {"TrainSettings.batch", "--batch"},
                                            {"TrainSettings.lr", "--lr"},
                                            {"TrainSettings.lr_min", "--lr"},
                                            {"TrainSettings.hidden", "--hidden/--layers"},
                                            {"TrainSettings.lookback", "--lookback"},
                                            {"TrainSettings.filter_window", "--filter"},
                                            {"TrainSettings.val_split", "--val-split"},
                                            {"TrainSettings.patience", "--patience"},
                                            {"TrainSettings.threads", "--threads"},
                                            {"TrainSettings.inputs", "--inputs"},
                                            {"TrainSettings.targets", "--target"}});
  for (const std::string& path : a.data) check_input_file("--data", path);

  std::vector<std::string> needed = s.inputs;
  needed.insert(needed.end(), s.targets.begin(), s.targets.end());
  const Dataset data = read_training_data(a, needed);
  std::fprintf(stderr, "train: %s on %zu rows in %zu runs from %zu file(s)\n", a.model.c_str(),
               data.rows(), data.runs().size(), a.data.size());

  std::unique_ptr<Progress> progress;
  // Ctrl-C (SIGINT) stops neural training after the current batch with the best weights so
  // far; a second Ctrl-C ends the process at once. Linear fits are not interruptible.
  std::optional<StopSignals> stop_signals;
  const std::string unit = unit_from_name(s.targets.front());
  // The log is rewritten atomically after every epoch: whenever the process stops (Ctrl-C,
  // kill), the file on disk is a complete CSV of the epochs done. Linear fits have no epochs:
  // their log is the header only.
  TrainingLog log(s.targets.front());
  if (!a.log.empty()) log.write(a.log);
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
      if (!a.log.empty()) {
        log.append(e);
        log.write(a.log);
      }
    };
    stop_signals.emplace(std::initializer_list<int>{SIGINT});
    s.stop = &stop_signals->flag();
  }
  TrainSummary summary;
  const auto model = train_estimator(kind, data, s, &summary);
  const int interrupt_exit_code = stop_signals ? stop_signals->exit_code() : 0;
  stop_signals.reset();  // from here Ctrl-C ends the process the usual way
  // An interrupted or early-stopped run ends the bar where it stopped, not at the planned end.
  if (progress && summary.epochs_run == s.epochs) progress->finish();
  progress.reset();
  model->save(a.out);
  std::ostringstream msg;
  msg << "train: wrote " << a.out << " (" << a.model;
  if (kind != EstimatorKind::kLinear) {
    msg << ", " << summary.epochs_run << " epochs, best epoch " << summary.best_epoch
        << (s.val_split > 0.0 ? ", validation RMSE " : ", training RMSE (no validation split) ");
    if (std::isfinite(summary.best_val_rmse))
      msg << format_num(summary.best_val_rmse, "%.3f") << " " << unit;
    else
      msg << "not measured";
    if (summary.interrupted) msg << ", interrupted: best weights so far";
    if (summary.stopped_early) msg << ", stopped early";
  }
  msg << ", " << format_num(summary.elapsed_s, "%.1f") << " s)";
  std::fprintf(stderr, "%s\n", msg.str().c_str());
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
  c->add_option("--out", a->out, "model file to write (JSON)")->required();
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
  c->add_option("--seed", a->seed, "random seed")->check(whole_number());
  c->add_option("--threads", a->threads, "worker threads");
  c->add_option("--inputs", a->inputs, "input columns (default pressure_kpa,fiber)")
      ->delimiter(',');
  c->add_option("--target", a->targets, "target columns (default length_mm)")->delimiter(',');
  c->add_option("--log", a->log,
                "per-epoch CSV (epoch,train_loss,val_loss,val_rmse_mm,lr,elapsed_s,best), "
                "complete after every epoch");
  c->footer(
      "Ctrl-C (SIGINT) stops mlp / lstm training after the current batch: the model (best\n"
      "weights so far) and the log are written, exit 130. A second Ctrl-C ends it at once.");
  c->callback([a, c] { run_train(*a, *c); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("train", pamctl::tool::setup_train)
