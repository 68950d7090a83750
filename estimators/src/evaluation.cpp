#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <pamctl/error.hpp>
#include <pamctl/estimators/evaluation.hpp>
#include <pamctl/estimators/model_estimator.hpp>

namespace pamctl {
namespace {

struct Acc {
  double sum2 = 0.0;
  std::size_t n = 0;
  void add(double e) {
    sum2 += e * e;
    ++n;
  }
  double rmse() const { return n > 0 ? std::sqrt(sum2 / static_cast<double>(n)) : std::nan(""); }
};

// Groups in the order the paper's tables use, then the rest as they first appear.
std::vector<GroupRmse> ordered(const std::vector<std::string>& order,
                               const std::map<std::string, Acc>& acc) {
  static const char* kPaperOrder[] = {"step", "triangle", "random", "manual"};
  std::vector<std::string> names;
  for (const char* p : kPaperOrder)
    if (acc.count(p)) names.emplace_back(p);
  for (const auto& g : order)
    if (std::find(names.begin(), names.end(), g) == names.end()) names.push_back(g);
  std::vector<GroupRmse> out;
  for (const auto& g : names) out.push_back(GroupRmse{g, acc.at(g).rmse(), acc.at(g).n});
  return out;
}

}  // namespace

double rmse(const std::vector<double>& estimate, const std::vector<double>& truth) {
  Acc a;
  const std::size_t n = std::min(estimate.size(), truth.size());
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(estimate[i]) && std::isfinite(truth[i])) a.add(estimate[i] - truth[i]);
  return a.rmse();
}

Evaluation evaluate(const Estimator& estimator, const Dataset& data) {
  Evaluation ev;
  ev.kind = std::string(estimator.kind());
  ev.excluded_per_run = estimator.lookback() > 0 ? estimator.lookback() - 1 : 0;
  const std::vector<std::string> targets = estimator.target_names();
  for (const auto& t : targets)
    if (!data.has_numeric(t))
      throw DataError("", 0, t, "the model's target column is missing from the data");
  const auto estimates = estimator.predict_targets(data);
  const auto runs = data.runs();
  ev.runs = runs.size();
  const bool by_pattern = data.has_text(col::kPattern);
  const bool has_load = data.has_numeric(col::kLoad);
  // Each run's load label: its mean load rounded to 0.1 N.
  std::vector<std::string> load_label(runs.size());
  if (has_load) {
    const auto& load = data.numeric(col::kLoad);
    for (std::size_t k = 0; k < runs.size(); ++k) {
      Acc mean;
      double sum = 0.0;
      for (std::size_t r = runs[k].begin; r < runs[k].end; ++r)
        if (std::isfinite(load[r])) {
          sum += load[r];
          ++mean.n;
        }
      if (mean.n == 0) continue;
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.1f", sum / static_cast<double>(mean.n));
      load_label[k] = buf;
    }
  }
  for (std::size_t t = 0; t < targets.size(); ++t) {
    TargetEvaluation te;
    te.name = targets[t];
    te.unit = unit_from_name(targets[t]);
    te.group_column = by_pattern ? col::kPattern : col::kRun;
    const auto& truth = data.numeric(targets[t]);
    const auto& est = estimates[t];
    Acc all;
    std::map<std::string, Acc> groups, loads;
    std::vector<std::string> group_order, load_order;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const RunRange& run = runs[k];
      const std::string group = by_pattern ? run.pattern : std::to_string(run.run);
      for (std::size_t r = run.begin + ev.excluded_per_run; r < run.end; ++r) {
        if (!std::isfinite(truth[r]) || !std::isfinite(est[r])) continue;
        const double e = est[r] - truth[r];
        all.add(e);
        if (!groups.count(group)) group_order.push_back(group);
        groups[group].add(e);
        if (!load_label[k].empty()) {
          if (!loads.count(load_label[k])) load_order.push_back(load_label[k]);
          loads[load_label[k]].add(e);
        }
      }
    }
    te.rmse = all.rmse();
    te.rows = all.n;
    te.by_group = ordered(group_order, groups);
    std::sort(load_order.begin(), load_order.end(), [](const std::string& a, const std::string& b) {
      return std::stod(a) < std::stod(b);
    });
    for (const auto& l : load_order)
      te.by_load.push_back(GroupRmse{l, loads[l].rmse(), loads[l].n});
    ev.targets.push_back(std::move(te));
  }
  return ev;
}

}  // namespace pamctl
