#include <pamctl/controllers/plant_model.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/names.hpp>
#include <pamctl/provenance.hpp>
#include <pamctl/rig_log.hpp>

#include "regulator_stage.hpp"

namespace pamctl {
namespace {

double sigmoid(double x) noexcept { return 1.0 / (1.0 + std::exp(-x)); }

double load_fraction(const PlantModel& m, double load_n) noexcept {
  const double f = std::isfinite(load_n) ? load_n / m.load_ref_n : 0.0;
  return std::clamp(f, 0.0, 1.0);
}

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

}  // namespace

PlantModel PlantModel::nominal() {
  PlantModel m;
  m.dead_time_s = 0.05;
  m.pressure_lag_s = 0.15;
  m.exhaust_lag_s = 0.15;
  m.length_lag_s = 0.08;
  m.offset_mm = 100.0;
  m.load_slope_mm_per_n = 0.6;
  m.load_ref_n = 3.0;
  m.width_kpa = 37.5;
  const double shape[] = {0.2, 1.6, 2.4, 2.2, 1.8, 1.4, 1.0, 0.7, 0.5};  // early contraction
  for (int j = 0; j < 9; ++j) m.centers_kpa.push_back(37.5 * j);
  m.low_load_mm.assign(std::begin(shape), std::end(shape));
  m.high_load_mm.assign(std::begin(shape), std::end(shape));
  // Scale so that l_ss(300 kPa) = 83 mm at 0 N (Section 2.4) and contraction is 15 % smaller
  // at 3 N.
  m.low_load_mm.assign(9, 0.0);
  m.high_load_mm.assign(9, 0.0);
  double unit = 0.0;
  for (int j = 0; j < 9; ++j) {
    m.low_load_mm[j] = shape[j];
    unit += shape[j] * (sigmoid((300.0 - m.centers_kpa[j]) / m.width_kpa) -
                        sigmoid(-m.centers_kpa[j] / m.width_kpa));
  }
  for (int j = 0; j < 9; ++j) {
    m.low_load_mm[j] *= 17.0 / unit;
    m.high_load_mm[j] = 0.85 * m.low_load_mm[j];
  }
  m.source = "nominal";
  return m;
}

PlantModel PlantModel::simulated_rig() {
  // `pamctl simulate --protocol train --seed 1 --rate-hz 100 --out train100.csv` then
  // `pamctl identify --data train100.csv --out plant.json` on the current simulator (100 Hz
  // resolves the 80 ms dead time). Fit: one-step pressure RMSE 0.28 kPa (fill and exhaust
  // lags and the slew-rate limit; 0.30 kPa with one lag). The length dynamics are chosen by
  // the predicted change over pressure holds (IdentifySettings::prediction_horizon_s), which
  // separates the rubber's creep from the braid hysteresis: creep 0.30 (the free-run
  // criterion took 0.45 of hysteresis for creep, and the MPC then overshot steps by 2 mm),
  // free-run length RMSE 0.89 mm without the hysteresis term. The hysteresis term, fitted to the
  // same predicted changes (IdentifySettings::fit_hysteresis), has plays of 0.87-3.83 mm and
  // half its friction at 30 kPa; with it the MPC tracks the triangle and smooth random 20-45 %
  // closer (docs/controllers.md). tests/controllers/test_plant_model.cpp re-identifies and
  // compares.
  PlantModel m;
  m.dead_time_s = 0.08;
  m.pressure_lag_s = 0.297894;
  m.exhaust_lag_s = 0.197507;
  m.lag_blend_kpa = 2;
  m.pressure_rate_kpa_per_s = 500.122;
  m.length_lag_s = 0.112033;
  m.creep_fraction = 0.3;
  m.creep_time_s = 5.44276;
  m.offset_mm = 100.35;
  m.load_slope_mm_per_n = 0.295908;
  m.load_ref_n = 2.62108;
  m.width_kpa = 37.575;
  m.centers_kpa = {0, 37.575, 75.15, 112.725, 150.3, 187.875, 225.45, 263.025, 300.6};
  m.low_load_mm = {0, 5.19273, 14.1607, 0, 0, 0, 0.549511, 1.89839, 0};
  m.high_load_mm = {11.3072, 0, 9.76968, 0, 0, 0, 3.24837, 0.188699, 0};
  m.fit_static_rmse_mm = 1.82193;
  m.fit_simulation_rmse_mm = 0.885319;
  m.hysteresis_play_mm = {0.87, 1.74, 2.61, 3.828};
  m.hysteresis_weights = {0.235991, 0.0987662, 0.0775985, 0.0876677};
  m.hysteresis_pressure_kpa = 30.06;
  m.fit_pressure_rmse_kpa = 0.279998;
  m.source = "simulated_rig";
  return m;
}

void PlantModel::validate() const {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw ModelError(source, field, what);
  };
  if (!std::isfinite(dead_time_s) || dead_time_s < 0.0 || dead_time_s > 5.0)
    fail("regulator.dead_time_s", "got " + num(dead_time_s) + ", expected 0 <= value <= 5 s");
  if (!std::isfinite(pressure_lag_s) || pressure_lag_s <= 0.0 || pressure_lag_s > 100.0)
    fail("regulator.fill_lag_s", "got " + num(pressure_lag_s) + ", expected 0 < value <= 100 s");
  if (!std::isfinite(exhaust_lag_s) || exhaust_lag_s <= 0.0 || exhaust_lag_s > 100.0)
    fail("regulator.exhaust_lag_s", "got " + num(exhaust_lag_s) + ", expected 0 < value <= 100 s");
  if (!std::isfinite(lag_blend_kpa) || lag_blend_kpa <= 0.0 || lag_blend_kpa > 100.0)
    fail("regulator.blend_kpa", "got " + num(lag_blend_kpa) + ", expected 0 < value <= 100 kPa");
  if (std::isnan(pressure_rate_kpa_per_s) || pressure_rate_kpa_per_s <= 0.0)
    fail("regulator.rate_limit_kpa_per_s",
         "got " + num(pressure_rate_kpa_per_s) + ", expected > 0 kPa/s (absent: no limit)");
  if (!std::isfinite(length_lag_s) || length_lag_s <= 0.0 || length_lag_s > 100.0)
    fail("length.lag_s", "got " + num(length_lag_s) + ", expected 0 < value <= 100 s");
  if (!std::isfinite(creep_fraction) || creep_fraction < 0.0 || creep_fraction > 0.9)
    fail("length.creep_fraction", "got " + num(creep_fraction) + ", expected 0 <= value <= 0.9");
  if (!std::isfinite(creep_time_s) || creep_time_s < length_lag_s || creep_time_s > 1000.0)
    fail("length.creep_time_s", "got " + num(creep_time_s) + ", expected length.lag_s (" +
                                    num(length_lag_s) + ") <= value <= 1000 s");
  if (!std::isfinite(offset_mm)) fail("static_map.offset_mm", "expected a finite number");
  if (!std::isfinite(load_slope_mm_per_n))
    fail("static_map.load_slope_mm_per_n", "expected a finite number");
  if (!std::isfinite(load_ref_n) || load_ref_n <= 0.0)
    fail("static_map.load_ref_n", "got " + num(load_ref_n) + ", expected > 0 N");
  if (!std::isfinite(width_kpa) || width_kpa <= 0.0)
    fail("static_map.width_kpa", "got " + num(width_kpa) + ", expected > 0 kPa");
  if (centers_kpa.empty()) fail("static_map.centers_kpa", "expected at least one centre");
  if (low_load_mm.size() != centers_kpa.size())
    fail("static_map.low_load_mm", "expected " + std::to_string(centers_kpa.size()) +
                                       " weights (one per centre), got " +
                                       std::to_string(low_load_mm.size()));
  if (high_load_mm.size() != centers_kpa.size())
    fail("static_map.high_load_mm", "expected " + std::to_string(centers_kpa.size()) +
                                        " weights (one per centre), got " +
                                        std::to_string(high_load_mm.size()));
  for (std::size_t j = 0; j < centers_kpa.size(); ++j) {
    const std::string idx = "[" + std::to_string(j) + "]";
    if (!std::isfinite(centers_kpa[j])) fail("static_map.centers_kpa" + idx, "not finite");
    if (!std::isfinite(low_load_mm[j]) || low_load_mm[j] < 0.0)
      fail("static_map.low_load_mm" + idx,
           "got " + num(low_load_mm[j]) + ", expected a finite weight >= 0 (monotone map)");
    if (!std::isfinite(high_load_mm[j]) || high_load_mm[j] < 0.0)
      fail("static_map.high_load_mm" + idx,
           "got " + num(high_load_mm[j]) + ", expected a finite weight >= 0 (monotone map)");
  }
  if (hysteresis_play_mm.size() > kMaxHysteresisElements)
    fail("hysteresis.play_mm", "got " + std::to_string(hysteresis_play_mm.size()) +
                                   " plays, expected at most " +
                                   std::to_string(kMaxHysteresisElements));
  if (hysteresis_weights.size() != hysteresis_play_mm.size())
    fail("hysteresis.weights", "expected " + std::to_string(hysteresis_play_mm.size()) +
                                   " weights (one per play), got " +
                                   std::to_string(hysteresis_weights.size()));
  for (std::size_t i = 0; i < hysteresis_play_mm.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (!std::isfinite(hysteresis_play_mm[i]) || hysteresis_play_mm[i] <= 0.0)
      fail("hysteresis.play_mm" + idx,
           "got " + num(hysteresis_play_mm[i]) + ", expected a finite half-width > 0 mm");
    if (!std::isfinite(hysteresis_weights[i]) || hysteresis_weights[i] < 0.0)
      fail("hysteresis.weights" + idx,
           "got " + num(hysteresis_weights[i]) + ", expected a finite weight >= 0");
  }
  if (!std::isfinite(hysteresis_pressure_kpa) || hysteresis_pressure_kpa <= 0.0)
    fail("hysteresis.pressure_kpa",
         "got " + num(hysteresis_pressure_kpa) + ", expected a finite pressure > 0 kPa");
}

double PlantModel::hysteresis_step_mm(double* z_mm, double static_mm,
                                      double pressure_kpa) const noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i < hysteresis_play_mm.size(); ++i) {
    const double r = hysteresis_play_mm[i];
    z_mm[i] = std::clamp(z_mm[i], static_mm - r, static_mm + r);
    sum += hysteresis_weights[i] * (z_mm[i] - static_mm);
  }
  const double p = std::max(0.0, pressure_kpa);
  return p / (p + hysteresis_pressure_kpa) * sum;
}

double PlantModel::regulator_step_kpa(double pressure_kpa, double command_kpa,
                                      double h_s) const noexcept {
  return detail::regulator_stage_limited(pressure_kpa, command_kpa, h_s, 1.0 / pressure_lag_s,
                                         1.0 / exhaust_lag_s, lag_blend_kpa,
                                         pressure_rate_kpa_per_s);
}

double PlantModel::static_length_mm(double p, double load_n) const noexcept {
  const double f = load_fraction(*this, load_n);
  const double load = std::isfinite(load_n) ? load_n : 0.0;
  double l = offset_mm + load_slope_mm_per_n * load;
  for (std::size_t j = 0; j < centers_kpa.size(); ++j) {
    const double w = (1.0 - f) * low_load_mm[j] + f * high_load_mm[j];
    l -= w * (sigmoid((p - centers_kpa[j]) / width_kpa) - sigmoid(-centers_kpa[j] / width_kpa));
  }
  return l;
}

double PlantModel::static_slope_mm_per_kpa(double p, double load_n) const noexcept {
  const double f = load_fraction(*this, load_n);
  double d = 0.0;
  for (std::size_t j = 0; j < centers_kpa.size(); ++j) {
    const double w = (1.0 - f) * low_load_mm[j] + f * high_load_mm[j];
    const double s = sigmoid((p - centers_kpa[j]) / width_kpa);
    d -= w * s * (1.0 - s) / width_kpa;
  }
  return d;
}

double PlantModel::static_curvature_mm_per_kpa2(double p, double load_n) const noexcept {
  const double f = load_fraction(*this, load_n);
  double d = 0.0;
  for (std::size_t j = 0; j < centers_kpa.size(); ++j) {
    const double w = (1.0 - f) * low_load_mm[j] + f * high_load_mm[j];
    const double s = sigmoid((p - centers_kpa[j]) / width_kpa);
    d -= w * s * (1.0 - s) * (1.0 - 2.0 * s) / (width_kpa * width_kpa);
  }
  return d;
}

double PlantModel::inverse_static_kpa(double length_mm, double load_n, double min_kpa,
                                      double max_kpa) const noexcept {
  if (!std::isfinite(length_mm)) return min_kpa;
  double lo = min_kpa;
  double hi = max_kpa;
  // l_ss is non-increasing in p: above l_ss(lo) -> lo, below l_ss(hi) -> hi.
  if (length_mm >= static_length_mm(lo, load_n)) return lo;
  if (length_mm <= static_length_mm(hi, load_n)) return hi;
  // Safeguarded Newton: Newton steps on l_ss(p) = length inside the bracket [lo, hi], a
  // bisection step whenever Newton would leave it or the slope is flat. Converges in a handful
  // of steps where bisection to 1e-9 kPa took about 38 (the MPC calls this N times per tick).
  double p = 0.5 * (lo + hi);
  for (int i = 0; i < 100 && hi - lo > 1e-9; ++i) {
    const double r = static_length_mm(p, load_n) - length_mm;
    if (r == 0.0) return p;
    if (r > 0.0)
      lo = p;  // still too long: more pressure
    else
      hi = p;
    const double slope = static_slope_mm_per_kpa(p, load_n);
    const double newton = slope < 0.0 ? p - r / slope : lo - 1.0;
    const double next = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
    if (std::abs(next - p) < 1e-10) return next;
    p = next;
  }
  return p;
}

// ---------------------------------------------------------------- JSON plant files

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

PlantModel parse_plant_model(const std::string& text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ModelError(name, "", std::string("not valid JSON: ") + e.what());
  }
  auto at = [&](const nlohmann::json& obj, const std::string& path,
                const char* key) -> const nlohmann::json& {
    if (!obj.is_object() || !obj.contains(key)) throw ModelError(name, path + key, "missing field");
    return obj.at(key);
  };
  auto number = [&](const nlohmann::json& obj, const std::string& path, const char* key) {
    const nlohmann::json& v = at(obj, path, key);
    if (!v.is_number()) throw ModelError(name, path + key, "expected a number, got " + v.dump());
    return v.get<double>();
  };
  auto vec = [&](const nlohmann::json& obj, const std::string& path, const char* key) {
    const nlohmann::json& v = at(obj, path, key);
    if (!v.is_array()) throw ModelError(name, path + key, "expected an array of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number())
        throw ModelError(name, path + key + "[" + std::to_string(i) + "]",
                         "expected a number, got " + v[i].dump());
      out.push_back(v[i].get<double>());
    }
    return out;
  };
  if (!j.is_object()) throw ModelError(name, "", "expected a JSON object");
  const nlohmann::json& fmt = at(j, "", "format");
  if (!fmt.is_string() || fmt.get<std::string>() != "pamctl-plant")
    throw ModelError(name, "format", "expected \"pamctl-plant\", got " + fmt.dump());
  const double version = number(j, "", "version");
  if (version != 1.0 && version != 2.0)
    throw ModelError(name, "version", "got " + num(version) + ", this build reads versions 1, 2");
  PlantModel m;
  m.source = name;
  const auto& reg = at(j, "", "regulator");
  m.dead_time_s = number(reg, "regulator.", "dead_time_s");
  if (version == 1.0) {  // one lag for both directions
    m.pressure_lag_s = number(reg, "regulator.", "lag_s");
    m.exhaust_lag_s = m.pressure_lag_s;
  } else {
    m.pressure_lag_s = number(reg, "regulator.", "fill_lag_s");
    m.exhaust_lag_s = number(reg, "regulator.", "exhaust_lag_s");
    m.lag_blend_kpa = number(reg, "regulator.", "blend_kpa");
    if (reg.contains("rate_limit_kpa_per_s"))
      m.pressure_rate_kpa_per_s = number(reg, "regulator.", "rate_limit_kpa_per_s");
  }
  const auto& len = at(j, "", "length");
  m.length_lag_s = number(len, "length.", "lag_s");
  // Optional (files written before the creep term have first-order length dynamics).
  m.creep_fraction =
      len.contains("creep_fraction") ? number(len, "length.", "creep_fraction") : 0.0;
  m.creep_time_s = len.contains("creep_time_s") ? number(len, "length.", "creep_time_s")
                                                : std::max(4.0, m.length_lag_s);
  const auto& sm = at(j, "", "static_map");
  const nlohmann::json& form = at(sm, "static_map.", "form");
  if (!form.is_string() || form.get<std::string>() != "logistic-basis")
    throw ModelError(name, "static_map.form", "expected \"logistic-basis\", got " + form.dump());
  m.offset_mm = number(sm, "static_map.", "offset_mm");
  m.load_slope_mm_per_n = number(sm, "static_map.", "load_slope_mm_per_n");
  m.load_ref_n = number(sm, "static_map.", "load_ref_n");
  m.width_kpa = number(sm, "static_map.", "width_kpa");
  m.centers_kpa = vec(sm, "static_map.", "centers_kpa");
  m.low_load_mm = vec(sm, "static_map.", "low_load_mm");
  m.high_load_mm = vec(sm, "static_map.", "high_load_mm");
  if (j.contains("hysteresis")) {  // optional: files without it have no hysteresis term
    const auto& hy = j["hysteresis"];
    const nlohmann::json& hform = at(hy, "hysteresis.", "form");
    if (!hform.is_string() || hform.get<std::string>() != "play-operators")
      throw ModelError(name, "hysteresis.form", "expected \"play-operators\", got " + hform.dump());
    m.hysteresis_play_mm = vec(hy, "hysteresis.", "play_mm");
    m.hysteresis_weights = vec(hy, "hysteresis.", "weights");
    m.hysteresis_pressure_kpa = number(hy, "hysteresis.", "pressure_kpa");
  }
  if (j.contains("fit") && j["fit"].is_object()) {
    const auto& fit = j["fit"];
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
        throw ModelError(name, field, "expected [min, max], two numbers, found " + v.dump());
      lo = v[0].get<double>();
      hi = v[1].get<double>();
      if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
        throw ModelError(name, field, "expected finite min <= max, found " + v.dump());
    };
    range("pressure_range_kpa", m.fit_pressure_min_kpa, m.fit_pressure_max_kpa);
    range("load_range_n", m.fit_load_min_n, m.fit_load_max_n);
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

// ---------------------------------------------------------------- identification

void IdentifySettings::validate() const {
  validate_fields(*this);
  if (regulator_from) regulator_from->validate();
}

namespace {

// min 0.5 x'Gx - b'x with x_i >= 0 for i >= n_free (Lawson-Hanson active set on the normal
// equations; the first n_free variables are unconstrained).
Eigen::VectorXd nnls(const Eigen::MatrixXd& G, const Eigen::VectorXd& b, int n_free) {
  const int n = static_cast<int>(b.size());
  std::vector<bool> passive(static_cast<std::size_t>(n), false);
  for (int i = 0; i < n_free; ++i) passive[static_cast<std::size_t>(i)] = true;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  auto solve_passive = [&]() {
    std::vector<int> idx;
    for (int i = 0; i < n; ++i)
      if (passive[static_cast<std::size_t>(i)]) idx.push_back(i);
    Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
    if (idx.empty()) return s;
    const int k = static_cast<int>(idx.size());
    Eigen::MatrixXd Gp(k, k);
    Eigen::VectorXd bp(k);
    for (int a = 0; a < k; ++a) {
      bp(a) = b(idx[static_cast<std::size_t>(a)]);
      for (int c = 0; c < k; ++c)
        Gp(a, c) = G(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(c)]);
    }
    const Eigen::VectorXd sp = Gp.ldlt().solve(bp);
    for (int a = 0; a < k; ++a) s(idx[static_cast<std::size_t>(a)]) = sp(a);
    return s;
  };
  x = solve_passive();
  const double tol = 1e-12 * (1.0 + b.cwiseAbs().maxCoeff());
  for (int outer = 0; outer < 10 * n; ++outer) {
    const Eigen::VectorXd w = b - G * x;
    int best = -1;
    double best_w = tol;
    for (int i = n_free; i < n; ++i)
      if (!passive[static_cast<std::size_t>(i)] && w(i) > best_w) {
        best_w = w(i);
        best = i;
      }
    if (best < 0) break;
    passive[static_cast<std::size_t>(best)] = true;
    for (int inner = 0; inner < 10 * n; ++inner) {
      const Eigen::VectorXd s = solve_passive();
      double alpha = 1.0;
      int drop = -1;
      for (int i = n_free; i < n; ++i) {
        if (passive[static_cast<std::size_t>(i)] && s(i) <= 0.0) {
          const double a = x(i) / (x(i) - s(i));
          if (a < alpha) {
            alpha = a;
            drop = i;
          }
        }
      }
      if (drop < 0) {
        x = s;
        break;
      }
      x += alpha * (s - x);
      for (int i = n_free; i < n; ++i)
        if (passive[static_cast<std::size_t>(i)] && x(i) <= 1e-14) {
          passive[static_cast<std::size_t>(i)] = false;
          x(i) = 0.0;
        }
    }
  }
  for (int i = n_free; i < n; ++i) x(i) = std::max(0.0, x(i));
  return x;
}

struct RunData {
  std::vector<double> t, u, p, f, l;
};

// Mean squared one-step pressure prediction error over every run for a dead time d at period
// ts; predict(p_k, u_old, u_new, phi) is the model's p_{k+1}. Rig-log convention
// (pamctl/sample.hpp): row k+1's command is the one applied during (t_k, t_k+1]. Delayed by
// d = (m + phi) periods, the regulator sees u[k-m] for the first phi of the interval and
// u[k+1-m] for the rest.
template <class Predict>
double one_step_pressure_mse(const std::vector<RunData>& runs, double ts, double d,
                             const Predict& predict, std::size_t* count) {
  const int m = static_cast<int>(std::floor(d / ts + 1e-9));
  const double phi = d / ts - m;
  const auto um = static_cast<std::size_t>(m);
  double sse = 0.0;
  std::size_t n = 0;
  for (const RunData& r : runs)
    for (std::size_t k = um; k + 1 < r.p.size(); ++k) {
      const double e = r.p[k + 1] - predict(r.p[k], r.u[k - um], r.u[k + 1 - um], phi);
      sse += e * e;
      ++n;
    }
  if (count) *count = n;
  return n ? sse / static_cast<double>(n) : std::numeric_limits<double>::infinity();
}

// One lag tau for both directions (ZOH command, exact).
double pressure_residual(const std::vector<RunData>& runs, double ts, double d, double tau,
                         std::size_t* count) {
  const double a = std::exp(-ts / tau);
  return one_step_pressure_mse(
      runs, ts, d,
      [&](double p, double u_old, double u_new, double phi) {
        const double a1 = std::pow(a, 1.0 - phi);
        return a * p + (a1 - a) * u_old + (1.0 - a1) * u_new;
      },
      count);
}

// Separate fill and exhaust lags (the two-stage step of the dead time's split interval, as the
// MPC's regulator rows).
double pressure_residual_asymmetric(const std::vector<RunData>& runs, double ts, double d,
                                    double tau_fill, double tau_exhaust, double blend_kpa,
                                    double rate_kpa_per_s) {
  const double kf = 1.0 / tau_fill;
  const double ke = 1.0 / tau_exhaust;
  return one_step_pressure_mse(
      runs, ts, d,
      [&](double p, double u_old, double u_new, double phi) {
        double q = p;
        if (phi > 1e-9)
          q = detail::regulator_stage_limited(q, u_old, phi * ts, kf, ke, blend_kpa,
                                              rate_kpa_per_s);
        return detail::regulator_stage_limited(q, u_new, (1.0 - phi) * ts, kf, ke, blend_kpa,
                                               rate_kpa_per_s);
      },
      nullptr);
}

// The regulator (dead time by a grid of quarter periods and one lag, golden-section refined;
// then the slew-rate limit and separate fill and exhaust lags, each kept only if clearly
// better) by the one-step pressure error from command_kpa to pressure_kpa.
void fit_regulator(const std::vector<RunData>& runs, double ts, const IdentifySettings& settings,
                   PlantModel& m) {
  double best_sse = std::numeric_limits<double>::infinity();
  double best_d = 0.0;
  double best_tau = 0.1;
  const int n_d = static_cast<int>(std::floor(settings.max_dead_time_s / (ts / 4.0))) + 1;
  for (int i = 0; i < n_d; ++i) {
    const double d = i * ts / 4.0;
    for (int k = 0; k < 50; ++k) {
      const double tau = 0.005 * std::pow(5.0 / 0.005, k / 49.0);
      const double sse = pressure_residual(runs, ts, d, tau, nullptr);
      if (sse < best_sse) {
        best_sse = sse;
        best_d = d;
        best_tau = tau;
      }
    }
  }
  {
    double lo = std::log(best_tau) - 0.15;
    double hi = std::log(best_tau) + 0.15;
    for (int it = 0; it < 40; ++it) {
      const double a = lo + 0.382 * (hi - lo);
      const double b = lo + 0.618 * (hi - lo);
      if (pressure_residual(runs, ts, best_d, std::exp(a), nullptr) <
          pressure_residual(runs, ts, best_d, std::exp(b), nullptr))
        hi = b;
      else
        lo = a;
    }
    best_tau = std::exp(0.5 * (lo + hi));
    best_sse = pressure_residual(runs, ts, best_d, best_tau, nullptr);
  }
  m.dead_time_s = best_d;
  m.pressure_lag_s = best_tau;
  m.exhaust_lag_s = best_tau;
  m.lag_blend_kpa = settings.lag_blend_kpa;
  m.fit_pressure_rmse_kpa = std::sqrt(best_sse);
  {
    // Then the slew-rate limit and separate fill and exhaust lags, each kept only if it lowers
    // the one-step mean square clearly (relative gain >= asymmetry_min_gain).
    const double keep = 1.0 - settings.asymmetry_min_gain;
    const double inf = std::numeric_limits<double>::infinity();
    double lf = std::log(best_tau);  // log fill lag
    double le = lf;                  // log exhaust lag
    double rate = inf;
    auto cost = [&](double a, double b, double r) {
      return pressure_residual_asymmetric(runs, ts, best_d, std::exp(a), std::exp(b),
                                          settings.lag_blend_kpa, r);
    };
    // Golden section of f on [lo, hi]; returns the minimiser.
    auto golden = [](double lo, double hi, int iters, auto&& f) {
      double a = lo + 0.382 * (hi - lo);
      double b = lo + 0.618 * (hi - lo);
      double fa = f(a);
      double fb = f(b);
      for (int it = 0; it < iters; ++it) {
        if (fa < fb) {
          hi = b;
          b = a;
          fb = fa;
          a = lo + 0.382 * (hi - lo);
          fa = f(a);
        } else {
          lo = a;
          a = b;
          fa = fb;
          b = lo + 0.618 * (hi - lo);
          fb = f(b);
        }
      }
      return 0.5 * (lo + hi);
    };
    // Lags by coordinate descent on (log fill, log exhaust) from the current values.
    auto fit_lags = [&](bool asymmetric) {
      double half = 0.5;
      for (int round = 0; round < (asymmetric ? 4 : 2); ++round, half *= 0.4) {
        if (!asymmetric) {
          lf = le = golden(lf - half, lf + half, 20, [&](double x) { return cost(x, x, rate); });
          continue;
        }
        lf = golden(lf - half, lf + half, 20, [&](double x) { return cost(x, le, rate); });
        le = golden(le - half, le + half, 20, [&](double x) { return cost(lf, x, rate); });
      }
    };
    double sse = best_sse;
    const bool asym = settings.fit_asymmetric_lag;
    fit_lags(asym);  // fill and exhaust lags, no rate limit
    double sse_lags = cost(lf, le, rate);
    if (settings.fit_rate_limit) {
      // A rate from 10 to 10^5 kPa/s (log) with these lags, the lags again with it, the rate
      // again; kept only if clearly better than no limit.
      const double lf0 = lf;
      const double le0 = le;
      // The cost is flat above the largest rate in the data: a grid first, then golden
      // section between the best point's neighbours.
      auto fit_rate = [&](double lo, double hi) {
        const int n_grid = 24;
        const double step = (std::log(hi) - std::log(lo)) / (n_grid - 1);
        int best_i = 0;
        double best_c = inf;
        for (int i = 0; i < n_grid; ++i) {
          const double c = cost(lf, le, std::exp(std::log(lo) + i * step));
          if (c < best_c) {
            best_c = c;
            best_i = i;
          }
        }
        const double x0 = std::log(lo) + best_i * step;
        rate = std::exp(
            golden(x0 - step, x0 + step, 16, [&](double x) { return cost(lf, le, std::exp(x)); }));
      };
      fit_rate(10.0, 1e5);
      fit_lags(asym);
      fit_rate(rate / 2.0, rate * 2.0);
      const double sse_rate = cost(lf, le, rate);
      if (sse_rate <= keep * sse_lags) {
        sse_lags = sse_rate;
      } else {
        rate = inf;
        lf = lf0;
        le = le0;
      }
    }
    if (asym) {
      // Separate lags only if clearly better than one shared lag (with the same rate limit).
      const double lf_a = lf;
      const double le_a = le;
      lf = le = 0.5 * (lf + le);
      fit_lags(false);
      const double sse_sym = cost(lf, le, rate);
      if (sse_lags <= keep * sse_sym) {
        lf = lf_a;
        le = le_a;
      } else {
        sse_lags = sse_sym;
      }
    }
    // The dead time again with the final regulator (the grid used one lag and no rate limit,
    // which can shift it by a quarter sample): move to a better neighbour, refit the lags.
    const bool two_lags = lf != le;
    const double d_grid = best_d;
    for (int move = 0; move < 4; ++move) {
      const double d0 = best_d;
      double best_move = sse_lags;
      double d_move = d0;
      for (double dd : {d0 - ts / 4.0, d0 + ts / 4.0}) {
        if (dd < -1e-12 || dd > settings.max_dead_time_s + 1e-12) continue;
        best_d = std::max(0.0, dd);
        const double c = cost(lf, le, rate);
        if (c < best_move) {
          best_move = c;
          d_move = best_d;
        }
      }
      best_d = d_move;
      if (d_move == d0) break;
      fit_lags(two_lags);
      sse_lags = cost(lf, le, rate);
    }
    sse = std::min(sse, sse_lags);
    if (sse_lags > best_sse) {  // never worse than the grid's shared lag
      lf = le = std::log(best_tau);
      rate = inf;
      best_d = d_grid;
    }
    m.dead_time_s = best_d;
    m.pressure_lag_s = std::exp(lf);
    m.exhaust_lag_s = std::exp(le);
    m.pressure_rate_kpa_per_s = rate;
    m.fit_pressure_rmse_kpa = std::sqrt(sse);
  }
}

}  // namespace

PlantModel identify_plant(const Dataset& data, const std::string& name,
                          const IdentifySettings& settings) {
  settings.validate();
  for (const char* c : {col::kTime, col::kPressure, col::kLoad, col::kLength}) {
    if (data.has_numeric(c)) continue;
    // The columns the data have, and the nearest one (a misspelt header).
    const std::vector<std::string> names = data.column_names();
    std::string found;
    for (const auto& n : names) found += (found.empty() ? "'" : ", '") + n + "'";
    const std::string near = nearest_name(c, names);
    throw DataError(name, 0, c,
                    "identification needs column '" + std::string(c) + "', found the columns " +
                        found +
                        (near.empty() ? "" : " (found '" + near + "': did you mean '" + c + "'?)"));
  }
  // The regulator is fitted from the commands to the measured pressure, unless it is given.
  const bool fit_reg = !settings.regulator_from;
  if (fit_reg && !data.has_numeric(col::kCommand))
    throw DataError(name, 0, col::kCommand,
                    "identification fits the regulator from column 'command_kpa' to "
                    "'pressure_kpa', and the data have no 'command_kpa'; to identify the rest "
                    "from the pressure alone, take the regulator from another plant model "
                    "(pamctl identify --regulator-from PLANT.json; "
                    "IdentifySettings::regulator_from)");
  const auto& t = data.numeric(col::kTime);
  static const std::vector<double> kNoCommands;
  const auto& u = data.has_numeric(col::kCommand) ? data.numeric(col::kCommand) : kNoCommands;
  // Every row kept has a command: when the regulator is fitted, rows without one are left
  // out below; with a given regulator the commands are only used (to check it) if complete.
  const bool have_commands =
      fit_reg ||
      (!u.empty() && std::all_of(u.begin(), u.end(), [](double v) { return std::isfinite(v); }));
  const auto& p = data.numeric(col::kPressure);
  const auto& f = data.numeric(col::kLoad);
  const auto& l = data.numeric(col::kLength);
  std::vector<RunData> runs;
  std::vector<double> dts;
  double p_max = 0.0;
  double f_max = 0.0;
  // The pressures and loads the fit sees (kept rows, interpolated ones included).
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double p_lo = kInf, p_hi = -kInf, f_lo = kInf, f_hi = -kInf;
  std::size_t skipped = 0;
  std::size_t interpolated = 0;
  long first_missing = -1;
  const char* first_column = "";
  // The first value a row misses (nullptr: complete); a missing time cannot be bridged.
  const auto missing = [&](std::size_t i) -> const char* {
    return !std::isfinite(t[i])              ? col::kTime
           : fit_reg && !std::isfinite(u[i]) ? col::kCommand
           : !std::isfinite(p[i])            ? col::kPressure
           : !std::isfinite(f[i])            ? col::kLoad
           : !std::isfinite(l[i])            ? col::kLength
                                             : nullptr;
  };
  for (const RunRange& rr : data.runs()) {
    RunData r;
    // A gap too long to bridge ends the piece of the run before it.
    const auto close_piece = [&] {
      if (r.t.size() >= 3) runs.push_back(std::move(r));
      r = RunData{};
    };
    const auto keep = [&](double ti, double ui, double pi, double fi, double li) {
      if (!r.t.empty()) dts.push_back(ti - r.t.back());
      r.t.push_back(ti);
      if (have_commands) r.u.push_back(ui);
      r.p.push_back(pi);
      r.f.push_back(fi);
      r.l.push_back(li);
      p_max = std::max(p_max, pi);
      f_max = std::max(f_max, fi);
      p_lo = std::min(p_lo, pi);
      p_hi = std::max(p_hi, pi);
      f_lo = std::min(f_lo, fi);
      f_hi = std::max(f_hi, fi);
    };
    for (std::size_t i = rr.begin; i < rr.end;) {
      if (missing(i) == nullptr) {
        keep(t[i], have_commands ? u[i] : 0.0, p[i], f[i], l[i]);
        ++i;
        continue;
      }
      // A gap [i, j): rows missing something, up to the next complete row j of the run.
      std::size_t j = i;
      bool timed = true;
      while (j < rr.end && missing(j) != nullptr) {
        timed = timed && std::isfinite(t[j]);
        ++j;
      }
      if (first_missing < 0) {
        first_missing = static_cast<long>(i);
        first_column = missing(i);
      }
      const bool bridge =
          timed && !r.t.empty() && j < rr.end && t[j] - r.t.back() <= settings.max_gap_s;
      if (!bridge) {
        skipped += j - i;
        close_piece();
        i = j;
        continue;
      }
      // Linear in time between the last kept row before the gap and row j, for each value a
      // row misses (the anchors are taken before the gap's rows are kept).
      const double t0 = r.t.back(), t1 = t[j];
      const double u0 = have_commands ? r.u.back() : 0.0, p0 = r.p.back(), f0 = r.f.back(),
                   l0 = r.l.back();
      const auto fill = [&](double v, double v0, double v1, double ti) {
        return std::isfinite(v) ? v : v0 + (v1 - v0) * (ti - t0) / (t1 - t0);
      };
      for (std::size_t k = i; k < j; ++k)
        keep(t[k], have_commands ? fill(u[k], u0, u[j], t[k]) : 0.0, fill(p[k], p0, p[j], t[k]),
             fill(f[k], f0, f[j], t[k]), fill(l[k], l0, l[j], t[k]));
      interpolated += j - i;
      i = j;
    }
    close_piece();
  }
  if (dts.size() < 50)
    throw DataError(
        name, 0, col::kTime,
        "identification needs at least 50 rows, got " + std::to_string(dts.size() + runs.size()));
  std::nth_element(dts.begin(), dts.begin() + static_cast<long>(dts.size() / 2), dts.end());
  const double ts = dts[dts.size() / 2];
  if (!(ts > 0.0)) throw DataError(name, 0, col::kTime, "time_s does not increase");
  if (p_max < 50.0)
    throw DataError(name, 0, col::kPressure,
                    "the pressure never exceeds " + num(p_max) +
                        " kPa; identification needs data spanning at least 0-50 kPa");

  PlantModel m;
  m.source = name;
  m.fit_rows_interpolated = interpolated;
  m.fit_rows_skipped = skipped;
  m.fit_first_missing_row = first_missing;
  m.fit_first_missing_column = first_column;
  m.fit_pressure_min_kpa = p_lo;
  m.fit_pressure_max_kpa = p_hi;
  m.fit_load_min_n = f_lo;
  m.fit_load_max_n = f_hi;
  if (settings.regulator_from) {
    const PlantModel& g = *settings.regulator_from;
    m.dead_time_s = g.dead_time_s;
    m.pressure_lag_s = g.pressure_lag_s;
    m.exhaust_lag_s = g.exhaust_lag_s;
    m.lag_blend_kpa = g.lag_blend_kpa;
    m.pressure_rate_kpa_per_s = g.pressure_rate_kpa_per_s;
    // Its one-step error on these data, where they have every command (else not measured).
    if (have_commands)
      m.fit_pressure_rmse_kpa = std::sqrt(
          pressure_residual_asymmetric(runs, ts, g.dead_time_s, g.pressure_lag_s, g.exhaust_lag_s,
                                       g.lag_blend_kpa, g.pressure_rate_kpa_per_s));
    m.source = name + " (regulator from " + (g.source.empty() ? "a given model" : g.source) + ")";
  } else {
    fit_regulator(runs, ts, settings, m);
  }

  // --- Static map and length dynamics (output error). For given lags and creep fraction the
  // model length is a linear filter of l_ss(p, F), hence linear in (offset, load slope, a, b):
  // filter every feature column through the length dynamics and solve one NNLS.
  const int nb = settings.basis_size;
  m.centers_kpa.resize(static_cast<std::size_t>(nb));
  for (int j = 0; j < nb; ++j) m.centers_kpa[static_cast<std::size_t>(j)] = p_max * j / (nb - 1);
  m.width_kpa = p_max / (nb - 1);
  m.load_ref_n = std::max(0.5, f_max);
  const int nx = 2 + 2 * nb;
  auto features = [&](double pk, double fk, double* row) {
    const double fr = std::clamp(fk / m.load_ref_n, 0.0, 1.0);
    row[0] = 1.0;
    row[1] = fk;
    for (int j = 0; j < nb; ++j) {
      const double c = m.centers_kpa[static_cast<std::size_t>(j)];
      const double phi = sigmoid((pk - c) / m.width_kpa) - sigmoid(-c / m.width_kpa);
      row[2 + j] = -(1.0 - fr) * phi;
      row[2 + nb + j] = -fr * phi;
    }
  };
  // Feature rows of every sample, computed once.
  std::vector<Eigen::MatrixXd> feat;
  for (const RunData& r : runs) {
    Eigen::MatrixXd x(nx, static_cast<Eigen::Index>(r.l.size()));
    for (std::size_t i = 0; i < r.l.size(); ++i)
      features(r.p[i], r.f[i], x.col(static_cast<Eigen::Index>(i)).data());
    feat.push_back(std::move(x));
  }
  struct Candidate {
    double lag_s, creep, creep_s;
  };
  double best_score = std::numeric_limits<double>::infinity();
  const int pred_steps = static_cast<int>(std::lround(settings.prediction_horizon_s / ts));
  std::vector<double> y_model;
  // Where the pressure stays within hold_band_kpa of its value at each sample: with the
  // pressure held, the length still moves only by creep (hysteresis does not act), so the
  // predicted change over such windows separates creep from the braid's hysteresis.
  std::vector<std::vector<std::size_t>> hold_end;
  for (const RunData& r : runs) {
    std::vector<std::size_t> e(r.p.size(), 0);
    for (std::size_t i = 0; i < r.p.size(); ++i) {
      std::size_t j = i;
      if (settings.hold_band_kpa > 0.0) {
        while (j + 1 < r.p.size() && j < i + static_cast<std::size_t>(pred_steps) &&
               std::abs(r.p[j + 1] - r.p[i]) <= settings.hold_band_kpa)
          ++j;
      } else {
        j = r.p.size();
      }
      e[i] = j;
    }
    hold_end.push_back(std::move(e));
  }
  PlantModel best = m;
  Eigen::MatrixXd G(nx, nx);
  Eigen::VectorXd b(nx), xf(nx), xc(nx), z(nx);
  auto evaluate = [&](const Candidate& c) {
    const double a = std::exp(-ts / c.lag_s);
    const double ac = std::exp(-ts / c.creep_s);
    G.setZero();
    b.setZero();
    for (std::size_t ri = 0; ri < runs.size(); ++ri) {
      const RunData& r = runs[ri];
      const Eigen::MatrixXd& x = feat[ri];
      xf = x.col(0);  // the run starts at rest: both states at the first sample's l_ss
      xc = xf;
      for (std::size_t i = 1; i < r.l.size(); ++i) {
        xf = a * xf + (1.0 - a) * x.col(static_cast<Eigen::Index>(i));
        xc = ac * xc + (1.0 - ac) * x.col(static_cast<Eigen::Index>(i));
        z = (1.0 - c.creep) * xf + c.creep * xc;
        G.selfadjointView<Eigen::Lower>().rankUpdate(z);
        b += r.l[i] * z;
      }
    }
    Eigen::MatrixXd Gs = G.selfadjointView<Eigen::Lower>();
    const double scale = Gs.diagonal().mean();
    Gs.diagonal().tail(2 * nb).array() += settings.ridge * scale;
    const Eigen::VectorXd w = nnls(Gs, b, 2);
    PlantModel cand = m;
    cand.length_lag_s = c.lag_s;
    cand.creep_fraction = c.creep;
    cand.creep_time_s = c.creep_s;
    cand.offset_mm = w(0);
    cand.load_slope_mm_per_n = w(1);
    cand.low_load_mm.assign(w.data() + 2, w.data() + 2 + nb);
    cand.high_load_mm.assign(w.data() + 2 + nb, w.data() + 2 + 2 * nb);
    // Free-run simulation driven by the measured pressure (the same filter, on l_ss).
    double sse = 0.0;
    double sse_static = 0.0;
    double sse_pred = 0.0;
    std::size_t n = 0;
    std::size_t n_pred = 0;
    for (const RunData& r : runs) {
      double f = cand.static_length_mm(r.p[0], r.f[0]);
      double k = f;
      y_model.assign(r.l.size(), 0.0);
      y_model[0] = f;
      for (std::size_t i = 1; i < r.l.size(); ++i) {
        const double lss = cand.static_length_mm(r.p[i], r.f[i]);
        f = a * f + (1.0 - a) * lss;
        k = ac * k + (1.0 - ac) * lss;
        y_model[i] = (1.0 - c.creep) * f + c.creep * k;
        const double e = y_model[i] - r.l[i];
        sse += e * e;
        sse_static += (lss - r.l[i]) * (lss - r.l[i]);
        ++n;
      }
      // The MPC predicts from the measured length, its offset from the model held (the
      // output disturbance): the error of the predicted change over the horizon.
      const std::vector<std::size_t>& hold = hold_end[static_cast<std::size_t>(&r - runs.data())];
      for (std::size_t i = 0; pred_steps > 0 && i < r.l.size(); ++i)
        for (int q = 1; q <= 4; ++q) {
          const std::size_t j = i + static_cast<std::size_t>(q * pred_steps / 4);
          if (j >= r.l.size() || j > hold[i]) break;
          const double e = (y_model[j] - y_model[i]) - (r.l[j] - r.l[i]);
          sse_pred += e * e;
          ++n_pred;
        }
    }
    const double rmse = std::sqrt(sse / static_cast<double>(n));
    const double score =
        n_pred > 0 ? std::sqrt(sse_pred / static_cast<double>(n_pred)) : rmse;  // selection
    if (score < best_score) {
      best_score = score;
      best = cand;
      best.fit_simulation_rmse_mm = rmse;
      best.fit_static_rmse_mm = std::sqrt(sse_static / static_cast<double>(n));
    }
    return score;
  };
  // Coarse grid, then coordinate refinement around the best candidate.
  const double lag_min = std::max(0.005, 0.2 * ts);
  std::vector<double> creeps = {0.0};
  std::vector<double> creep_times = {4.0};
  if (settings.fit_creep) {
    creeps = {0.0, 0.15, 0.3, 0.45, 0.6};
    creep_times = {1.5, 3.0, 6.0, 12.0};
  }
  Candidate cur{0.1, 0.0, 4.0};
  double cur_rmse = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 10; ++k) {
    const double lag = lag_min * std::pow(1.5 / lag_min, k / 9.0);
    for (double c : creeps)
      for (double tc : creep_times) {
        if (c == 0.0 && tc != creep_times.front()) continue;
        const Candidate cand{lag, c, std::max(tc, 2.0 * lag)};
        const double e = evaluate(cand);
        if (e < cur_rmse) {
          cur_rmse = e;
          cur = cand;
        }
      }
  }
  double step_log = std::log(1.5 / lag_min) / 9.0;
  double step_c = 0.075;
  double step_tc = std::log(2.0) / 2.0;
  for (int it = 0; it < 6; ++it) {
    for (int dim = 0; dim < (settings.fit_creep ? 3 : 1); ++dim) {
      for (int sign : {-1, 1}) {
        Candidate cand = cur;
        if (dim == 0) cand.lag_s = std::max(lag_min, cur.lag_s * std::exp(sign * step_log));
        if (dim == 1) cand.creep = std::clamp(cur.creep + sign * step_c, 0.0, 0.9);
        if (dim == 2) cand.creep_s = std::min(1000.0, cur.creep_s * std::exp(sign * step_tc));
        cand.creep_s = std::max(cand.creep_s, 2.0 * cand.lag_s);
        const double e = evaluate(cand);
        if (e < cur_rmse) {
          cur_rmse = e;
          cur = cand;
        }
      }
    }
    step_log *= 0.5;
    step_c *= 0.5;
    step_tc *= 0.5;
  }
  if (best.creep_fraction == 0.0) best.creep_time_s = std::max(4.0, best.length_lag_s);

  // --- Hysteresis (optional): a Prandtl-Ishlinskii term fitted to what the length model leaves.
  // Plays spread over the data's length span; for each pressure scale on a grid the term is
  // linear in the weights (the play states follow the model's static length, which does not
  // depend on them): one NNLS each, the best kept if clearly better. The criterion is the
  // MPC's, as for the length dynamics: the error of the length change over 1/4 ... 4/4 of the
  // prediction horizon (its offset is the disturbance estimate's); with no horizon, the
  // free-run error.
  if (settings.fit_hysteresis) {
    double l_lo = std::numeric_limits<double>::infinity();
    double l_hi = -l_lo;
    for (const RunData& r : runs)
      for (double v : r.l) {
        l_lo = std::min(l_lo, v);
        l_hi = std::max(l_hi, v);
      }
    constexpr int nh = 6;
    const double fractions[nh] = {0.02, 0.05, 0.1, 0.15, 0.22, 0.3};
    std::vector<double> plays(nh);
    for (int i = 0; i < nh; ++i) plays[static_cast<std::size_t>(i)] = fractions[i] * (l_hi - l_lo);
    // Free-run residual and static length of every sample under the chosen model.
    const double a = std::exp(-ts / best.length_lag_s);
    const double ac = std::exp(-ts / best.creep_time_s);
    const double c = best.creep_fraction;
    std::vector<std::vector<double>> residual(runs.size()), lss_run(runs.size());
    for (std::size_t ri = 0; ri < runs.size(); ++ri) {
      const RunData& r = runs[ri];
      double f = best.static_length_mm(r.p[0], r.f[0]);
      double k = f;
      residual[ri].assign(r.l.size(), r.l[0] - f);
      lss_run[ri].assign(r.l.size(), f);
      for (std::size_t i = 1; i < r.l.size(); ++i) {
        const double lss = best.static_length_mm(r.p[i], r.f[i]);
        f = a * f + (1.0 - a) * lss;
        k = ac * k + (1.0 - ac) * lss;
        lss_run[ri][i] = lss;
        residual[ri][i] = r.l[i] - ((1.0 - c) * f + c * k);
      }
    }
    // Pairs (i, j) whose error counts: changes over the horizon's quarters, or levels.
    auto for_pairs = [&](std::size_t n, auto&& use) {
      for (std::size_t i = 0; i < n; ++i) {
        if (pred_steps <= 0) {
          use(i, i);
          continue;
        }
        for (int q = 1; q <= 4; ++q) {
          const std::size_t j = i + static_cast<std::size_t>(q * pred_steps / 4);
          if (j >= n) break;
          use(i, j);
        }
      }
    };
    double sse0 = 0.0;
    for (std::size_t ri = 0; ri < runs.size(); ++ri) {
      const std::vector<double>& e = residual[ri];
      for_pairs(e.size(), [&](std::size_t i, std::size_t j) {
        const double d = pred_steps > 0 ? e[j] - e[i] : e[i];
        sse0 += d * d;
      });
    }
    double best_sse = sse0;
    Eigen::VectorXd best_w;
    double best_ph = best.hysteresis_pressure_kpa;
    Eigen::MatrixXd Gh(nh, nh);
    Eigen::MatrixXd feat;
    Eigen::VectorXd bh(nh), zh(nh), df(nh);
    for (double ph_fraction : {0.05, 0.1, 0.2, 0.4, 0.8}) {
      const double ph = ph_fraction * p_max;
      Gh.setZero();
      bh.setZero();
      for (std::size_t ri = 0; ri < runs.size(); ++ri) {
        const RunData& r = runs[ri];
        const std::vector<double>& e = residual[ri];
        feat.resize(nh, static_cast<Eigen::Index>(r.l.size()));
        zh.setConstant(lss_run[ri][0]);
        for (std::size_t i = 0; i < r.l.size(); ++i) {
          const double lss = lss_run[ri][i];
          const double pp = std::max(0.0, r.p[i]);
          for (int j = 0; j < nh; ++j) {
            const double rj = plays[static_cast<std::size_t>(j)];
            zh(j) = std::clamp(zh(j), lss - rj, lss + rj);
            feat(j, static_cast<Eigen::Index>(i)) = pp / (pp + ph) * (zh(j) - lss);
          }
        }
        for_pairs(e.size(), [&](std::size_t i, std::size_t j) {
          const auto ci = static_cast<Eigen::Index>(i);
          const auto cj = static_cast<Eigen::Index>(j);
          double d;
          if (pred_steps > 0) {
            df = feat.col(cj) - feat.col(ci);
            d = e[j] - e[i];
          } else {
            df = feat.col(ci);
            d = e[i];
          }
          Gh.selfadjointView<Eigen::Lower>().rankUpdate(df);
          bh += d * df;
        });
      }
      Eigen::MatrixXd Gs = Gh.selfadjointView<Eigen::Lower>();
      Gs.diagonal().array() += settings.ridge * Gs.diagonal().mean() + 1e-12;
      const Eigen::VectorXd w = nnls(Gs, bh, 0);
      const double sse = sse0 - 2.0 * w.dot(bh) + w.dot(Gs * w);
      if (sse < best_sse) {
        best_sse = sse;
        best_w = w;
        best_ph = ph;
      }
    }
    if (best_w.size() == nh && best_sse <= (1.0 - settings.hysteresis_min_gain) * sse0) {
      for (int j = 0; j < nh; ++j)
        if (best_w(j) > 1e-9) {
          best.hysteresis_play_mm.push_back(plays[static_cast<std::size_t>(j)]);
          best.hysteresis_weights.push_back(best_w(j));
        }
      best.hysteresis_pressure_kpa = best_ph;
    }
  }
  best.validate();
  return best;
}

// ---------------------------------------------------------------- ModelPlant

namespace {
constexpr double kPlantStepS = 0.001;
}

ModelPlant::ModelPlant(PlantModel model, double length_noise_mm, double pressure_noise_kpa)
    : model_(std::move(model)),
      length_noise_mm_(length_noise_mm),
      pressure_noise_kpa_(pressure_noise_kpa) {
  model_.validate();
  delay_.assign(static_cast<std::size_t>(std::lround(model_.dead_time_s / kPlantStepS)) + 1, 0.0);
  reset(0);
}

void ModelPlant::reset(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  std::fill(delay_.begin(), delay_.end(), 0.0);
  delay_head_ = 0;
  time_s_ = 0.0;
  pressure_kpa_ = 0.0;
  fast_mm_ = model_.static_length_mm(0.0, profile_.at(0.0));
  creep_mm_ = fast_mm_;
  std::fill(std::begin(play_mm_), std::end(play_mm_), fast_mm_);
  hysteresis_mm_ = 0.0;
}

Sample ModelPlant::step(double command_kpa, double dt_s) noexcept {
  const double u_cmd = std::isfinite(command_kpa) ? std::clamp(command_kpa, 0.0, 300.0) : 0.0;
  const long n = std::max(1L, std::lround(dt_s / kPlantStepS));
  const double h = dt_s / static_cast<double>(n);
  const double al = std::exp(-h / model_.length_lag_s);
  const double ac = std::exp(-h / model_.creep_time_s);
  for (long i = 0; i < n; ++i) {
    // Ring buffer: the oldest entry is the command from dead_time_s ago.
    delay_[delay_head_] = u_cmd;
    delay_head_ = (delay_head_ + 1) % delay_.size();
    const double u_delayed = delay_[delay_head_];
    pressure_kpa_ = model_.regulator_step_kpa(pressure_kpa_, u_delayed, h);
    time_s_ += h;
    const double load = profile_.at(time_s_);
    const double lss = model_.static_length_mm(pressure_kpa_, load);
    fast_mm_ = al * fast_mm_ + (1.0 - al) * lss;
    creep_mm_ = ac * creep_mm_ + (1.0 - ac) * lss;
    hysteresis_mm_ = model_.hysteresis_step_mm(play_mm_, lss, pressure_kpa_);
  }
  Sample s;
  s.time_s = time_s_;
  s.command_kpa = command_kpa;
  s.load_n = profile_.at(time_s_);
  s.pressure_kpa = pressure_kpa_ + pressure_noise_kpa_ * normal_(rng_);
  const double c = model_.creep_fraction;
  s.length_mm =
      (1.0 - c) * fast_mm_ + c * creep_mm_ + hysteresis_mm_ + length_noise_mm_ * normal_(rng_);
  return s;
}

}  // namespace pamctl
