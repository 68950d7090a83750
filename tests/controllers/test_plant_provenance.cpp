// Plant files' provenance and the pressures and loads identify() saw: recorded, round-tripped,
// a malformed field named, files without them still loading.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/dataset.hpp>
#include <pamctl/error.hpp>

namespace pamctl {
namespace {

// Two runs (1.2 and 2.6 N) of the nominal model driven by random pressure levels up to
// `max_kpa`, at 100 Hz.
Dataset levels(double max_kpa) {
  ModelPlant plant(PlantModel::nominal());
  Dataset data;
  std::uint64_t state = 7;
  int run = 0;
  for (double load : {1.2, 2.6}) {
    plant.set_load(load);
    plant.reset(1);
    double u = 0.0;
    for (int k = 0; k < 1500; ++k) {
      if (k % 150 == 0) {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        u = max_kpa * static_cast<double>(state >> 11) / 9007199254740992.0;
      }
      data.append(plant.step(u, 0.01), run, "random");
    }
    ++run;
  }
  return data;
}

TEST(PlantProvenance, IdentifyRecordsTheRangesItSawAndTheFileKeepsThem) {
  const Dataset data = levels(300.0);
  IdentifySettings s;
  s.fit_hysteresis = false;
  s.fit_creep = false;
  PlantModel m = identify_plant(data, "levels.csv", s);
  double p_lo = 1e9, p_hi = -1e9;
  for (double p : data.numeric("pressure_kpa")) {
    p_lo = std::min(p_lo, p);
    p_hi = std::max(p_hi, p);
  }
  EXPECT_DOUBLE_EQ(m.fit_pressure_min_kpa, p_lo);
  EXPECT_DOUBLE_EQ(m.fit_pressure_max_kpa, p_hi);
  EXPECT_DOUBLE_EQ(m.fit_load_min_n, 1.2);
  EXPECT_DOUBLE_EQ(m.fit_load_max_n, 2.6);
  m.provenance.pamctl_version = "0.1.0";
  m.provenance.command = "pamctl identify --data levels.csv --out plant.json";
  m.provenance.inputs = {{"levels.csv", "data", 1000, 3000}};
  const PlantModel back = parse_plant_model(to_json(m), "plant.json");
  EXPECT_DOUBLE_EQ(back.fit_pressure_max_kpa, m.fit_pressure_max_kpa);
  EXPECT_DOUBLE_EQ(back.fit_load_min_n, 1.2);
  EXPECT_DOUBLE_EQ(back.fit_load_max_n, 2.6);
  EXPECT_EQ(back.provenance.command, m.provenance.command);
  ASSERT_EQ(back.provenance.inputs.size(), 1u);
  EXPECT_EQ(back.provenance.inputs[0].rows, 3000);
}

TEST(PlantProvenance, FilesWithoutThemLoadAndMalformedOnesNameTheField) {
  // A hand-made model (and every file written before) has neither.
  const std::string bare = to_json(PlantModel::nominal());
  EXPECT_EQ(bare.find("provenance"), std::string::npos);
  EXPECT_EQ(bare.find("load_range_n"), std::string::npos);
  const PlantModel old = parse_plant_model(bare, "old.json");
  EXPECT_TRUE(old.provenance.empty());
  EXPECT_TRUE(std::isnan(old.fit_load_min_n));
  const auto doc = nlohmann::json::parse(bare);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"fit": {"load_range_n": [2.6, 1.2]}})", "fit.load_range_n"},
      {R"({"fit": {"pressure_range_kpa": [0, "300"]}})", "fit.pressure_range_kpa"},
      {R"({"fit": {"load_range_n": [1.2]}})", "fit.load_range_n"},
      {R"({"provenance": {"created_utc": 2026}})", "provenance.created_utc"},
      {R"({"provenance": {"inputs": "data.csv"}})", "provenance.inputs"}};
  for (const auto& [patch, field] : bad) {
    nlohmann::json j = doc;
    j.merge_patch(nlohmann::json::parse(patch));
    try {
      (void)parse_plant_model(j.dump(), "bad.json");
      ADD_FAILURE() << patch << " was accepted";
    } catch (const ModelError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace pamctl
