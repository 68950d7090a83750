// The plant file written and read from PlantModel::fields() (the list's JSON keys, walked by
// the one writer and reader of src/core/internal/pamctl/json_fields.hpp). Every check here is
// generated from the list: a field given a key is round-tripped, removed, mistyped at once.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/error.hpp>

namespace pamctl {
namespace {

using nlohmann::json;

// Bit-for-bit equality of doubles (0.0 and -0.0 differ, NaN equals the same NaN).
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class T>
bool same(const T& a, const T& b) {
  if constexpr (std::is_floating_point_v<T>) {
    return same_bits(a, b);
  } else if constexpr (std::is_same_v<T, std::vector<double>>) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!same_bits(a[i], b[i])) return false;
    return true;
  } else {
    return a == b;
  }
}

// The next double above v (0 becomes the smallest subnormal): a value no default has and
// that only an exact writer and reader keep.
double bump(double v) { return std::nextafter(v, std::numeric_limits<double>::infinity()); }

// simulated_rig() with every field the file holds moved off its value (each double by one ulp,
// each count to a new number), still valid.
PlantModel every_field_set() {
  PlantModel m = PlantModel::simulated_rig();
  PlantModel::fields().for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    T& v = m.*(f.member);
    if constexpr (std::is_floating_point_v<T>) {
      v = std::isfinite(v) ? bump(v) : 0.125;
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      for (double& x : v) x = bump(x);
    } else if constexpr (std::is_integral_v<T>) {
      v = static_cast<T>(7 + sizeof(T));
    }
  });
  m.fit_pressure_min_kpa = bump(1.0 / 3.0);
  m.fit_pressure_max_kpa = bump(250.0 / 3.0);
  m.fit_load_min_n = bump(0.1);
  m.fit_load_max_n = bump(2.7);
  m.validate();
  return m;
}

// The key path `path` ("a.b.c") of `j`.
json& at_path(json& j, const std::string& path) {
  json* node = &j;
  for (std::size_t start = 0; start <= path.size();) {
    const std::size_t end = std::min(path.find('.', start), path.size());
    node = &node->at(path.substr(start, end - start));
    start = end + 1;
  }
  return *node;
}

// Removes the key path `path` of `j`.
void erase_path(json& j, const std::string& path) {
  const auto dot = path.rfind('.');
  json& parent = dot == std::string::npos ? j : at_path(j, path.substr(0, dot));
  parent.erase(path.substr(dot == std::string::npos ? 0 : dot + 1));
}

// The ModelError parsing `text` gives; fails the test if it loads.
ModelError refusal(const std::string& text, const std::string& what) {
  try {
    (void)parse_plant_model(text, "bad.json");
  } catch (const ModelError& e) {
    EXPECT_EQ(e.file(), "bad.json") << what;
    return e;
  }
  ADD_FAILURE() << what << ": loaded";
  return ModelError("", "", "");
}

TEST(PlantFile, EveryListedFieldRoundTripsBitForBit) {
  const PlantModel m = every_field_set();
  const PlantModel back = parse_plant_model(to_json(m), "rt.json");
  const PlantModel defaults;
  int keyed = 0;
  PlantModel::fields().for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    if (f.json_key == nullptr || f.json_use == JsonUse::kWriteOnly) return;
    ++keyed;
    if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::vector<double>>) {
      // the value is not one a reader that skipped the key would leave
      EXPECT_FALSE(same(m.*(f.member), defaults.*(f.member))) << f.name;
      EXPECT_TRUE(same(back.*(f.member), m.*(f.member))) << f.name << " changed in the file";
    } else {
      ADD_FAILURE() << f.name << ": a key of a type this test does not compare";
    }
  });
  EXPECT_EQ(keyed, 30);  // 23 + the tuned PID block's 7
  // The hand-written rest of the file: the fit's ranges; the source is the name it was read as
  // and the data file's name is kept in fit.source.
  EXPECT_TRUE(same(back.fit_pressure_min_kpa, m.fit_pressure_min_kpa));
  EXPECT_TRUE(same(back.fit_pressure_max_kpa, m.fit_pressure_max_kpa));
  EXPECT_TRUE(same(back.fit_load_min_n, m.fit_load_min_n));
  EXPECT_TRUE(same(back.fit_load_max_n, m.fit_load_max_n));
  EXPECT_EQ(back.source, "rt.json");
  EXPECT_EQ(json::parse(to_json(m))["fit"]["source"], m.source);
  // Written again, the same bytes (the source aside).
  PlantModel again = back;
  again.source = m.source;
  EXPECT_EQ(to_json(again), to_json(m));
}

TEST(PlantFile, EachMissingOrMistypedKeyIsRefusedNamingItsPath) {
  const json good = json::parse(to_json(every_field_set()));
  int checked = 0;
  PlantModel::fields().for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    const bool read_strictly = f.json_use == JsonUse::kRequired ||
                               f.json_use == JsonUse::kOpensBlock ||
                               f.json_use == JsonUse::kOptional;
    if (f.json_key == nullptr || !read_strictly) return;
    const std::string key = f.json_key;
    ++checked;
    json j = good;
    erase_path(j, key);
    if (f.json_use == JsonUse::kOptional) {
      EXPECT_NO_THROW((void)parse_plant_model(j.dump(), "ok.json")) << key << " is optional";
    } else {
      const ModelError e = refusal(j.dump(), "without " + key);
      EXPECT_EQ(e.field(), key);
      EXPECT_NE(std::string(e.what()).find("missing field"), std::string::npos) << e.what();
    }
    j = good;
    at_path(j, key) = "text";
    const ModelError e = refusal(j.dump(), key + " as text");
    EXPECT_EQ(e.field(), key);
    const char* expected =
        std::is_same_v<T, std::vector<double>> ? "expected an array" : "expected a number";
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  });
  EXPECT_EQ(checked, 23);  // 18 + the PID block's 5 read strictly
}

TEST(PlantFile, OutOfRangeBlocksAndFixedKeysAreRefusedNamingThePath) {
  const json good = json::parse(to_json(PlantModel::simulated_rig()));
  auto field_of = [&](const std::string& path, const json& value) {
    json j = good;
    at_path(j, path) = value;
    return refusal(j.dump(), path).field();
  };
  // Ranges (validate(), on the key path).
  EXPECT_EQ(field_of("regulator.fill_lag_s", -0.1), "regulator.fill_lag_s");
  EXPECT_EQ(field_of("length.creep_fraction", 2.0), "length.creep_fraction");
  EXPECT_EQ(field_of("hysteresis.weights", json::array({1, 1})), "hysteresis.weights");
  // A block that is no object, a missing block, a wrong fixed key.
  EXPECT_EQ(field_of("length", 3), "length");
  json j = good;
  j.erase("static_map");
  EXPECT_EQ(refusal(j.dump(), "no static map").field(), "static_map");
  EXPECT_EQ(field_of("hysteresis.form", "spline"), "hysteresis.form");
  EXPECT_EQ(field_of("static_map.form", 1), "static_map.form");
  // An array element that is no number names the element.
  EXPECT_EQ(field_of("static_map.centers_kpa", json::array({0, "x"})), "static_map.centers_kpa[1]");
}

// The ranges are PlantModel::fields()'s (tests/core/test_fields.cpp tries each end); the
// messages name the key path, the value and the range in the file's words.
TEST(PlantFile, OutOfRangeMessagesNameTheKeyTheValueAndTheRange) {
  const json good = json::parse(to_json(PlantModel::simulated_rig()));
  auto what_of = [&](const std::string& path, const json& value) {
    json j = good;
    at_path(j, path) = value;
    const ModelError e = refusal(j.dump(), path);
    EXPECT_EQ(e.field(), path);
    return std::string(e.what());
  };
  auto has = [](const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
  };
  EXPECT_PRED2(has, what_of("regulator.fill_lag_s", -0.1),
               "'regulator.fill_lag_s': got -0.1, expected 0 < value <= 100 s");
  EXPECT_PRED2(has, what_of("regulator.dead_time_s", 6), "got 6, expected 0 <= value <= 5 s");
  EXPECT_PRED2(has, what_of("regulator.rate_limit_kpa_per_s", 0),
               "got 0, expected value > 0 kPa/s (absent: no limit)");
  json j = good;
  at_path(j, "length.lag_s") = 0.5;
  at_path(j, "length.creep_time_s") = 0.25;
  EXPECT_PRED2(has, std::string(refusal(j.dump(), "creep below the lag").what()),
               "'length.creep_time_s': got 0.25, expected length.lag_s (0.5) <= value <= 1000 s");
  EXPECT_PRED2(has, what_of("hysteresis.pressure_kpa", 0), "got 0, expected value > 0 kPa");
  // The tuned PID block: its ranges apply once it is there.
  j = good;
  j["pid"] = {{"kp_kpa_per_mm", 20.0},
              {"ki_kpa_per_mm_s", 3.0},
              {"kd_kpa_s_per_mm", 1.0},
              {"feedforward_lead_s", 11.0},
              {"rate_hz", 10.0}};
  EXPECT_PRED2(has, std::string(refusal(j.dump(), "lead").what()),
               "'pid.feedforward_lead_s': got 11, expected 0 <= value <= 10 s");
  j["pid"]["feedforward_lead_s"] = 0.4;
  j["pid"]["rate_hz"] = 0;
  EXPECT_PRED2(has, std::string(refusal(j.dump(), "rate").what()),
               "'pid.rate_hz': got 0, expected 0 < value <= 1000 Hz");
}

TEST(PlantFile, OptionalKeysAndBlocksTakeTheirDefaults) {
  json j = json::parse(to_json(PlantModel::simulated_rig()));
  erase_path(j, "regulator.rate_limit_kpa_per_s");
  erase_path(j, "length.creep_fraction");
  erase_path(j, "length.creep_time_s");
  at_path(j, "length.lag_s") = 5.5;
  j.erase("hysteresis");
  // Informative figures of another type are ignored, as a fit that is no object.
  at_path(j, "fit.static_rmse_mm") = "n/a";
  j["fit"]["rows_skipped"] = -3;
  PlantModel m = parse_plant_model(j.dump(), "opt.json");
  EXPECT_TRUE(std::isinf(m.pressure_rate_kpa_per_s));
  EXPECT_EQ(m.creep_fraction, 0.0);
  EXPECT_EQ(m.creep_time_s, 5.5);  // max(4 s, length.lag_s)
  EXPECT_TRUE(m.hysteresis_play_mm.empty());
  EXPECT_TRUE(std::isnan(m.fit_static_rmse_mm));
  EXPECT_EQ(m.fit_rows_skipped, 0U);
  EXPECT_DOUBLE_EQ(m.fit_simulation_rmse_mm, 0.885319);
  at_path(j, "fit") = "none";
  m = parse_plant_model(j.dump(), "opt.json");
  EXPECT_TRUE(std::isnan(m.fit_simulation_rmse_mm));
  // Written back: no rate limit, no hysteresis block.
  const json out = json::parse(to_json(m));
  EXPECT_FALSE(out["regulator"].contains("rate_limit_kpa_per_s"));
  EXPECT_FALSE(out.contains("hysteresis"));
  EXPECT_EQ(out["length"]["creep_time_s"], 5.5);
}

}  // namespace
}  // namespace pamctl
