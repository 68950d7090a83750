// The plant file (docs/plant-format.md): PlantModel to and from JSON.

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/error.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/json_fields.hpp>
#include <pamctl/provenance.hpp>

#include "plant_detail.hpp"

namespace pamctl {

std::string to_json(const PlantModel& m) {
  nlohmann::json j;
  j["format"] = "pamctl-plant";
  j["version"] = 2;
  j["regulator"] = {{"dead_time_s", m.dead_time_s},
                    {"fill_lag_s", m.pressure_lag_s},
                    {"exhaust_lag_s", m.exhaust_lag_s},
                    {"blend_kpa", m.lag_blend_kpa}};
  if (std::isfinite(m.pressure_rate_kpa_per_s))
    j["regulator"]["rate_limit_kpa_per_s"] = m.pressure_rate_kpa_per_s;
  j["length"] = {{"lag_s", m.length_lag_s},
                 {"creep_fraction", m.creep_fraction},
                 {"creep_time_s", m.creep_time_s}};
  j["static_map"] = {{"form", "logistic-basis"},
                     {"offset_mm", m.offset_mm},
                     {"load_slope_mm_per_n", m.load_slope_mm_per_n},
                     {"load_ref_n", m.load_ref_n},
                     {"width_kpa", m.width_kpa},
                     {"centers_kpa", m.centers_kpa},
                     {"low_load_mm", m.low_load_mm},
                     {"high_load_mm", m.high_load_mm}};
  if (!m.hysteresis_play_mm.empty())
    j["hysteresis"] = {{"form", "play-operators"},
                       {"play_mm", m.hysteresis_play_mm},
                       {"weights", m.hysteresis_weights},
                       {"pressure_kpa", m.hysteresis_pressure_kpa}};
  nlohmann::json fit;
  auto put = [&](const char* k, double v) {
    if (std::isfinite(v)) fit[k] = v;
  };
  put("static_rmse_mm", m.fit_static_rmse_mm);
  put("simulation_rmse_mm", m.fit_simulation_rmse_mm);
  put("pressure_rmse_kpa", m.fit_pressure_rmse_kpa);
  if (m.fit_rows_interpolated > 0) fit["rows_interpolated"] = m.fit_rows_interpolated;
  if (m.fit_rows_skipped > 0) fit["rows_skipped"] = m.fit_rows_skipped;
  if (!m.source.empty()) fit["source"] = m.source;
  if (std::isfinite(m.fit_pressure_min_kpa) && std::isfinite(m.fit_pressure_max_kpa))
    fit["pressure_range_kpa"] = {m.fit_pressure_min_kpa, m.fit_pressure_max_kpa};
  if (std::isfinite(m.fit_load_min_n) && std::isfinite(m.fit_load_max_n))
    fit["load_range_n"] = {m.fit_load_min_n, m.fit_load_max_n};
  j["fit"] = fit;
  if (!m.provenance.empty())
    j["provenance"] = nlohmann::json::parse(provenance_to_json(m.provenance));
  return j.dump(2) + "\n";
}

void save_plant_model(const PlantModel& model, const std::string& path) {
  write_output(path, to_json(model));
}

namespace {

using detail::format_number;
using json::FieldReader;
using json::Json;

// Throws unless obj[key] is the string `form`.
void check_form(const FieldReader& r, const Json& obj, const std::string& path, const char* key,
                const char* form) {
  const Json& f = r.at(obj, key, path);
  if (!f.is_string() || f.get<std::string>() != form)
    r.fail(FieldReader::join(path, key), std::string("expected \"") + form + "\", got " + f.dump());
}

void read_regulator(const FieldReader& r, const Json& reg, double version, PlantModel& m) {
  m.dead_time_s = r.number_at(reg, "dead_time_s", "regulator");
  if (version == 1.0) {  // one lag for both directions
    m.pressure_lag_s = r.number_at(reg, "lag_s", "regulator");
    m.exhaust_lag_s = m.pressure_lag_s;
    return;
  }
  m.pressure_lag_s = r.number_at(reg, "fill_lag_s", "regulator");
  m.exhaust_lag_s = r.number_at(reg, "exhaust_lag_s", "regulator");
  m.lag_blend_kpa = r.number_at(reg, "blend_kpa", "regulator");
  if (reg.contains("rate_limit_kpa_per_s"))
    m.pressure_rate_kpa_per_s = r.number_at(reg, "rate_limit_kpa_per_s", "regulator");
}

void read_length_and_map(const FieldReader& r, const Json& j, PlantModel& m) {
  const Json& len = r.at(j, "length", "");
  m.length_lag_s = r.number_at(len, "lag_s", "length");
  // Optional (files written before the creep term have first-order length dynamics).
  m.creep_fraction =
      len.contains("creep_fraction") ? r.number_at(len, "creep_fraction", "length") : 0.0;
  m.creep_time_s = len.contains("creep_time_s") ? r.number_at(len, "creep_time_s", "length")
                                                : std::max(4.0, m.length_lag_s);
  const Json& sm = r.at(j, "static_map", "");
  check_form(r, sm, "static_map", "form", "logistic-basis");
  m.offset_mm = r.number_at(sm, "offset_mm", "static_map");
  m.load_slope_mm_per_n = r.number_at(sm, "load_slope_mm_per_n", "static_map");
  m.load_ref_n = r.number_at(sm, "load_ref_n", "static_map");
  m.width_kpa = r.number_at(sm, "width_kpa", "static_map");
  m.centers_kpa = r.numbers_at(sm, "centers_kpa", "static_map");
  m.low_load_mm = r.numbers_at(sm, "low_load_mm", "static_map");
  m.high_load_mm = r.numbers_at(sm, "high_load_mm", "static_map");
  if (j.contains("hysteresis")) {  // optional: files without it have no hysteresis term
    const Json& hy = j.at("hysteresis");
    check_form(r, hy, "hysteresis", "form", "play-operators");
    m.hysteresis_play_mm = r.numbers_at(hy, "play_mm", "hysteresis");
    m.hysteresis_weights = r.numbers_at(hy, "weights", "hysteresis");
    m.hysteresis_pressure_kpa = r.number_at(hy, "pressure_kpa", "hysteresis");
  }
}

// The optional "fit" object (informative figures).
void read_fit(const FieldReader& r, const Json& fit, PlantModel& m) {
  auto opt = [&](const char* k, double& dst) {
    if (fit.contains(k) && fit[k].is_number()) dst = fit[k].get<double>();
  };
  opt("static_rmse_mm", m.fit_static_rmse_mm);
  opt("simulation_rmse_mm", m.fit_simulation_rmse_mm);
  opt("pressure_rmse_kpa", m.fit_pressure_rmse_kpa);
  auto count = [&](const char* k, std::size_t& dst) {
    if (fit.contains(k) && fit[k].is_number_unsigned()) dst = fit[k].get<std::size_t>();
  };
  count("rows_interpolated", m.fit_rows_interpolated);
  count("rows_skipped", m.fit_rows_skipped);
  // Optional (files written before they were recorded): [min, max] of what the fit saw.
  auto range = [&](const char* k, double& lo, double& hi) {
    if (!fit.contains(k)) return;
    const auto& v = fit[k];
    const std::string field = std::string("fit.") + k;
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      r.fail(field, "expected [min, max], two numbers, found " + v.dump());
    lo = v[0].get<double>();
    hi = v[1].get<double>();
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
      r.fail(field, "expected finite min <= max, found " + v.dump());
  };
  range("pressure_range_kpa", m.fit_pressure_min_kpa, m.fit_pressure_max_kpa);
  range("load_range_n", m.fit_load_min_n, m.fit_load_max_n);
}

}  // namespace

PlantModel parse_plant_model(const std::string& text, const std::string& name) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {
    throw ModelError(name, "", std::string("not valid JSON: ") + e.what());
  }
  const FieldReader r(name);
  if (!j.is_object()) throw ModelError(name, "", "expected a JSON object");
  check_form(r, j, "", "format", "pamctl-plant");
  const double version = r.number_at(j, "version", "");
  if (version != 1.0 && version != 2.0)
    throw ModelError(name, "version",
                     "got " + format_number(version) + ", this build reads versions 1, 2");
  PlantModel m;
  m.source = name;
  read_regulator(r, r.at(j, "regulator", ""), version, m);
  read_length_and_map(r, j, m);
  if (j.contains("fit") && j["fit"].is_object()) read_fit(r, j["fit"], m);
  if (j.contains("provenance")) m.provenance = provenance_from_json(j["provenance"].dump(), name);
  m.validate();
  return m;
}

PlantModel load_plant_model(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read plant file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_plant_model(ss.str(), path);
}

}  // namespace pamctl
