#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <pamctl/command_timing.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/evaluation.hpp>
#include <pamctl/estimators/linear_estimator.hpp>
#include <pamctl/estimators/neural_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/names.hpp>
#include <pamctl/rig_log.hpp>

#include "neural_loader.hpp"
#include "training_data.hpp"

namespace pamctl {
namespace {

void check(bool ok, const char* field, const std::string& detail) {
  if (!ok) throw ConfigError(std::string("TrainSettings.") + field, detail);
}

void check_names(const std::vector<std::string>& names, const char* field) {
  check(!names.empty(), field, "expected at least one column name");
  for (std::size_t i = 0; i < names.size(); ++i) {
    check(!names[i].empty(), field, "empty column name at position " + std::to_string(i + 1));
    for (std::size_t j = 0; j < i; ++j)
      check(names[i] != names[j], field, "column '" + names[i] + "' is listed twice");
  }
}

std::string show_list(const std::vector<int>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + std::to_string(v[i]);
  return out + "]";
}

std::string show_names(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + v[i];
  return out;
}

std::vector<std::string> names_of(const std::vector<Signal>& signals) {
  std::vector<std::string> out;
  for (const auto& s : signals) out.push_back(s.name);
  return out;
}

// What fine-tuning keeps from `init` must be what the settings ask for.
void check_init(const TrainSettings& s) {
  const ModelEstimator& m = *s.init;
  const ModelInfo& info = m.info();
  const auto* neural = dynamic_cast<const NeuralEstimator*>(&m);
  check(neural != nullptr, "init",
        "a " + info.kind +
            " model has no weights to start from (least squares fits in one step): refit it "
            "without init");
  auto keep = [](bool ok, const char* field, const std::string& model, const std::string& asked) {
    check(ok, field,
          "the init model has " + model + "; fine-tuning keeps it, the settings ask for " + asked);
  };
  const auto inputs = names_of(info.inputs), targets = names_of(info.targets);
  keep(s.inputs == inputs, "inputs", show_names(inputs), show_names(s.inputs));
  keep(s.targets == targets, "targets", show_names(targets), show_names(s.targets));
  keep(s.filter_window == info.preprocessing.filter_window, "filter_window",
       std::to_string(info.preprocessing.filter_window), std::to_string(s.filter_window));
  const nn::NetworkSpec& spec = neural->network().spec();
  if (spec.arch == nn::Arch::kLstm)
    keep(s.lookback == info.lookback, "lookback", std::to_string(info.lookback),
         std::to_string(s.lookback));
  keep(s.hidden == spec.hidden, "hidden", show_list(spec.hidden), show_list(s.hidden));
  keep(s.batchnorm == spec.batchnorm, "batchnorm", spec.batchnorm ? "true" : "false",
       s.batchnorm ? "true" : "false");
  keep(s.prelu == spec.prelu, "prelu", spec.prelu ? "true" : "false", s.prelu ? "true" : "false");
}

}  // namespace

const char* to_string(EstimatorKind kind) noexcept {
  switch (kind) {
    case EstimatorKind::kLinear:
      return "linear";
    case EstimatorKind::kMlp:
      return "mlp";
    case EstimatorKind::kLstm:
      return "lstm";
  }
  return "unknown";
}

EstimatorKind parse_estimator_kind(std::string_view name) {
  if (name == "linear") return EstimatorKind::kLinear;
  if (name == "mlp") return EstimatorKind::kMlp;
  if (name == "lstm") return EstimatorKind::kLstm;
  throw ConfigError("model", "expected linear, mlp or lstm, found '" + std::string(name) + "'" +
                                 did_you_mean(name, {"linear", "mlp", "lstm"}));
}

TrainSettings TrainSettings::paper() { return TrainSettings{}; }

TrainSettings TrainSettings::fast() {
  // Measured on the simulator's train set (docs/estimators.md): a larger rate decayed by a
  // cosine, smaller layers and no input filter reach the paper's accuracy in minutes.
  TrainSettings s;
  s.filter_window = 1;
  s.hidden = {64, 64};
  s.epochs = 100;
  s.batch = 64;
  s.lr = 2e-3;
  s.lr_schedule = LrSchedule::kCosine;
  s.lr_min = 1e-4;
  s.patience = 30;
  return s;
}

void TrainSettings::validate() const {
  check_names(inputs, "inputs");
  check_names(targets, "targets");
  for (const auto& t : targets)
    for (const auto& i : inputs)
      check(t != i, "targets", "column '" + t + "' cannot be both an input and a target");
  validate_fields(*this);
  check(!hidden.empty() && hidden.size() <= 16, "hidden",
        "expected 1..16 hidden layers, found " + std::to_string(hidden.size()));
  for (int h : hidden)
    check(h >= 1 && h <= 4096, "hidden",
          "expected 1..4096 units per layer, found " + std::to_string(h));
  check(patience == 0 || val_split > 0.0, "patience",
        "early stopping needs a validation split (val_split > 0)");
  if (init) check_init(*this);
}

void TrainSettings::take_architecture_from(const ModelEstimator& model) {
  const ModelInfo& info = model.info();
  inputs = names_of(info.inputs);
  targets = names_of(info.targets);
  filter_window = info.preprocessing.filter_window;
  if (const auto* neural = dynamic_cast<const NeuralEstimator*>(&model)) {
    const nn::NetworkSpec& spec = neural->network().spec();
    if (spec.arch == nn::Arch::kLstm) lookback = info.lookback;
    hidden = spec.hidden;
    batchnorm = spec.batchnorm;
    prelu = spec.prelu;
  }
}

std::size_t trainable_parameters(EstimatorKind kind, const TrainSettings& s) {
  if (kind == EstimatorKind::kLinear) return (s.inputs.size() + 1) * s.targets.size();
  nn::NetworkSpec spec;
  spec.arch = kind == EstimatorKind::kLstm ? nn::Arch::kLstm : nn::Arch::kMlp;
  spec.inputs = static_cast<int>(s.inputs.size());
  spec.outputs = static_cast<int>(s.targets.size());
  spec.hidden = s.hidden;
  spec.lookback = kind == EstimatorKind::kLstm ? static_cast<int>(s.lookback) : 1;
  spec.batchnorm = s.batchnorm;
  spec.prelu = s.prelu;
  return nn::Network(spec, 0).parameter_count();
}

TrainingLog::TrainingLog(const std::string& target,
                         const std::vector<std::pair<std::string, std::string>>& metadata) {
  for (const auto& [k, v] : metadata) {
    if (k.empty() || k.find_first_of("= \t\r\n") != std::string::npos ||
        v.find_first_of("\r\n") != std::string::npos)
      throw ConfigError("TrainingLog.metadata",
                        "key '" + k +
                            "': expected one word without '=' and a value without line "
                            "breaks");
    text_ += "# " + k + "=" + v + "\n";
  }
  text_ += header(target);
}

std::string TrainingLog::header(const std::string& target) {
  const std::string unit = unit_from_name(target);
  return "epoch,train_loss,val_loss," +
         (unit.empty() ? std::string("val_rmse") : "val_rmse_" + unit) + ",lr,elapsed_s,best\n";
}

std::string TrainingLog::row(const EpochProgress& e) {
  char line[256];
  std::snprintf(line, sizeof line, "%d,%.9g,%.9g,%.9g,%.6g,%.3f,%d\n", e.epoch, e.train_loss,
                e.val_loss, e.val_rmse, e.lr, e.elapsed_s, e.best ? 1 : 0);
  return line;
}

void TrainingLog::append(const EpochProgress& e) { text_ += row(e); }

void TrainingLog::write(const std::string& path) const { write_output(path, text_); }

std::unique_ptr<ModelEstimator> train_estimator(EstimatorKind kind, const Dataset& train_data,
                                                const TrainSettings& settings,
                                                TrainSummary* summary) {
  settings.validate();
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<ModelEstimator> model;
  if (kind == EstimatorKind::kLinear) {
    check(!settings.init, "init",
          "a linear model has no weights to start from (least squares fits in one step): refit "
          "it without init");
    ModelInfo info =
        detail::make_info("linear", settings.inputs, settings.targets, settings.filter_window, 1);
    detail::fit_input_range(train_data, settings.inputs, settings.range_margin, info.preprocessing);
    info.sample_period_s = train_data.sample_period_s();
    auto fitted = LinearEstimator::fit(train_data, std::move(info));
    // The fit's RMSE on its own rows (first target): the figure a linear model has in place
    // of a validation RMSE (there is no split).
    TrainSummary sum;
    sum.kind = kind;
    sum.rows = train_data.rows();
    sum.runs = train_data.runs().size();
    sum.method = "least squares (column-pivoting QR), one fit per target";
    const std::string& target = settings.targets.front();
    sum.fit_rmse = rmse(fitted->predict_targets(train_data).front(), train_data.numeric(target));
    ModelInfo with_record = fitted->info();
    with_record.training = model_file::training_record(sum, nullptr, unit_from_name(target));
    model = std::make_unique<LinearEstimator>(std::move(with_record), fitted->coefficients(),
                                              fitted->intercept());
    if (summary != nullptr) *summary = sum;
  } else {
    model = detail::train_neural(kind, train_data, settings, summary);
  }
  if (summary != nullptr) {
    summary->elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (kind == EstimatorKind::kLinear) summary->windows = train_data.rows();
  }
  return model;
}

}  // namespace pamctl

namespace pamctl {

Dataset read_rig_logs(const std::vector<std::string>& paths,
                      const std::vector<std::string>& columns,
                      std::vector<std::size_t>* rows_per_file, int command_shift_rows) {
  const bool commands = std::find(columns.begin(), columns.end(), col::kCommand) != columns.end();
  if (paths.empty()) throw DataError("no data file given");
  if (rows_per_file != nullptr) rows_per_file->clear();
  Dataset out;
  std::vector<std::string> numeric = {col::kTime};
  for (const auto& c : columns)
    if (std::find(numeric.begin(), numeric.end(), c) == numeric.end()) numeric.push_back(c);
  // load_n is kept for per-load scores where every file has it.
  std::vector<Dataset> parts;
  bool all_have_load = true, all_have_pattern = true;
  for (const auto& path : paths) {
    RigLogReadOptions options;
    options.required = columns;
    parts.push_back(read_rig_log(path, options));
    if (rows_per_file != nullptr) rows_per_file->push_back(parts.back().rows());
    if (commands) (void)align_commands(parts.back(), path, command_shift_rows);
    all_have_load = all_have_load && parts.back().has_numeric(col::kLoad);
    all_have_pattern = all_have_pattern && parts.back().has_text(col::kPattern);
  }
  if (all_have_load && std::find(numeric.begin(), numeric.end(), col::kLoad) == numeric.end())
    numeric.push_back(col::kLoad);
  std::vector<std::vector<double>> num(numeric.size());
  std::vector<double> run_ids;
  std::vector<std::string> patterns;
  double next_run = 0.0;
  for (const Dataset& d : parts) {
    for (std::size_t j = 0; j < numeric.size(); ++j) {
      const auto& v = d.numeric(numeric[j]);
      num[j].insert(num[j].end(), v.begin(), v.end());
    }
    // Each run of each file gets a fresh id, in order.
    for (const RunRange& run : d.runs()) {
      run_ids.insert(run_ids.end(), run.size(), next_run);
      next_run += 1.0;
    }
    if (all_have_pattern) {
      const auto& p = d.text(col::kPattern);
      patterns.insert(patterns.end(), p.begin(), p.end());
    }
  }
  for (std::size_t j = 0; j < numeric.size(); ++j) out.set_numeric(numeric[j], std::move(num[j]));
  out.set_numeric(col::kRun, std::move(run_ids));
  if (all_have_pattern) out.set_text(col::kPattern, std::move(patterns));
  out.metadata = parts.front().metadata;
  return out;
}

}  // namespace pamctl
