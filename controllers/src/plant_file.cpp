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

namespace {

using detail::format_number;
using json::FieldReader;
using json::Json;

// The keys every plant file holds (in the blocks it has), beside PlantModel::fields().
const std::vector<json::FixedKey> kFixedKeys = {{"static_map.form", "logistic-basis"},
                                                {"hysteresis.form", "play-operators"}};

// The fit's optional [min, max] of two members: written when both are finite.
void put_range(nlohmann::json& fit, const char* key, double lo, double hi) {
  if (std::isfinite(lo) && std::isfinite(hi)) fit[key] = {lo, hi};
}

// Reads the optional [min, max] `key` of the fit (files written before they were recorded
// have none).
void read_range(const FieldReader& r, const Json& fit, const char* key, double& lo, double& hi) {
  if (!fit.contains(key)) return;
  const auto& v = fit[key];
  const std::string field = std::string("fit.") + key;
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
    r.fail(field, "expected [min, max], two numbers, found " + v.dump());
  lo = v[0].get<double>();
  hi = v[1].get<double>();
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
    r.fail(field, "expected finite min <= max, found " + v.dump());
}

}  // namespace

std::string to_json(const PlantModel& m) {
  nlohmann::json j;
  j["format"] = "pamctl-plant";
  j["version"] = 2;
  json::write_fields(m, j, kFixedKeys);
  put_range(j["fit"], "pressure_range_kpa", m.fit_pressure_min_kpa, m.fit_pressure_max_kpa);
  put_range(j["fit"], "load_range_n", m.fit_load_min_n, m.fit_load_max_n);
  if (!m.provenance.empty())
    j["provenance"] = nlohmann::json::parse(provenance_to_json(m.provenance));
  return j.dump(2) + "\n";
}

void save_plant_model(const PlantModel& model, const std::string& path) {
  write_output(path, to_json(model));
}

PlantModel parse_plant_model(const std::string& text, const std::string& name) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {
    throw ModelError(name, "", std::string("not valid JSON: ") + e.what());
  }
  const FieldReader r(name);
  if (!j.is_object()) throw ModelError(name, "", "expected a JSON object");
  r.expect_string(j, "format", "", "pamctl-plant");
  // The version first: it chooses the regulator's keys (version 1: one lag).
  const double version = r.number_at(j, "version", "");
  if (version != 1.0 && version != 2.0)
    throw ModelError(name, "version",
                     "got " + format_number(version) + ", this build reads versions 1, 2");
  PlantModel m;
  m.source = name;
  json::read_fields(r, j, m, static_cast<int>(version), kFixedKeys);
  if (j.contains("fit") && j["fit"].is_object()) {
    read_range(r, j["fit"], "pressure_range_kpa", m.fit_pressure_min_kpa, m.fit_pressure_max_kpa);
    read_range(r, j["fit"], "load_range_n", m.fit_load_min_n, m.fit_load_max_n);
  }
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
