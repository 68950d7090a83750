// The trained estimators (linear, MLP, LSTM), their training with the same options as
// `pamctl train`, model files and evaluation. Training and evaluation release the GIL.
#include <pamctl/error.hpp>
#include <pamctl/estimators/evaluation.hpp>
#include <pamctl/estimators/linear_estimator.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>

#include <Python.h>

#include <atomic>
#include <cstdio>
#include <optional>

#include "common.hpp"

namespace pamctl::python {
namespace {

/// What train_estimator() returns besides the model: the C++ summary plus every epoch.
struct TrainReport {
  TrainSummary summary;
  std::vector<EpochProgress> history;
  std::string target;  // first target column, names the RMSE column of the log
};

py::dict history_dict(const TrainReport& r) {
  const std::size_t n = r.history.size();
  std::vector<double> epoch(n), train(n), val(n), rmse(n), lr(n), elapsed(n);
  py::array_t<bool> best(static_cast<py::ssize_t>(n));
  auto b = best.mutable_unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) {
    const EpochProgress& e = r.history[i];
    epoch[i] = e.epoch;
    train[i] = e.train_loss;
    val[i] = e.val_loss;
    rmse[i] = e.val_rmse;
    lr[i] = e.lr;
    elapsed[i] = e.elapsed_s;
    b(static_cast<py::ssize_t>(i)) = e.best;
  }
  py::dict d;
  d["epoch"] = to_numpy(std::move(epoch));
  d["train_loss"] = to_numpy(std::move(train));
  d["val_loss"] = to_numpy(std::move(val));
  d["val_rmse"] = to_numpy(std::move(rmse));
  d["lr"] = to_numpy(std::move(lr));
  d["elapsed_s"] = to_numpy(std::move(elapsed));
  d["best"] = best;
  return d;
}

// The training log read by pamctl.plot.training, the same file `pamctl train --log` writes.
std::string history_csv(const TrainReport& r) {
  TrainingLog log(r.target);
  for (const EpochProgress& e : r.history) log.append(e);
  return log.text();
}

EstimatorKind to_kind(const py::object& k) {
  if (py::isinstance<py::str>(k)) return parse_estimator_kind(k.cast<std::string>());
  return k.cast<EstimatorKind>();
}

template <class T>
void set_if(std::optional<T>& opt, T& field) {
  if (opt) field = *opt;
}

// The overrides of `pamctl train` (src/tool/cmd_train.cpp), applied the same way.
TrainSettings settings_for(const py::object& base, const std::string& preset,
                           std::optional<int> epochs, std::optional<int> batch,
                           std::optional<double> lr, std::optional<int> hidden,
                           std::optional<int> layers, std::optional<std::size_t> lookback,
                           std::optional<std::size_t> filter, std::optional<double> val_split,
                           std::optional<int> patience, std::optional<std::uint64_t> seed,
                           std::optional<int> threads,
                           std::optional<std::vector<std::string>> inputs,
                           std::optional<std::vector<std::string>> targets,
                           std::shared_ptr<const ModelEstimator> init) {
  TrainSettings s;
  if (!base.is_none()) {
    s = base.cast<TrainSettings>();
  } else if (preset == "paper") {
    s = TrainSettings::paper();
  } else if (preset == "fast") {
    s = TrainSettings::fast();
  } else {
    throw ConfigError("preset", "expected 'paper' or 'fast', found '" + preset + "'");
  }
  // Fine-tuning: the model's architecture first, so that only a given override can differ.
  if (init) s.take_architecture_from(*init);
  s.init = init;
  set_if(inputs, s.inputs);
  set_if(targets, s.targets);
  set_if(epochs, s.epochs);
  set_if(batch, s.batch);
  if (lr) {
    s.lr = *lr;
    if (s.lr_min > s.lr) s.lr_min = s.lr;
  }
  if (layers) {
    if (*layers < 1) throw ConfigError("layers", "expected >= 1, got " + std::to_string(*layers));
    s.hidden.resize(static_cast<std::size_t>(*layers), s.hidden.empty() ? 1 : s.hidden.back());
  }
  if (hidden)
    for (int& h : s.hidden) h = *hidden;
  set_if(lookback, s.lookback);
  set_if(filter, s.filter_window);
  set_if(val_split, s.val_split);
  set_if(patience, s.patience);
  set_if(seed, s.seed);
  set_if(threads, s.threads);
  s.validate();
  return s;
}

py::dict evaluation_dict(const Evaluation& ev) {
  py::dict d;
  d["kind"] = ev.kind;
  d["excluded_per_run"] = ev.excluded_per_run;
  d["runs"] = ev.runs;
  py::list targets;
  for (const TargetEvaluation& t : ev.targets) {
    py::dict td;
    td["name"] = t.name;
    td["unit"] = t.unit;
    td["rmse"] = t.rmse;
    td["rows"] = t.rows;
    td["group_column"] = t.group_column;
    py::dict groups, loads;
    for (const GroupRmse& g : t.by_group) groups[py::str(g.group)] = g.rmse;
    for (const GroupRmse& g : t.by_load) loads[py::str(g.group)] = g.rmse;
    td["by_group"] = groups;
    td["by_load"] = loads;
    targets.append(td);
  }
  d["targets"] = targets;
  return d;
}

// Python sees the most derived registered class; NeuralEstimator is not public, so a
// neural model shows as ModelEstimator (with .info) rather than the bare Estimator.
py::object as_python(std::shared_ptr<Estimator> e) {
  if (auto m = std::dynamic_pointer_cast<ModelEstimator>(e)) return py::cast(m);
  return py::cast(e);
}

}  // namespace

void bind_training(py::module_& m) {
  py::enum_<EstimatorKind>(m, "EstimatorKind")
      .value("LINEAR", EstimatorKind::kLinear, "multiple linear regression (Eq. 2)")
      .value("MLP", EstimatorKind::kMlp, "multilayer perceptron, no lookback")
      .value("LSTM", EstimatorKind::kLstm, "LSTM network on a lookback window (Fig. 7)");
  py::enum_<LrSchedule>(m, "LrSchedule")
      .value("CONSTANT", LrSchedule::kConstant)
      .value("COSINE", LrSchedule::kCosine)
      .value("PLATEAU", LrSchedule::kPlateau);

  def_fields(
      py::class_<TrainSettings>(m, "TrainSettings",
                                "Settings of train_estimator(); paper() is Table 1, fast() trains "
                                "in minutes on two cores."))
      .def(py::init<>())
      .def_static("paper", &TrainSettings::paper)
      .def_static("fast", &TrainSettings::fast)
      .def("validate", &TrainSettings::validate,
           "Raises ConfigError naming the field and its allowed range.");

  py::class_<TrainReport> report(m, "TrainSummary",
                                 "What train_estimator() reports: the C++ TrainSummary fields "
                                 "and `history`, every epoch as numpy arrays.");
  def_fields_readonly(report, &TrainReport::summary)
      .def_property_readonly("history", &history_dict,
                             "{epoch, train_loss, val_loss, val_rmse, lr, elapsed_s, best}: "
                             "arrays with one entry per epoch (empty for linear).")
      .def(
          "write_log",
          [](const TrainReport& r, const std::string& path) { write_output(path, history_csv(r)); },
          py::arg("path"),
          "Writes the history as CSV (epoch, train_loss, val_loss, val_rmse_<unit>, lr, "
          "elapsed_s, best), the training log `python3 -m pamctl.plot training` reads.");

  def_fields(
      py::class_<SensorCheckSettings>(
          m, "SensorCheckSettings",
          "Streaming plausibility checks of a trained estimator: the learned input range and the "
          "frozen-sensor detector (statuses OUT_OF_RANGE, SENSOR_FROZEN)."))
      .def(py::init<>())
      .def("validate", &SensorCheckSettings::validate);

  py::class_<ModelEstimator, Estimator, std::shared_ptr<ModelEstimator>>(
      m, "ModelEstimator", "A trained estimator (linear, MLP or LSTM) from a model file.")
      .def_property_readonly(
          "info",
          [](const ModelEstimator& e) {
            const ModelInfo& i = e.info();
            py::dict d;
            std::vector<std::string> in, out;
            for (const auto& s : i.inputs) in.push_back(s.name);
            for (const auto& s : i.targets) out.push_back(s.name);
            d["kind"] = i.kind;
            d["inputs"] = in;
            d["targets"] = out;
            d["lookback"] = i.lookback;
            d["filter_window"] = i.preprocessing.filter_window;
            py::dict training;
            for (const auto& [k, v] : i.training) training[py::str(k)] = v;
            d["training"] = training;
            // Where the file came from (None when not recorded).
            const Provenance& p = i.provenance;
            if (p.empty()) {
              d["provenance"] = py::none();
            } else {
              py::list inputs;
              for (const auto& in : p.inputs)
                inputs.append(py::dict(py::arg("path") = in.path, py::arg("role") = in.role,
                                       py::arg("bytes") = in.bytes, py::arg("rows") = in.rows));
              d["provenance"] = py::dict(py::arg("pamctl_version") = p.pamctl_version,
                                         py::arg("command") = p.command, py::arg("inputs") = inputs,
                                         py::arg("created_utc") = p.created_utc);
            }
            return d;
          })
      .def("set_threads", &ModelEstimator::set_threads, py::arg("threads"),
           "Worker threads of the batch predict() (default 2).")
      .def_property_readonly(
          "input_range",
          [](const ModelEstimator& e) {
            const Preprocessing& p = e.info().preprocessing;
            return py::make_tuple(to_numpy(std::vector<double>(p.input_min)),
                                  to_numpy(std::vector<double>(p.input_max)));
          },
          "(min, max) arrays of the plausible raw inputs, in input order (empty: unchecked).")
      .def("set_sensor_checks", &ModelEstimator::set_sensor_checks, py::arg("settings"),
           "Sets the streaming range and frozen-sensor checks (ConfigError if invalid).")
      .def_property_readonly("sensor_checks", &ModelEstimator::sensor_checks)
      .def("rows_out_of_range", &ModelEstimator::rows_out_of_range, py::arg("data"),
           "Rows of `data` with a finite input outside input_range (a stream refuses them).");

  py::class_<LinearEstimator, ModelEstimator, std::shared_ptr<LinearEstimator>>(
      m, "LinearEstimator", "Multiple linear regression l = a s + b p + c (Eq. 2).")
      .def_property_readonly(
          "coefficients",
          [](const LinearEstimator& e) {
            const Eigen::MatrixXd& c = e.coefficients();
            py::array_t<double> a({c.rows(), c.cols()});
            auto v = a.mutable_unchecked<2>();
            for (Eigen::Index i = 0; i < c.rows(); ++i)
              for (Eigen::Index j = 0; j < c.cols(); ++j) v(i, j) = c(i, j);
            return a;
          },
          "(targets, inputs) coefficients in physical units.")
      .def_property_readonly(
          "intercept",
          [](const LinearEstimator& e) {
            const Eigen::VectorXd& c = e.intercept();
            return to_numpy(std::vector<double>(c.data(), c.data() + c.size()));
          },
          "One intercept per target, physical units.");

  m.def(
      "train_estimator",
      [](const py::object& kind, const Dataset& data, const py::object& settings,
         const std::string& preset, std::optional<int> epochs, std::optional<int> batch,
         std::optional<double> lr, std::optional<int> hidden, std::optional<int> layers,
         std::optional<std::size_t> lookback, std::optional<std::size_t> filter,
         std::optional<double> val_split, std::optional<int> patience,
         std::optional<std::uint64_t> seed, std::optional<int> threads,
         std::optional<std::vector<std::string>> inputs,
         std::optional<std::vector<std::string>> targets, const py::object& on_epoch,
         const py::object& log, std::shared_ptr<ModelEstimator> init) {
        TrainSettings s =
            settings_for(settings, preset, epochs, batch, lr, hidden, layers, lookback, filter,
                         val_split, patience, seed, threads, inputs, targets, init);
        const EstimatorKind k = to_kind(kind);
        auto report = std::make_unique<TrainReport>();
        report->target = s.targets.empty() ? std::string() : s.targets.front();
        std::atomic<bool> stop{false};
        s.stop = &stop;
        PendingError::clear();
        TrainReport* rep = report.get();
        // Every epoch: record it, then (with the GIL) check for Ctrl-C and call the user's
        // callback; an exception in either stops training after the current batch.
        s.on_epoch = [rep, &stop, &on_epoch](const EpochProgress& e) {
          rep->history.push_back(e);
          py::gil_scoped_acquire gil;
          try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (!on_epoch.is_none())
              on_epoch(py::dict(py::arg("epoch") = e.epoch, py::arg("epochs") = e.epochs,
                                py::arg("train_loss") = e.train_loss,
                                py::arg("val_loss") = e.val_loss, py::arg("val_rmse") = e.val_rmse,
                                py::arg("elapsed_s") = e.elapsed_s, py::arg("lr") = e.lr,
                                py::arg("best") = e.best));
          } catch (...) {
            PendingError::store_current();
            stop.store(true);
          }
        };
        std::unique_ptr<ModelEstimator> model;
        {
          py::gil_scoped_release release;
          model = train_estimator(k, data, s, &rep->summary);
        }
        PendingError::rethrow_if_any();
        if (!log.is_none()) write_output(log.cast<std::string>(), history_csv(*rep));
        return py::make_tuple(std::shared_ptr<ModelEstimator>(std::move(model)), std::move(report));
      },
      py::arg("kind"), py::arg("data"), py::arg("settings") = py::none(), py::kw_only(),
      py::arg("preset") = "paper", py::arg("epochs") = py::none(), py::arg("batch") = py::none(),
      py::arg("lr") = py::none(), py::arg("hidden") = py::none(), py::arg("layers") = py::none(),
      py::arg("lookback") = py::none(), py::arg("filter") = py::none(),
      py::arg("val_split") = py::none(), py::arg("patience") = py::none(),
      py::arg("seed") = py::none(), py::arg("threads") = py::none(), py::arg("inputs") = py::none(),
      py::arg("targets") = py::none(), py::arg("on_epoch") = py::none(),
      py::arg("log") = py::none(), py::arg("init") = py::none(),
      "Trains an estimator ('linear'|'mlp'|'lstm' or EstimatorKind) on a Dataset, with the "
      "options of `pamctl train`: preset 'paper' (Table 1) or 'fast', then the overrides "
      "(epochs, batch, lr, hidden = units per layer, layers, lookback, filter, val_split, "
      "patience, seed, threads, inputs, targets); or a TrainSettings. The GIL is released; "
      "on_epoch(dict) is called after each epoch, and Ctrl-C or an exception there stops "
      "training. `log` writes the training log CSV. `init` (a trained MLP or LSTM) fine-tunes it: "
      "its architecture and normalisation are kept, the start counts as epoch 0 (epochs=0 "
      "scores it only); see `pamctl train --init`. Returns (model, TrainSummary).");

  m.def(
      "load_estimator", [](const std::string& path) { return as_python(load_estimator(path)); },
      py::arg("path"),
      "Loads any model file (linear, mlp, lstm, truth); ModelError names the file and field.");
  m.def(
      "parse_estimator",
      [](const std::string& text, const std::string& name) {
        return as_python(parse_estimator(text, name));
      },
      py::arg("text"), py::arg("name") = "<string>", "Loads a model from JSON text.");
  m.def(
      "read_rig_logs",
      [](const std::vector<std::string>& paths, const std::vector<std::string>& columns) {
        return read_rig_logs(paths, columns);
      },
      py::arg("paths"), py::arg("columns"),
      "Reads rig logs for training or scoring (runs of different files never merge).");
  m.def(
      "evaluate",
      [](const Estimator& e, const Dataset& data) {
        Evaluation ev;
        {
          py::gil_scoped_release release;
          ev = evaluate(e, data);
        }
        return evaluation_dict(ev);
      },
      py::arg("estimator"), py::arg("data"),
      "RMSE (Eq. 3) overall, per pattern and per load, as `pamctl evaluate` computes it: "
      "{kind, excluded_per_run, runs, targets: [{name, unit, rmse, rows, by_group, "
      "by_load}]}.");
  m.def("rmse", &pamctl::rmse, py::arg("estimate"), py::arg("truth"),
        "Root mean square error (Eq. 3) over the rows where both are finite.");
}

}  // namespace pamctl::python
