#include <algorithm>
#include <cmath>
#include <cstdio>
#include <pamctl/error.hpp>
#include <pamctl/estimators/neural_estimator.hpp>
#include <utility>

#include "neural_loader.hpp"
#include "training_data.hpp"

namespace pamctl {
namespace {

const char* arch_name(nn::Arch a) { return a == nn::Arch::kLstm ? "lstm" : "mlp"; }

// The architecture block's keys besides NetworkSpec's fields: its type (the kind) and a note.
std::vector<json::FixedKey> architecture_keys(const char* kind) {
  return {{"architecture.type", kind}, {"architecture.output", "last step of the window", true}};
}

std::string schedule_name(LrSchedule s) {
  switch (s) {
    case LrSchedule::kConstant:
      return "constant";
    case LrSchedule::kCosine:
      return "cosine";
    case LrSchedule::kPlateau:
      return "plateau";
  }
  return "constant";
}

// Strips the "<model>: field 'x': " prefix a file-less ModelError carries.
std::string detail_of(const Error& e, const std::string& field) {
  std::string s = e.what();
  const std::string prefix = "<model>: field '" + field + "': ";
  if (s.compare(0, prefix.size(), prefix) == 0) return s.substr(prefix.size());
  return s;
}

// The ModelInfo fine-tuning starts from: the init model's names, filter, lookback and
// normalisation (the network learnt in those units), its input range widened to also hold the
// new data, its sample period (the data must match it).
ModelInfo start_from(const NeuralEstimator& init, const Dataset& data, const TrainSettings& s) {
  ModelInfo info = init.info();
  info.training.clear();
  info.provenance = Provenance{};
  const double period = data.sample_period_s();
  if (std::isfinite(info.sample_period_s) && std::isfinite(period) &&
      std::abs(period / info.sample_period_s - 1.0) > 0.05) {
    char msg[256];
    std::snprintf(msg, sizeof msg,
                  "the data comes every %g s, the init model was trained on samples every %g s "
                  "(its lookback and filter count samples at that rate): resample the data",
                  period, info.sample_period_s);
    throw DataError("", 0, col::kTime, msg);
  }
  if (!std::isfinite(info.sample_period_s)) info.sample_period_s = period;
  Preprocessing& p = info.preprocessing;
  if (!p.input_min.empty()) {
    Preprocessing fresh;
    detail::fit_input_range(data, s.inputs, s.range_margin, fresh);
    for (std::size_t i = 0; i < fresh.input_min.size() && i < p.input_min.size(); ++i) {
      p.input_min[i] = std::min(p.input_min[i], fresh.input_min[i]);
      p.input_max[i] = std::max(p.input_max[i], fresh.input_max[i]);
    }
  }
  return info;
}

// The ModelInfo of a network trained from random weights: normalisation fitted on the filtered
// training inputs and the raw targets `y`, the input range and the sample period of `data`.
ModelInfo fresh_info(bool lstm, const Dataset& data, const TrainSettings& s, std::size_t lookback,
                     const Eigen::MatrixXd& y) {
  ModelInfo info =
      detail::make_info(lstm ? "lstm" : "mlp", s.inputs, s.targets, s.filter_window, lookback);
  info.sample_period_s = data.sample_period_s();
  const Eigen::MatrixXd x = detail::filtered_inputs(data, s.inputs, s.filter_window);
  detail::fit_normalisation(x, info.preprocessing.input_mean, info.preprocessing.input_std);
  detail::fit_normalisation(y, info.preprocessing.target_mean, info.preprocessing.target_std);
  detail::fit_input_range(data, s.inputs, s.range_margin, info.preprocessing);
  return info;
}

// The training windows (count x lookback x inputs) and their normalised targets.
struct Windows {
  std::vector<float> x, y;
  std::size_t count = 0;
};

// Windows through the same pipeline the estimator streams with: training sees exactly what
// inference will see. Rows whose window or target is not finite are left out.
Windows training_windows(const Dataset& data, const TrainSettings& s, const ModelInfo& info,
                         const Eigen::MatrixXd& y, std::size_t lookback) {
  const std::size_t n_in = s.inputs.size(), n_out = s.targets.size();
  Windows w;
  std::vector<double> row(n_in);
  InputPipeline pipeline(info);
  for (const RunRange& run : data.runs()) {
    pipeline.reset();
    for (std::size_t r = run.begin; r < run.end; ++r) {
      const auto rr = static_cast<Eigen::Index>(r);
      for (std::size_t i = 0; i < n_in; ++i) row[i] = data.numeric(s.inputs[i])[r];
      if (!pipeline.push(row.data()) || !y.row(rr).allFinite()) continue;
      w.x.insert(w.x.end(), pipeline.window(), pipeline.window() + lookback * n_in);
      for (std::size_t t = 0; t < n_out; ++t)
        w.y.push_back(static_cast<float>(
            (y(rr, static_cast<Eigen::Index>(t)) - info.preprocessing.target_mean[t]) /
            info.preprocessing.target_std[t]));
    }
  }
  w.count = w.y.size() / n_out;
  if (w.count < 4)
    throw DataError(
        "", 0, s.targets.front(),
        "too few rows with finite inputs and targets to train (" + std::to_string(w.count) + ")");
  return w;
}

// The engine's options from the settings; `scale0`: the first target's std, which turns the
// normalised validation loss into its RMSE for the progress reports.
nn::TrainOptions train_options(const TrainSettings& s, bool fine_tune, double scale0) {
  nn::TrainOptions o;
  copy_same_fields(s, o);  // epochs, batch, lr, Adam, split, patience, lr_min, seed, threads
  o.lr_schedule = schedule_name(s.lr_schedule);
  o.stop = s.stop;
  o.keep_initial = fine_tune;
  if (s.on_epoch) {
    o.on_epoch = [&s, scale0](const nn::EpochReport& e) {
      EpochProgress p;
      p.epoch = e.epoch;
      p.epochs = s.epochs;
      p.train_loss = e.train_loss;
      p.val_loss = e.val_loss;
      p.val_rmse = std::sqrt(e.val_loss) * scale0;
      p.elapsed_s = e.elapsed_s;
      p.lr = e.lr;
      p.best = e.best;
      s.on_epoch(p);
    };
  }
  return o;
}

// What the training did, its record's figures.
TrainSummary summary_of(EstimatorKind kind, const Dataset& data, std::size_t windows,
                        const nn::TrainResult& res, double scale0, bool fine_tuned) {
  TrainSummary sum;
  sum.kind = kind;
  sum.rows = data.rows();
  sum.windows = windows;
  sum.runs = data.runs().size();
  sum.epochs_run = static_cast<int>(res.history.size());
  sum.best_epoch = res.best_epoch;
  sum.best_val_loss = res.best_val_loss;
  sum.best_val_rmse = std::sqrt(res.best_val_loss) * scale0;
  sum.stopped_early = res.stopped_early;
  sum.interrupted = res.interrupted;
  if (fine_tuned) {
    sum.start = "init model (fine-tuned)";
    sum.init_val_rmse = std::sqrt(res.initial_val_loss) * scale0;
  }
  return sum;
}

}  // namespace

NeuralEstimator::NeuralEstimator(ModelInfo info, nn::Network network)
    : ModelEstimator(std::move(info)), net_(std::move(network)), ws_(net_.make_workspace()) {
  const ModelInfo& i = this->info();
  const nn::NetworkSpec& s = net_.spec();
  if (i.kind != arch_name(s.arch))
    throw ModelError(
        "", "kind",
        "\"" + i.kind + "\" does not match the architecture \"" + arch_name(s.arch) + "\"");
  if (static_cast<std::size_t>(s.inputs) != i.inputs.size())
    throw ModelError("", "inputs",
                     "the network takes " + std::to_string(s.inputs) + " inputs, the file names " +
                         std::to_string(i.inputs.size()));
  if (static_cast<std::size_t>(s.outputs) != i.targets.size())
    throw ModelError("", "targets",
                     "the network has " + std::to_string(s.outputs) + " outputs, the file names " +
                         std::to_string(i.targets.size()));
  if (static_cast<std::size_t>(s.lookback) != i.lookback)
    throw ModelError("", "lookback", "the network's lookback is " + std::to_string(s.lookback));
}

void NeuralEstimator::infer(const float* window, float* out) noexcept {
  net_.infer(window, out, *ws_);
}

void NeuralEstimator::infer_batch(const float* windows, std::size_t count, float* out,
                                  int threads) const {
  net_.infer_batch(windows, count, out, threads);
}

void NeuralEstimator::save(const std::string& path) const {
  model_file::Json header = model_file::info_to_json(info());
  const nn::NetworkSpec& s = net_.spec();
  json::write_fields(s, header, architecture_keys(arch_name(s.arch)));
  std::vector<model_file::TensorData> tensors;
  for (auto& t : net_.parameters())
    tensors.push_back({std::move(t.name), std::move(t.shape), std::move(t.values)});
  model_file::write_model(path, header, tensors);
}

namespace detail {

std::unique_ptr<Estimator> load_neural(const model_file::Json& doc, const model_file::Reader& r) {
  ModelInfo info = model_file::info_from_json(doc, r);
  nn::NetworkSpec spec;
  spec.arch = info.kind == "lstm" ? nn::Arch::kLstm : nn::Arch::kMlp;
  spec.inputs = static_cast<int>(info.inputs.size());
  spec.outputs = static_cast<int>(info.targets.size());
  spec.lookback = static_cast<int>(info.lookback);
  json::read_fields(r, doc, spec, 0, architecture_keys(info.kind.c_str()));
  validate_file_fields(spec, r.file());  // sizes, lookback, batchnorm_eps
  try {
    spec.validate();
  } catch (const ConfigError& e) {
    std::string field = e.field();
    if (field.rfind("NetworkSpec.", 0) == 0) field = field.substr(12);
    r.fail("architecture." + field, e.what());
  }
  std::vector<nn::Tensor> tensors;
  const int units = spec.hidden.back();
  for (auto& t : model_file::tensors_from_json(doc, r)) {
    // A Keras PReLU after a sequence layer has one row of slopes per time step; only the last
    // step reaches the output, so its row is the one used (the file keeps all of them).
    if (t.name == "prelu.alpha" && t.shape.size() == 2 && t.shape[1] == units) {
      if (t.shape[0] != 1 && t.shape[0] != spec.lookback)
        r.fail("weights.prelu.alpha.shape",
               "expected [" + std::to_string(units) + "], [1, " + std::to_string(units) +
                   "] or [lookback=" + std::to_string(spec.lookback) + ", " +
                   std::to_string(units) + "], found [" + std::to_string(t.shape[0]) + ", " +
                   std::to_string(t.shape[1]) + "]");
      const auto last = static_cast<std::size_t>(t.shape[0] - 1) * static_cast<std::size_t>(units);
      t.values.erase(t.values.begin(), t.values.begin() + static_cast<std::ptrdiff_t>(last));
      t.shape = {units};
    }
    tensors.push_back({std::move(t.name), std::move(t.shape), std::move(t.values)});
  }
  nn::Network net(spec, 0);
  try {
    net.set_parameters(tensors);
  } catch (const ModelError& e) {
    r.fail("weights." + e.field(), detail_of(e, e.field()));
  }
  auto est = std::make_unique<NeuralEstimator>(std::move(info), std::move(net));
  return est;
}

std::unique_ptr<ModelEstimator> train_neural(EstimatorKind kind, const Dataset& data,
                                             const TrainSettings& s, TrainSummary* summary) {
  const bool lstm = kind == EstimatorKind::kLstm;
  const std::size_t lookback = lstm ? s.lookback : 1;
  const auto* init = dynamic_cast<const NeuralEstimator*>(s.init.get());
  if (s.init && (init == nullptr || s.init->info().kind != to_string(kind)))
    throw ConfigError("TrainSettings.init", "the init model's kind is " + s.init->info().kind +
                                                "; fine-tuning keeps the kind, asked for " +
                                                to_string(kind));
  const Eigen::MatrixXd y = columns(data, s.targets);
  ModelInfo info =
      init != nullptr ? start_from(*init, data, s) : fresh_info(lstm, data, s, lookback, y);
  info.validate();
  const Windows w = training_windows(data, s, info, y, lookback);

  nn::NetworkSpec spec;
  spec.arch = lstm ? nn::Arch::kLstm : nn::Arch::kMlp;
  spec.inputs = static_cast<int>(s.inputs.size());
  spec.outputs = static_cast<int>(s.targets.size());
  spec.hidden = s.hidden;
  spec.lookback = static_cast<int>(lookback);
  spec.batchnorm = s.batchnorm;
  spec.prelu = s.prelu;
  nn::Network net = init != nullptr ? init->network() : nn::Network(spec, s.seed);

  const double scale0 = info.preprocessing.target_std[0];
  const nn::TrainOptions o = train_options(s, init != nullptr, scale0);
  const nn::TrainResult res = nn::train(net, w.x.data(), w.y.data(), w.count, o);
  const TrainSummary sum = summary_of(kind, data, w.count, res, scale0, init != nullptr);
  info.training = model_file::training_record(sum, &o, unit_from_name(s.targets.front()));
  if (summary != nullptr) *summary = sum;
  return std::make_unique<NeuralEstimator>(std::move(info), std::move(net));
}

}  // namespace detail
}  // namespace pamctl
