// `pamctl predict`: runs a model file over a rig log and writes it back with estimate columns.

#include <algorithm>
#include <memory>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>
#include <string>
#include <vector>

#include "tool.hpp"

namespace pamctl::tool {
namespace {

struct PredictArgs {
  std::string model;
  std::string data;
  std::string out;
};

// Reads `path` requiring the model's inputs; a missing column names the model that needs it.
Dataset read_for_model(const std::string& path, const Estimator& model,
                       const std::string& model_path, std::vector<std::string> required) {
  RigLogReadOptions options;
  options.required = std::move(required);
  try {
    return read_rig_log(path, options);
  } catch (const DataError& e) {
    const auto inputs = model.input_names();
    const bool is_input = std::find(inputs.begin(), inputs.end(), e.column()) != inputs.end();
    const std::string what = e.what();
    if (is_input && what.find("missing") != std::string::npos)
      throw DataError(path, e.line(), e.column(),
                      "the model " + model_path + " needs input column '" + e.column() +
                          "', which this file lacks" + found_columns(what));
    throw;
  }
}

void run_predict(const PredictArgs& a) {
  check_input_file("--model", a.model);
  check_input_file("--data", a.data);
  check_outputs({{"--out", a.out}}, {{"--model", a.model}, {"--data", a.data}});
  const auto model = load_estimator(a.model);
  Dataset data = read_for_model(a.data, *model, a.model, model->input_names());
  const auto targets = model->target_names();
  warn_rows_out_of_range("predict", a.model, *model, data);  // same wording as evaluate
  warn_slower_than_trained("predict", a.model, *model, data.sample_period_s(), "the data");
  auto estimates = model->predict_targets(data);
  for (std::size_t t = 0; t < targets.size(); ++t)
    data.set_numeric(estimate_column_name(targets[t]), std::move(estimates[t]));
  set_provenance_metadata(
      data.metadata,
      provenance({describe_input(a.model, "model"),
                  describe_input(a.data, "data", static_cast<long long>(data.rows()))}));
  write_rig_log(a.out, data);
  std::fprintf(stderr, "predict: wrote %s (%zu rows, %s)\n", a.out.c_str(), data.rows(),
               std::string(model->kind()).c_str());
}

void setup_predict(CLI::App& app) {
  auto a = std::make_shared<PredictArgs>();
  CLI::App* c = app.add_subcommand("predict", "Add the estimates of a model to a rig log");
  c->add_option("--model", a->model, "model file (JSON)")->required();
  c->add_option("--data", a->data, "rig log to estimate")->required();
  c->add_option("--out", a->out,
                "rig log to write, with a <target>_est column per target ('-': standard output)")
      ->required();
  c->footer(
      "Rows whose inputs leave the model's plausible range (input_range) are extrapolated\n"
      "(a stream refuses them); stderr then says how many, as pamctl evaluate does.");
  c->callback([a] { run_predict(*a); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("predict", pamctl::tool::setup_predict)
