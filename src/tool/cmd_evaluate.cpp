// `pamctl evaluate`: RMSE (paper Eq. 3) of one or more models on rig logs, shaped like the
// paper's Table 2 (text) or as JSON.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <pamctl/estimators/evaluation.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <string>
#include <vector>

#include "tool.hpp"

namespace pamctl::tool {

void warn_rows_out_of_range(const char* command, const std::string& model_path,
                            const Estimator& model, const Dataset& data) {
  const auto* trained = dynamic_cast<const ModelEstimator*>(&model);
  if (trained == nullptr) return;
  const std::size_t out = trained->rows_out_of_range(data);
  if (out > 0)
    std::fprintf(stderr,
                 "%s: warning: %s: %zu of %zu rows have an input outside the model's plausible "
                 "range (input_range): the model extrapolates there (a stream would refuse them as "
                 "out_of_range)\n",
                 command, model_path.c_str(), out, data.rows());
}

void warn_slower_than_trained(const char* command, const std::string& model_path,
                              const Estimator& model, double data_period_s, const char* what) {
  const auto* trained = dynamic_cast<const ModelEstimator*>(&model);
  if (trained == nullptr) return;
  const double period = trained->info().sample_period_s;
  if (std::isfinite(period) && std::isfinite(data_period_s) && data_period_s > 1.5 * period)
    std::fprintf(stderr,
                 "%s: warning: %s was trained on samples every %g s and %s gives one every %g "
                 "s: its lookback and filter span %g times the time they were trained on\n",
                 command, model_path.c_str(), period, what, data_period_s, data_period_s / period);
}

namespace {

struct EvaluateArgs {
  std::vector<std::string> models;
  std::vector<std::string> data;
  std::string format = "text";
};

std::string cell(double v) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string title_case(std::string s) {
  if (s == "triangle") return "Triangle Wave";
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

// The JSON key suffix of a target's unit: "rmse_mm" for length_mm.
std::string rmse_key(const std::string& target) {
  const std::string unit = unit_from_name(target);
  if (unit.empty()) return "rmse";
  return "rmse" + target.substr(target.rfind('_'));
}

nlohmann::json to_json(const Evaluation& ev, const std::string& model_path) {
  nlohmann::json j;
  j["model"] = model_path;
  j["kind"] = ev.kind;
  j["runs"] = ev.runs;
  j["excluded_per_run"] = ev.excluded_per_run;
  nlohmann::json targets = nlohmann::json::array();
  for (const auto& t : ev.targets) {
    nlohmann::json groups = nlohmann::json::object();
    for (const auto& g : t.by_group) groups[g.group] = g.rmse;
    groups["all"] = t.rmse;
    nlohmann::json loads = nlohmann::json::object();
    for (const auto& g : t.by_load) loads[g.group] = g.rmse;
    targets.push_back({{"name", t.name},
                       {"unit", t.unit},
                       {"group_column", t.group_column},
                       {"rmse", groups},
                       {"by_load", loads},
                       {"rows", t.rows}});
  }
  const auto& first = ev.targets.front();
  j[rmse_key(first.name)] = targets[0]["rmse"];
  j[rmse_key(first.name) + "_by_load"] = targets[0]["by_load"];
  j["rows"] = first.rows;
  j["targets"] = targets;
  return j;
}

void print_table(const std::vector<std::string>& labels, const std::vector<std::string>& headers,
                 const std::vector<std::vector<std::string>>& cells) {
  std::size_t w0 = 6;
  for (const auto& l : labels) w0 = std::max(w0, l.size() + 2);
  std::vector<std::size_t> w;
  for (const auto& h : headers) w.push_back(std::max<std::size_t>(8, h.size() + 3));
  std::printf("%-*s", static_cast<int>(w0), "Model");
  for (std::size_t k = 0; k < headers.size(); ++k)
    std::printf("%-*s", static_cast<int>(w[k]), headers[k].c_str());
  std::printf("\n");
  for (std::size_t m = 0; m < labels.size(); ++m) {
    std::printf("%-*s", static_cast<int>(w0), labels[m].c_str());
    for (std::size_t k = 0; k < headers.size(); ++k)
      std::printf("%-*s", static_cast<int>(w[k]), cells[m][k].c_str());
    std::printf("\n");
  }
}

void print_text(const std::vector<Evaluation>& evs, const std::vector<std::string>& labels,
                const std::vector<std::string>& data) {
  std::string files;
  for (const auto& d : data) files += (files.empty() ? "" : ", ") + d;
  const std::size_t n_targets = evs.front().targets.size();
  for (std::size_t t = 0; t < n_targets; ++t) {
    const auto& first = evs.front().targets[t];
    const std::string unit = first.unit.empty() ? "" : " [" + first.unit + "]";
    std::printf("RMSE%s of %s on %s (first lookback-1 rows of each run not scored)\n", unit.c_str(),
                first.name.c_str(), files.c_str());
    // Columns: every group any model has, in the first model's order.
    std::vector<std::string> groups;
    for (const auto& ev : evs)
      for (const auto& g : ev.targets[t].by_group)
        if (std::find(groups.begin(), groups.end(), g.group) == groups.end())
          groups.push_back(g.group);
    std::vector<std::string> headers;
    for (const auto& g : groups)
      headers.push_back(first.group_column == "run" ? "run " + g : title_case(g));
    headers.push_back("All");
    headers.push_back("Rows");
    std::vector<std::vector<std::string>> cells;
    for (const auto& ev : evs) {
      std::vector<std::string> row;
      for (const auto& g : groups) {
        double v = std::nan("");
        for (const auto& x : ev.targets[t].by_group)
          if (x.group == g) v = x.rmse;
        row.push_back(cell(v));
      }
      row.push_back(cell(ev.targets[t].rmse));
      row.push_back(std::to_string(ev.targets[t].rows));
      cells.push_back(row);
    }
    print_table(labels, headers, cells);
    std::vector<std::string> loads;
    for (const auto& ev : evs)
      for (const auto& g : ev.targets[t].by_load)
        if (std::find(loads.begin(), loads.end(), g.group) == loads.end()) loads.push_back(g.group);
    if (!loads.empty()) {
      std::printf("\nRMSE%s by load\n", unit.c_str());
      std::vector<std::string> lh;
      for (const auto& l : loads) lh.push_back(l + " N");
      std::vector<std::vector<std::string>> lc;
      for (const auto& ev : evs) {
        std::vector<std::string> row;
        for (const auto& l : loads) {
          double v = std::nan("");
          for (const auto& x : ev.targets[t].by_load)
            if (x.group == l) v = x.rmse;
          row.push_back(cell(v));
        }
        lc.push_back(row);
      }
      print_table(labels, lh, lc);
    }
    if (t + 1 < n_targets) std::printf("\n");
  }
}

void run_evaluate(const EvaluateArgs& a) {
  if (a.format != "text" && a.format != "json") refuse_name("--format", a.format, {"text", "json"});
  for (const auto& path : a.models) check_input_file("--model", path);
  for (const auto& path : a.data) check_input_file("--data", path);
  std::vector<std::unique_ptr<Estimator>> models;
  std::vector<std::string> needed;
  for (const auto& path : a.models) {
    models.push_back(load_estimator(path));
    for (const auto& n : models.back()->input_names()) needed.push_back(n);
    for (const auto& n : models.back()->target_names()) needed.push_back(n);
    if (models.back()->target_names() != models.front()->target_names())
      throw UsageError("models " + a.models.front() + " and " + path +
                       " estimate different targets; evaluate them separately");
  }
  std::sort(needed.begin(), needed.end());
  needed.erase(std::unique(needed.begin(), needed.end()), needed.end());
  Dataset data;
  try {
    data = read_rig_logs(a.data, needed);
  } catch (const DataError& e) {
    const std::string what = e.what();
    if (!e.column().empty() && what.find("missing") != std::string::npos)
      throw DataError(e.file(), e.line(), e.column(),
                      "the model(s) need column '" + e.column() + "', which this file lacks" +
                          found_columns(what));
    throw;
  }
  std::vector<Evaluation> evs;
  std::vector<std::string> labels;
  for (std::size_t m = 0; m < models.size(); ++m) {
    evs.push_back(evaluate(*models[m], data));
    labels.push_back(evs.back().kind);
    // Data unlike the training data (another rig, other loads) is scored on extrapolated
    // estimates where it leaves the model's plausible range: say so rather than hide it.
    warn_rows_out_of_range("evaluate", a.models[m], *models[m], data);
    warn_slower_than_trained("evaluate", a.models[m], *models[m], data.sample_period_s(),
                             "the data");
    std::size_t scored = 0;
    for (const auto& t : evs.back().targets) scored += t.rows;
    if (scored == 0) {
      std::string files;
      for (const auto& d : a.data) files += (files.empty() ? "" : ", ") + d;
      // nothing to score is an input error, not an RMSE of "-"
      throw DataError(a.data.size() == 1 ? a.data.front() : files, 0, "",
                      "no row can be scored for model " + a.models[m] + ": every run is shorter " +
                          "than its lookback (" + std::to_string(evs.back().excluded_per_run + 1) +
                          " rows) or has no finite ground truth");
    }
  }
  // Two models of the same kind are told apart by their file names.
  for (std::size_t m = 0; m < labels.size(); ++m)
    for (std::size_t k = 0; k < labels.size(); ++k)
      if (k != m && evs[k].kind == evs[m].kind) labels[m] = a.models[m];
  if (a.format == "json") {
    // One shape whatever the number of models (docs/cli.md): {"models": [one object each]}.
    nlohmann::json all = nlohmann::json::array();
    for (std::size_t m = 0; m < evs.size(); ++m) all.push_back(to_json(evs[m], a.models[m]));
    std::cout << nlohmann::json{{"models", all}}.dump(2) << "\n";
  } else {
    print_text(evs, labels, a.data);
  }
}

void setup_evaluate(CLI::App& app) {
  auto a = std::make_shared<EvaluateArgs>();
  CLI::App* c = app.add_subcommand("evaluate",
                                   "RMSE (Eq. 3) of models per target, pattern (or run) and load");
  c->add_option("--model", a->models, "model file(s) (repeat to compare in one table)")->required();
  c->add_option("--data", a->data, "rig log(s) with the ground truth")->required();
  c->add_option("--format", a->format,
                "text (Table 2 layout) or json ({\"models\": [...]}, see below)");
  c->footer(
      "Rows whose inputs leave a model's plausible range (input_range in the model file) are\n"
      "extrapolated (a stream refuses them); stderr then says how many: 'evaluate: warning:\n"
      "<model>: N of M rows have an input outside the model's plausible range ...'.\n"
      "--format json prints one shape whatever the number of models, one element per --model\n"
      "in order (an RMSE that cannot be computed is null; <unit> follows the first target):\n"
      "  {\"models\": [{\"model\": FILE, \"kind\": KIND, \"runs\": N, \"excluded_per_run\": N,\n"
      "               \"rows\": N, \"rmse_<unit>\": {\"<pattern or run>\": RMSE, ..., \"all\": "
      "RMSE},\n"
      "               \"rmse_<unit>_by_load\": {\"<load>\": RMSE, ...},\n"
      "               \"targets\": [{\"name\", \"unit\", \"group_column\", \"rmse\", \"by_load\",\n"
      "                            \"rows\"}, ...]}, ...]}");
  c->callback([a] { run_evaluate(*a); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("evaluate", pamctl::tool::setup_evaluate)
