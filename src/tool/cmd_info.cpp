// `pamctl info FILE`: what a model file, plant file, rig config or rig log is (kind, signals,
// training, fit, channels, columns, runs) and where it came from (its provenance), as text or
// JSON. The type is found from the content: a JSON object whose "format" is "pamctl-model",
// "pamctl-plant" or "pamctl-rig", else a rig log.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <pamctl/board/board_plant.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/estimators/linear_estimator.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/neural_estimator.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/provenance.hpp>
#include <pamctl/rig_log.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tool.hpp"

namespace pamctl::tool {
namespace {

using Json = nlohmann::ordered_json;

struct InfoArgs {
  std::string file;
  std::string format = "text";
};

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("info: cannot open '" + path + "' for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError("info: cannot read '" + path + "'");
  return ss.str();
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A JSON number, or null when not finite (unknown).
Json number_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

void line(const std::string& label, const std::string& text) {
  std::printf("  %-14s %s\n", label.c_str(), text.c_str());
}

// ------------------------------------------------------------------------------- provenance

Json provenance_json(const Provenance& p) {
  if (p.empty()) return nullptr;
  return Json::parse(provenance_to_json(p));
}

std::string input_text(const ProvenanceInput& in) {
  std::string t = in.path;
  std::vector<std::string> parts;
  if (!in.role.empty()) parts.push_back(in.role);
  if (in.rows >= 0) parts.push_back(std::to_string(in.rows) + " rows");
  if (in.bytes >= 0) parts.push_back(std::to_string(in.bytes) + " bytes");
  for (std::size_t i = 0; i < parts.size(); ++i) t += (i == 0 ? " (" : ", ") + parts[i];
  return parts.empty() ? t : t + ")";
}

void print_provenance(const Provenance& p) {
  if (p.empty()) {
    line("made by",
         "unknown (no provenance recorded: written by a library call, an import or "
         "an older pamctl)");
    return;
  }
  std::string by = p.command.empty() ? std::string("(no command line)") : p.command;
  std::string when;
  if (!p.pamctl_version.empty()) when = "pamctl " + p.pamctl_version;
  if (!p.created_utc.empty()) when += (when.empty() ? "" : ", ") + p.created_utc;
  line("made by", by + (when.empty() ? "" : "  [" + when + "]"));
  for (const auto& in : p.inputs) line("input", input_text(in));
}

// ------------------------------------------------------------------------------- model files

std::string signals_text(const std::vector<Signal>& v) {
  std::string t;
  for (std::size_t i = 0; i < v.size(); ++i)
    t += (i ? ", " : "") + v[i].name + (v[i].unit.empty() ? "" : " [" + v[i].unit + "]");
  return t;
}

Json signals_json(const std::vector<Signal>& v) {
  Json a = Json::array();
  for (const auto& s : v) a.push_back({{"name", s.name}, {"unit", s.unit}});
  return a;
}

std::size_t parameter_count(const Estimator& e) {
  if (const auto* n = dynamic_cast<const NeuralEstimator*>(&e))
    return n->network().parameter_count();
  if (const auto* l = dynamic_cast<const LinearEstimator*>(&e))
    return static_cast<std::size_t>(l->coefficients().size() + l->intercept().size());
  return 0;
}

std::string architecture_text(const Estimator& e) {
  if (const auto* n = dynamic_cast<const NeuralEstimator*>(&e)) {
    const nn::NetworkSpec& s = n->network().spec();
    std::string t = std::to_string(s.hidden.size()) + " layer(s) of ";
    for (std::size_t i = 0; i < s.hidden.size(); ++i)
      t += (i ? "/" : "") + std::to_string(s.hidden[i]);
    t += " units";
    if (s.batchnorm) t += ", batchnorm";
    if (s.prelu) t += ", prelu";
    return t;
  }
  if (dynamic_cast<const LinearEstimator*>(&e) != nullptr) return "least squares (Eq. 2)";
  return "";
}

// The validation (or fit) RMSE recorded in the training object, e.g. "best_val_rmse_mm".
std::string training_value(const ModelInfo& info, const std::string& key) {
  for (const auto& [k, v] : info.training)
    if (k == key) return v;
  return "";
}

void show_model(const std::string& path, const Json& doc, const std::string& text, bool as_json) {
  const std::unique_ptr<Estimator> est = parse_estimator(text, path);  // the whole file checks
  const auto* model = dynamic_cast<const ModelEstimator*>(est.get());
  if (as_json) {
    Json j = {{"file", path},
              {"type", "model"},
              {"format", kModelFormatName},
              {"version", kModelFormatVersion},
              {"kind", std::string(est->kind())}};
    if (model != nullptr) {
      const ModelInfo& i = model->info();
      j["inputs"] = signals_json(i.inputs);
      j["targets"] = signals_json(i.targets);
      j["lookback"] = i.lookback;
      j["filter_window"] = i.preprocessing.filter_window;
      j["sample_period_s"] = number_or_null(i.sample_period_s);
      if (i.preprocessing.input_min.empty())
        j["input_range"] = nullptr;
      else
        j["input_range"] = {{"margin", i.preprocessing.range_margin},
                            {"min", i.preprocessing.input_min},
                            {"max", i.preprocessing.input_max}};
      j["architecture"] = doc.contains("architecture") ? doc["architecture"] : Json(nullptr);
      j["parameters"] = parameter_count(*est);
      Json training = Json::object();
      for (const auto& [k, v] : i.training) training[k] = v;
      j["training"] = training;
      j["provenance"] = provenance_json(i.provenance);
    }
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: model file (%s version %d)\n", path.c_str(), kModelFormatName,
              kModelFormatVersion);
  if (model == nullptr) {
    line("kind", std::string(est->kind()) + " (the simulator's true length; no parameters)");
    return;
  }
  const ModelInfo& i = model->info();
  const std::string arch = architecture_text(*est);
  line("kind", i.kind + (arch.empty() ? "" : ": " + arch) + "; " +
                   std::to_string(parameter_count(*est)) + " trainable parameters");
  line("inputs", signals_text(i.inputs));
  line("targets", signals_text(i.targets));
  const double period = i.sample_period_s;
  line("lookback", std::to_string(i.lookback) + " sample(s)" +
                       (std::isfinite(period)
                            ? " (" + fmt("%g", period * static_cast<double>(i.lookback)) + " s)"
                            : ""));
  line("filter", "moving average of " + std::to_string(i.preprocessing.filter_window) +
                     " sample(s)" + (i.preprocessing.filter_window == 1 ? " (off)" : ""));
  line("sample period", std::isfinite(period)
                            ? fmt("%g s", period) + " (" + fmt("%g Hz", 1.0 / period) + ")"
                            : "unknown (every sample enters)");
  const Preprocessing& p = i.preprocessing;
  if (p.input_min.empty()) {
    line("input range", "none stored (no range check)");
  } else {
    std::string r;
    for (std::size_t k = 0; k < i.inputs.size(); ++k)
      r += (k ? ", " : "") + i.inputs[k].name + " " + fmt("%.4g", p.input_min[k]) + " ... " +
           fmt("%.4g", p.input_max[k]) + (i.inputs[k].unit.empty() ? "" : " " + i.inputs[k].unit);
    line("input range", r + " (margin " + fmt("%g", p.range_margin) + ")");
  }
  std::string training;
  for (const auto& [k, v] : i.training) training += (training.empty() ? "" : ", ") + k + "=" + v;
  line("training", training.empty() ? "nothing recorded" : training);
  const std::string unit = i.targets.front().unit;
  const std::string suffix = unit.empty() ? "" : "_" + unit;
  const std::string val = training_value(i, "best_val_rmse" + suffix);
  const std::string fit = training_value(i, "fit_rmse" + suffix);
  const std::string init = training_value(i, "init_val_rmse" + suffix);
  const std::string best_epoch = training_value(i, "best_epoch");
  if (!val.empty())
    line("validation",
         "RMSE " + val + (unit.empty() ? "" : " " + unit) + " (" + i.targets.front().name +
             (best_epoch == "0" ? ", the start kept" : ", best epoch " + best_epoch) +
             (init.empty() ? "" : "; fine-tuned from " + init + (unit.empty() ? "" : " " + unit)) +
             ")");
  else if (!training_value(i, "best_val_loss").empty()) {
    // Files written before best_val_rmse_<unit>: the same figure from the normalised loss.
    const double loss = std::atof(training_value(i, "best_val_loss").c_str());
    if (loss >= 0.0)
      line("validation", "RMSE " + fmt("%.6g", std::sqrt(loss) * p.target_std.front()) +
                             (unit.empty() ? "" : " " + unit) + " (" + i.targets.front().name +
                             ", from best_val_loss, best epoch " + training_value(i, "best_epoch") +
                             ")");
  } else if (!fit.empty())
    line("fit", "RMSE " + fit + (unit.empty() ? "" : " " + unit) + " on the training rows (" +
                    i.targets.front().name + ")");
  print_provenance(i.provenance);
}

// ------------------------------------------------------------------------------- plant files

void show_plant(const std::string& path, const Json& doc, const std::string& text, bool as_json) {
  const PlantModel m = parse_plant_model(text, path);  // the whole file checks
  const int version =
      doc.contains("version") && doc["version"].is_number_integer() ? doc["version"].get<int>() : 0;
  const double l0 = m.static_length_mm(0.0, 0.0);
  const double l300 = m.static_length_mm(300.0, m.load_ref_n);
  if (as_json) {
    Json j = {{"file", path}, {"type", "plant"}, {"format", "pamctl-plant"}, {"version", version}};
    j["regulator"] = {{"dead_time_s", m.dead_time_s},
                      {"fill_lag_s", m.pressure_lag_s},
                      {"exhaust_lag_s", m.exhaust_lag_s},
                      {"rate_limit_kpa_per_s", number_or_null(m.pressure_rate_kpa_per_s)}};
    j["length"] = {{"lag_s", m.length_lag_s},
                   {"creep_fraction", m.creep_fraction},
                   {"creep_time_s", m.creep_time_s}};
    j["static_map"] = {{"basis_size", m.centers_kpa.size()},
                       {"offset_mm", m.offset_mm},
                       {"load_slope_mm_per_n", m.load_slope_mm_per_n},
                       {"load_ref_n", m.load_ref_n},
                       {"length_at_0kpa_0n_mm", l0},
                       {"length_at_300kpa_load_ref_mm", l300}};
    if (m.hysteresis_play_mm.empty())
      j["hysteresis"] = nullptr;
    else
      j["hysteresis"] = {{"play_mm", m.hysteresis_play_mm},
                         {"weights", m.hysteresis_weights},
                         {"pressure_kpa", m.hysteresis_pressure_kpa}};
    Json fit = {{"static_rmse_mm", number_or_null(m.fit_static_rmse_mm)},
                {"simulation_rmse_mm", number_or_null(m.fit_simulation_rmse_mm)},
                {"pressure_rmse_kpa", number_or_null(m.fit_pressure_rmse_kpa)},
                {"rows_interpolated", m.fit_rows_interpolated},
                {"rows_skipped", m.fit_rows_skipped}};
    fit["pressure_range_kpa"] = std::isfinite(m.fit_pressure_min_kpa)
                                    ? Json::array({m.fit_pressure_min_kpa, m.fit_pressure_max_kpa})
                                    : Json(nullptr);
    fit["load_range_n"] = std::isfinite(m.fit_load_min_n)
                              ? Json::array({m.fit_load_min_n, m.fit_load_max_n})
                              : Json(nullptr);
    const auto f = doc.find("fit");
    fit["source"] = f != doc.end() && f->contains("source") ? (*f)["source"] : Json(nullptr);
    j["fit"] = fit;
    j["provenance"] = provenance_json(m.provenance);
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: plant file (pamctl-plant version %d)\n", path.c_str(), version);
  line("regulator", fmt("dead time %.3f s", m.dead_time_s) +
                        fmt(", fill lag %.3f s", m.pressure_lag_s) +
                        fmt(", exhaust lag %.3f s", m.exhaust_lag_s) +
                        (std::isfinite(m.pressure_rate_kpa_per_s)
                             ? fmt(", slew-rate limit %.0f kPa/s", m.pressure_rate_kpa_per_s)
                             : std::string(", no slew-rate limit")));
  line("length", fmt("lag %.3f s", m.length_lag_s) + fmt(", creep %.2f", m.creep_fraction) +
                     fmt(" with %.2f s", m.creep_time_s));
  line("static map", std::to_string(m.centers_kpa.size()) + " logistic bases; " +
                         fmt("%.2f mm at 0 kPa/0 N, ", l0) + fmt("%.2f mm at 300 kPa/", l300) +
                         fmt("%.2f N", m.load_ref_n));
  if (m.hysteresis_play_mm.empty())
    line("hysteresis", "none");
  else
    line("hysteresis", std::to_string(m.hysteresis_play_mm.size()) + " plays " +
                           fmt("%.2f", m.hysteresis_play_mm.front()) + "-" +
                           fmt("%.2f mm", m.hysteresis_play_mm.back()) +
                           fmt(", half the friction at %.0f kPa", m.hysteresis_pressure_kpa));
  auto rmse = [](double v, const char* unit) {
    return std::isfinite(v) ? fmt("%.3f ", v) + unit : std::string("not measured");
  };
  line("fit", "static map RMSE " + rmse(m.fit_static_rmse_mm, "mm") + ", free-run RMSE " +
                  rmse(m.fit_simulation_rmse_mm, "mm") + ", one-step pressure RMSE " +
                  rmse(m.fit_pressure_rmse_kpa, "kPa"));
  if (std::isfinite(m.fit_pressure_min_kpa))
    line("data range", fmt("pressure %.1f", m.fit_pressure_min_kpa) +
                           fmt(" ... %.1f kPa, ", m.fit_pressure_max_kpa) +
                           fmt("load %.2f", m.fit_load_min_n) +
                           fmt(" ... %.2f N", m.fit_load_max_n));
  else
    line("data range", "not recorded");
  if (m.fit_rows_interpolated + m.fit_rows_skipped > 0)
    line("dropouts", std::to_string(m.fit_rows_interpolated) + " row(s) interpolated, " +
                         std::to_string(m.fit_rows_skipped) + " left out");
  print_provenance(m.provenance);
}

// ------------------------------------------------------------------------------- rig logs

struct LogFacts {
  std::vector<std::pair<std::string, bool>> columns;          // name, is text
  std::vector<std::pair<std::string, std::size_t>> patterns;  // label, runs
  std::vector<double> loads_n;                                // distinct per-run loads
  double t_min = NAN, t_max = NAN, duration_s = 0.0, period_s = NAN;
};

LogFacts log_facts(const Dataset& d) {
  LogFacts f;
  for (const auto& name : d.column_names()) f.columns.emplace_back(name, d.has_text(name));
  const auto runs = d.runs();
  const bool has_load = d.has_numeric(col::kLoad);
  for (const RunRange& r : runs) {
    if (!r.pattern.empty()) {
      auto it = std::find_if(f.patterns.begin(), f.patterns.end(),
                             [&](const auto& p) { return p.first == r.pattern; });
      if (it == f.patterns.end())
        f.patterns.emplace_back(r.pattern, 1);
      else
        ++it->second;
    }
    if (has_load) {  // the run's median load, to the force gauge's 0.01 N
      std::vector<double> v;
      for (const double x : d.view(col::kLoad, r))
        if (std::isfinite(x)) v.push_back(x);
      if (!v.empty()) {
        std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
        const double load = std::round(v[v.size() / 2] * 100.0) / 100.0;
        if (std::find(f.loads_n.begin(), f.loads_n.end(), load) == f.loads_n.end())
          f.loads_n.push_back(load);
      }
    }
    const ColumnView t = d.view(col::kTime, r);
    if (t.size > 0) {
      f.t_min = std::isnan(f.t_min) ? t[0] : std::min(f.t_min, t[0]);
      f.t_max = std::isnan(f.t_max) ? t[t.size - 1] : std::max(f.t_max, t[t.size - 1]);
      f.duration_s += t[t.size - 1] - t[0];
    }
  }
  std::sort(f.loads_n.begin(), f.loads_n.end());
  f.period_s = d.sample_period_s();
  return f;
}

void show_rig_log(const std::string& path, const Dataset& d, bool as_json) {
  const LogFacts f = log_facts(d);
  const std::size_t runs = d.runs().size();
  const Provenance prov = provenance_from_metadata(d.metadata);
  if (as_json) {
    Json j = {{"file", path}, {"type", "rig_log"}};
    Json cols = Json::array();
    for (const auto& [name, text] : f.columns)
      cols.push_back({{"name", name}, {"kind", text ? "text" : "number"}});
    j["columns"] = cols;
    j["rows"] = d.rows();
    j["runs"] = runs;
    Json patterns = Json::object();
    for (const auto& [p, n] : f.patterns) patterns[p] = n;
    j["patterns"] = patterns;
    j["loads_n"] = d.has_numeric(col::kLoad) ? Json(f.loads_n) : Json(nullptr);
    j["time_s"] = {number_or_null(f.t_min), number_or_null(f.t_max)};
    j["duration_s"] = f.duration_s;
    j["sample_period_s"] = number_or_null(f.period_s);
    Json meta = Json::array();
    for (const auto& [k, v] : d.metadata) meta.push_back({{"key", k}, {"value", v}});
    j["metadata"] = meta;
    j["provenance"] = provenance_json(prov);
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: rig log\n", path.c_str());
  std::string cols;
  for (const auto& [name, text] : f.columns)
    cols += (cols.empty() ? "" : ", ") + name + (text ? " (text)" : "");
  line("columns", cols);
  line("rows", std::to_string(d.rows()) + " in " + std::to_string(runs) + " run(s)");
  std::string patterns;
  for (const auto& [p, n] : f.patterns)
    patterns += (patterns.empty() ? "" : ", ") + p + " (" + std::to_string(n) + ")";
  line("patterns", patterns.empty() ? "none labelled" : patterns + " runs");
  std::string loads;
  for (const double l : f.loads_n) loads += (loads.empty() ? "" : ", ") + fmt("%.2f", l);
  line("loads", !d.has_numeric(col::kLoad) ? "no load_n column"
                : loads.empty()            ? "not measured"
                                           : loads + " N");
  line("time", std::isfinite(f.t_min) ? fmt("%g", f.t_min) + " ... " + fmt("%g s", f.t_max) +
                                            fmt(" (%.1f s of runs)", f.duration_s)
                                      : "no timed rows");
  line("sample period", std::isfinite(f.period_s)
                            ? fmt("%g s", f.period_s) + fmt(" (%g Hz)", 1.0 / f.period_s)
                            : "unknown (fewer than two timed rows in a run)");
  for (const auto& [k, v] : d.metadata) {
    if (k == meta_key::kVersion || k == meta_key::kCommand || k == meta_key::kInput ||
        k == meta_key::kCreated)
      continue;  // shown below as the provenance
    line("metadata", k + "=" + v);
  }
  print_provenance(prov);
}

// ------------------------------------------------------------------------------ rig configs

// One fit of a `calibration` record (as `pamctl rig calibrate` writes it), as a line of text.
std::string calibration_fit_text(const Json& f, const std::string& unit, const std::string& from) {
  const auto num = [&](const char* k) {
    return f.contains(k) && f[k].is_number() ? f[k].get<double>() : kNotMeasured;
  };
  return from + ": " + fmt("%.0f points", num("points")) + fmt(", %.0f levels", num("levels")) +
         fmt("; residual RMS %.4g ", num("residual_rms")) + unit +
         fmt(" (max %.4g ", num("residual_max")) + unit + fmt("), R^2 %.7f", num("r2"));
}

void show_rig_config(const std::string& path, const Json& doc, bool as_json) {
  const board::RigConfig c = board::load_rig_config(path);  // the whole file checks
  const auto cal = doc.find("calibration");
  const bool calibrated = cal != doc.end() && cal->is_object();
  Provenance prov;
  if (calibrated && cal->contains("provenance"))
    prov = provenance_from_json((*cal)["provenance"].dump(), path);
  if (as_json) {
    Json j = {{"file", path},         {"type", "rig-config"},         {"format", "pamctl-rig"},
              {"rate_hz", c.rate_hz}, {"watchdog_ms", c.watchdog_ms}, {"baud", c.baud}};
    for (const board::RigChannel& rc : board::rig_channels()) {
      const board::ChannelMap& m = c.*(rc.map);
      j["channels"][rc.name] = {{"channel", m.channel},
                                {"wired", m.channel != 0},
                                {"scale", m.scale},
                                {"offset", m.offset},
                                {"unit", rc.unit}};
    }
    j["regulator"] = {{"kpa_per_count", c.regulator_kpa_per_count}, {"max_kpa", c.max_kpa}};
    Json record = calibrated ? *cal : Json(nullptr);
    if (calibrated) record.erase("provenance");
    j["calibration"] = record;
    j["provenance"] = provenance_json(prov);
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: rig config (pamctl-rig)\n", path.c_str());
  line("board", fmt("%g Hz", c.rate_hz) + ", watchdog " + std::to_string(c.watchdog_ms) + " ms, " +
                    std::to_string(c.baud) + " baud");
  for (const board::RigChannel& rc : board::rig_channels()) {
    const board::ChannelMap& m = c.*(rc.map);
    line(rc.name, m.channel == 0
                      ? std::string("not wired (channel 0)")
                      : "channel " + std::to_string(m.channel) + ": " + fmt("%.9g ", m.scale) +
                            rc.unit + " per count, offset " + fmt("%.9g ", m.offset) + rc.unit);
  }
  line("regulator", fmt("%.9g kPa per count", c.regulator_kpa_per_count) +
                        fmt(", commands clamped to 0 ... %g kPa", c.max_kpa));
  if (!calibrated) {
    line("calibration", "none recorded (the reference wiring, or written by hand)");
  } else {
    if (cal->contains("channels") && (*cal)["channels"].is_object())
      for (const auto& [name, f] : (*cal)["channels"].items()) {
        const board::RigChannel* rc = board::find_rig_channel(name);
        const std::string from = f.value("counts_column", std::string("?")) + " against " +
                                 f.value("known_column", std::string("?"));
        line("calibrated",
             name + " from " + calibration_fit_text(f, rc != nullptr ? rc->unit : "", from));
      }
    if (cal->contains("regulator") && (*cal)["regulator"].is_object())
      line("calibrated",
           "regulator from " + calibration_fit_text((*cal)["regulator"], "kPa",
                                                    "the settled pressure of each step"));
  }
  print_provenance(prov);
}

// ------------------------------------------------------------------------------- dispatch

void run_info(const InfoArgs& a) {
  if (a.format != "text" && a.format != "json")
    throw UsageError("--format: expected text or json, found '" + a.format + "'");
  const std::string text = read_all(a.file);
  std::size_t start = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (start < text.size() && std::isspace(static_cast<unsigned char>(text[start]))) ++start;
  const bool as_json = a.format == "json";
  if (start < text.size() && text[start] == '{') {
    Json doc;
    try {
      doc = Json::parse(text);
    } catch (const Json::exception& e) {
      throw UsageError("info: " + a.file +
                       ": starts like JSON but is not a complete JSON document (truncated or "
                       "corrupt?): " +
                       e.what());
    }
    const auto f = doc.find("format");
    const std::string format = f != doc.end() && f->is_string() ? f->get<std::string>() : "";
    if (format == kModelFormatName) return show_model(a.file, doc, text, as_json);
    if (format == "pamctl-plant") return show_plant(a.file, doc, text, as_json);
    if (format == "pamctl-rig") return show_rig_config(a.file, doc, as_json);
    throw UsageError("info: " + a.file +
                     ": a JSON file, but not a pamctl model file (\"format\": \"pamctl-model\"), "
                     "plant file (\"format\": \"pamctl-plant\") or rig config (\"format\": "
                     "\"pamctl-rig\")" +
                     (format.empty() ? std::string() : "; its format is \"" + format + "\""));
  }
  Dataset d;
  try {
    d = parse_rig_log(text, a.file, RigLogReadOptions::requiring({}));
  } catch (const DataError& e) {
    throw UsageError(
        "info: " + a.file +
        " is not a model file, plant file, rig config or rig log (read as a rig log: " + e.what() +
        ")");
  }
  show_rig_log(a.file, d, as_json);
}

void setup_info(CLI::App& app) {
  auto a = std::make_shared<InfoArgs>();
  CLI::App* c = app.add_subcommand(
      "info", "Say what a model file, plant file, rig config or rig log is and where it came from");
  c->add_option("FILE", a->file,
                "model file, plant file, rig config or rig log (found from its content)")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--format", a->format, "text or json")->capture_default_str();
  c->footer(
      "Model: kind, architecture and parameters, inputs and targets, lookback, filter, sample\n"
      "period, input range, training record and validation (or fit) RMSE. Plant: regulator,\n"
      "length dynamics, static map, hysteresis, fit figures and the pressures and loads fitted\n"
      "on. Rig config: board rate, watchdog and baud, each channel's map from counts, the\n"
      "regulator, and the fits `pamctl rig calibrate` recorded. Rig log: columns, rows, runs,\n"
      "patterns, loads, time span, sample period, metadata.\n"
      "All: the provenance (pamctl version, command line, input files) when recorded.\n"
      "Anything else exits 2 naming the file.");
  c->callback([a] { run_info(*a); });
}

}  // namespace
}  // namespace pamctl::tool

PAMCTL_REGISTER_COMMAND("info", pamctl::tool::setup_info)
