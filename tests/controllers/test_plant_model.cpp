#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>

#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/dataset.hpp>
#include <pamctl/error.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>

namespace pamctl {
namespace {

TEST(PlantModel, StaticMapIsMonotoneAndDerivativesMatchFiniteDifferences) {
  for (const PlantModel& m : {PlantModel::nominal(), PlantModel::simulated_rig()}) {
    for (double load : {0.0, 1.2, 2.6, 4.0}) {
      double prev = m.static_length_mm(0.0, load);
      for (double p = 1.0; p <= 300.0; p += 1.0) {
        const double l = m.static_length_mm(p, load);
        EXPECT_LE(l, prev + 1e-12) << m.source << " p=" << p << " F=" << load;
        prev = l;
        const double h = 1e-3;
        const double fd1 =
            (m.static_length_mm(p + h, load) - m.static_length_mm(p - h, load)) / (2 * h);
        const double fd2 =
            (m.static_slope_mm_per_kpa(p + h, load) - m.static_slope_mm_per_kpa(p - h, load)) /
            (2 * h);
        EXPECT_NEAR(m.static_slope_mm_per_kpa(p, load), fd1, 1e-7);
        EXPECT_NEAR(m.static_curvature_mm_per_kpa2(p, load), fd2, 1e-8);
      }
    }
  }
}

TEST(PlantModel, InverseStaticMap) {
  const PlantModel m = PlantModel::nominal();
  for (double p : {10.0, 80.0, 150.0, 290.0}) {
    const double l = m.static_length_mm(p, 1.7);
    EXPECT_NEAR(m.inverse_static_kpa(l, 1.7), p, 1e-6);
  }
  EXPECT_DOUBLE_EQ(m.inverse_static_kpa(150.0, 1.7), 0.0);  // longer than at rest
  EXPECT_DOUBLE_EQ(m.inverse_static_kpa(10.0, 1.7), 300.0);
}

TEST(PlantModel, JsonRoundTrip) {
  const PlantModel m = PlantModel::simulated_rig();
  const std::string path = ::testing::TempDir() + "plant_rt.json";
  save_plant_model(m, path);
  const PlantModel back = load_plant_model(path);
  EXPECT_DOUBLE_EQ(back.dead_time_s, m.dead_time_s);
  EXPECT_DOUBLE_EQ(back.length_lag_s, m.length_lag_s);
  EXPECT_DOUBLE_EQ(back.pressure_lag_s, m.pressure_lag_s);
  EXPECT_DOUBLE_EQ(back.exhaust_lag_s, m.exhaust_lag_s);
  EXPECT_DOUBLE_EQ(back.lag_blend_kpa, m.lag_blend_kpa);
  for (double p : {0.0, 100.0, 250.0})
    EXPECT_DOUBLE_EQ(back.static_length_mm(p, 2.0), m.static_length_mm(p, 2.0));
  ASSERT_FALSE(m.hysteresis_play_mm.empty());
  EXPECT_EQ(back.hysteresis_play_mm, m.hysteresis_play_mm);
  EXPECT_EQ(back.hysteresis_weights, m.hysteresis_weights);
  EXPECT_DOUBLE_EQ(back.hysteresis_pressure_kpa, m.hysteresis_pressure_kpa);
  // A model without hysteresis writes no block, and reads back without one.
  const PlantModel none = parse_plant_model(to_json(PlantModel::nominal()), "none.json");
  EXPECT_TRUE(none.hysteresis_play_mm.empty());
  EXPECT_EQ(to_json(PlantModel::nominal()).find("hysteresis"), std::string::npos);
}

// The bytes of a plant file are its format (docs/plant-format.md): users' files and scripts
// depend on them. tests/data/golden/plant_simulated_rig.json is to_json() of the built-in model
// as written before the settings field lists (issue 18 item 5); a change to the writer that
// changes a byte fails here.
TEST(PlantModel, WrittenFileIsByteIdenticalToTheGolden) {
  std::ifstream in(std::string(PAMCTL_TEST_DATA_DIR) + "/golden/plant_simulated_rig.json",
                   std::ios::binary);
  ASSERT_TRUE(in) << "golden file missing";
  std::ostringstream golden;
  golden << in.rdbuf();
  EXPECT_EQ(to_json(PlantModel::simulated_rig()), golden.str());
  const PlantModel back = parse_plant_model(golden.str(), "simulated_rig");
  // read and written again: the same bytes (a loaded model's source is the name it was read as)
  EXPECT_EQ(to_json(back), golden.str());
}

// The hysteresis term by hand: one play of half-width 1 mm, weight 0.5, half the friction at
// 60 kPa (so the factor is 0.25 at 60 kPa).
TEST(PlantModel, HysteresisTermByHand) {
  PlantModel m = PlantModel::nominal();
  double z[PlantModel::kMaxHysteresisElements] = {90.0};
  EXPECT_DOUBLE_EQ(m.hysteresis_step_mm(z, 95.0, 60.0), 0.0);  // no hysteresis: no term
  m.hysteresis_play_mm = {1.0};
  m.hysteresis_weights = {0.5};
  m.hysteresis_pressure_kpa = 60.0;
  m.validate();
  EXPECT_NEAR(m.hysteresis_step_mm(z, 92.0, 60.0), 0.25 * (91.0 - 92.0), 1e-12);  // z -> 91
  EXPECT_NEAR(m.hysteresis_step_mm(z, 91.5, 60.0), 0.25 * (91.0 - 91.5), 1e-12);  // inside
  EXPECT_NEAR(m.hysteresis_step_mm(z, 89.0, 60.0), 0.25 * (90.0 - 89.0), 1e-12);  // z -> 90
  EXPECT_DOUBLE_EQ(m.hysteresis_step_mm(z, 89.0, 0.0), 0.0);  // vented: no contact force
  auto expect_field = [&](PlantModel bad, const std::string& field) {
    try {
      bad.validate();
      FAIL() << "expected ModelError for " << field;
    } catch (const ModelError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  PlantModel bad = m;
  bad.hysteresis_weights = {0.5, 0.1};
  expect_field(bad, "hysteresis.weights");
  bad = m;
  bad.hysteresis_play_mm = {0.0};
  expect_field(bad, "hysteresis.play_mm[0]");
  bad = m;
  bad.hysteresis_weights = {-0.1};
  expect_field(bad, "hysteresis.weights[0]");
  bad = m;
  bad.hysteresis_pressure_kpa = 0.0;
  expect_field(bad, "hysteresis.pressure_kpa");
  bad = m;
  bad.hysteresis_play_mm.assign(9, 1.0);
  bad.hysteresis_weights.assign(9, 0.1);
  expect_field(bad, "hysteresis.play_mm");
}

// Version-1 files have one regulator lag: it is both the fill and the exhaust lag.
TEST(PlantModel, VersionOneFilesLoadWithEqualFillAndExhaustLags) {
  const std::string v1 = R"({"format": "pamctl-plant", "version": 1,
    "regulator": {"dead_time_s": 0.08, "lag_s": 0.27},
    "length": {"lag_s": 0.1},
    "static_map": {"form": "logistic-basis", "offset_mm": 100, "load_slope_mm_per_n": 0.5,
                   "load_ref_n": 3, "width_kpa": 40, "centers_kpa": [0, 100],
                   "low_load_mm": [5, 6], "high_load_mm": [4, 5]}})";
  const PlantModel m = parse_plant_model(v1, "v1.json");
  EXPECT_DOUBLE_EQ(m.pressure_lag_s, 0.27);
  EXPECT_DOUBLE_EQ(m.exhaust_lag_s, 0.27);
  // Equal lags: the step is the linear exact zero-order hold in both directions.
  for (double u : {250.0, 10.0})
    EXPECT_NEAR(m.regulator_step_kpa(120.0, u, 0.1), u + (120.0 - u) * std::exp(-0.1 / 0.27),
                1e-12);
  std::string no_lag = v1;
  no_lag.replace(no_lag.find("\"lag_s\": 0.27"), 13, "\"fill_lag_s\": 0.27");
  try {
    (void)parse_plant_model(no_lag, "v1.json");
    FAIL() << "a version-1 file needs regulator.lag_s";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "regulator.lag_s");
  }
  std::string v3 = v1;
  v3.replace(v3.find("\"version\": 1"), 12, "\"version\": 3");
  EXPECT_THROW((void)parse_plant_model(v3, "v3.json"), ModelError);
}

TEST(PlantModel, RegulatorStepUsesTheLagOfItsDirection) {
  PlantModel m = PlantModel::nominal();
  m.pressure_lag_s = 0.3;
  m.exhaust_lag_s = 0.2;
  m.lag_blend_kpa = 2.0;
  EXPECT_NEAR(m.regulator_step_kpa(100.0, 200.0, 0.1), 200.0 - 100.0 * std::exp(-0.1 / 0.3), 1e-9);
  EXPECT_NEAR(m.regulator_step_kpa(100.0, 0.0, 0.1), 100.0 * std::exp(-0.1 / 0.2), 1e-9);
  EXPECT_DOUBLE_EQ(m.regulator_step_kpa(80.0, 80.0, 0.1), 80.0);
  // Continuous through the switch: a step an epsilon either side of the command.
  EXPECT_NEAR(m.regulator_step_kpa(80.0 - 1e-6, 80.0, 0.1),
              m.regulator_step_kpa(80.0 + 1e-6, 80.0, 0.1), 3e-6);
  m.exhaust_lag_s = -1.0;
  try {
    m.validate();
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "regulator.exhaust_lag_s");
  }
}

TEST(PlantModel, LoaderErrorsNameFileAndField) {
  const std::string good = to_json(PlantModel::nominal());
  auto expect_field = [](const std::string& text, const std::string& field) {
    try {
      (void)parse_plant_model(text, "bad.json");
      FAIL() << "expected ModelError for " << field;
    } catch (const ModelError& e) {
      EXPECT_EQ(e.file(), "bad.json");
      EXPECT_EQ(e.field(), field);
    }
  };
  std::string t = good;
  t.replace(t.find("\"lag_s\""), 7, "\"lagX\"");  // the first lag_s is length.lag_s
  expect_field(t, "length.lag_s");
  t = good;
  t.replace(t.find("pamctl-plant"), 12, "pamctl-model");
  expect_field(t, "format");
  t = good;
  const auto pos = t.find("\"low_load_mm\": [") + 16;
  t.insert(pos, "-1.0,");
  expect_field(t, "static_map.low_load_mm");  // size mismatch is reported on the field
  expect_field("{not json", "");
  EXPECT_THROW((void)load_plant_model("/nonexistent/plant.json"), IoError);
}

// The nominal model with a regulator and length lag like the rig's.
PlantModel known_dynamics() {
  PlantModel truth = PlantModel::nominal();
  truth.dead_time_s = 0.08;
  truth.pressure_lag_s = 0.25;
  truth.exhaust_lag_s = 0.25;
  truth.length_lag_s = 0.1;
  return truth;
}

// A run at 1.2 N and one at 2.6 N of `truth` driven by random pressure levels every 1.5 s,
// `samples` each at 100 Hz.
Dataset random_levels(const PlantModel& truth, std::uint64_t seed, int samples) {
  ModelPlant plant(truth);
  Dataset data;
  std::uint64_t state = seed;
  int run = 0;
  for (double load : {1.2, 2.6}) {
    plant.set_load(load);
    plant.reset(1);
    double u = 0.0;
    for (int k = 0; k < samples; ++k) {
      if (k % 150 == 0) {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        u = 300.0 * static_cast<double>(state >> 11) / 9007199254740992.0;
      }
      data.append(plant.step(u, 0.01), run, "random");
    }
    ++run;
  }
  return data;
}

// Data generated by a known ModelPlant: identification recovers its dynamics.
TEST(PlantModel, IdentifyRecoversAKnownModel) {
  const PlantModel truth = known_dynamics();
  const PlantModel m = identify_plant(random_levels(truth, 3, 1200), "known");
  EXPECT_NEAR(m.dead_time_s, 0.08, 0.0051);
  EXPECT_NEAR(m.pressure_lag_s, 0.25, 0.01);
  // Symmetric data: no asymmetry is fitted (falls back to one lag exactly).
  EXPECT_EQ(m.exhaust_lag_s, m.pressure_lag_s);
  EXPECT_FALSE(std::isfinite(m.pressure_rate_kpa_per_s)) << m.pressure_rate_kpa_per_s;
  EXPECT_NEAR(m.length_lag_s, 0.1, 0.03);
  EXPECT_LT(m.fit_simulation_rmse_mm, 0.1);
  for (double p : {20.0, 100.0, 200.0, 280.0})
    EXPECT_NEAR(m.static_length_mm(p, 1.9), truth.static_length_mm(p, 1.9), 0.15) << p;
  // A plant without hysteresis: none is fitted.
  EXPECT_TRUE(m.hysteresis_play_mm.empty()) << m.hysteresis_play_mm.size() << " plays";
}

// Data from a ModelPlant with a known hysteresis term (random pressure levels, like the step
// protocol): identification finds a term with the true one's branch structure along a path of
// level changes in both directions. Its plays lie on a grid, and the static map, fitted first,
// takes part of the branch offset, so the shape is checked (correlation) and the size only
// loosely (on this data the term comes out at about half the true one).
TEST(PlantModel, IdentifyFindsAKnownHysteresis) {
  PlantModel truth = known_dynamics();
  truth.hysteresis_play_mm = {1.5};
  truth.hysteresis_weights = {0.4};
  truth.hysteresis_pressure_kpa = 60.0;
  const PlantModel m = identify_plant(random_levels(truth, 5, 2400), "known-hysteresis");
  ASSERT_FALSE(m.hysteresis_play_mm.empty());
  double zt[PlantModel::kMaxHysteresisElements];
  double zm[PlantModel::kMaxHysteresisElements];
  std::fill(std::begin(zt), std::end(zt), 99.0);
  std::fill(std::begin(zm), std::end(zm), 99.0);
  double stm = 0.0;
  double stt = 0.0;
  double smm = 0.0;
  for (double l : {95.0, 91.0, 87.0, 91.0, 95.0, 99.0, 93.0, 89.0, 93.0, 97.0, 90.0, 86.0, 92.0}) {
    const double p = 20.0 + (99.0 - l) / 13.0 * 230.0;
    const double ht = truth.hysteresis_step_mm(zt, l, p);
    const double hm = m.hysteresis_step_mm(zm, l, p);
    stm += ht * hm;
    stt += ht * ht;
    smm += hm * hm;
  }
  EXPECT_GT(stm / std::sqrt(stt * smm), 0.9);  // the same branches
  const double size = std::sqrt(smm / stt);
  EXPECT_GT(size, 0.3);
  EXPECT_LT(size, 1.5);
}

// Data from a regulator that fills slower (or faster) than it exhausts, with or without a
// slew-rate limit: lags and limit are recovered.
TEST(PlantModel, IdentifyRecoversUnequalFillAndExhaustLags) {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  for (const auto& [fill_s, exhaust_s, rate_kpa_per_s] :
       {std::tuple{0.3, 0.2, kNone}, std::tuple{0.15, 0.35, 400.0}}) {
    PlantModel truth = PlantModel::nominal();
    truth.dead_time_s = 0.06;
    truth.pressure_lag_s = fill_s;
    truth.exhaust_lag_s = exhaust_s;
    truth.pressure_rate_kpa_per_s = rate_kpa_per_s;
    truth.length_lag_s = 0.1;
    ModelPlant plant(truth, 0.0, 0.2);  // with pressure noise
    Dataset data;
    std::uint64_t state = 7;
    plant.set_load(1.7);
    plant.reset(2);
    double u = 0.0;
    for (int k = 0; k < 2000; ++k) {  // 100 Hz, random levels every second
      if (k % 100 == 0) {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        u = 300.0 * static_cast<double>(state >> 11) / 9007199254740992.0;
      }
      data.append(plant.step(u, 0.01), 0, "random");
    }
    const PlantModel m = identify_plant(data, "asymmetric");
    EXPECT_NEAR(m.dead_time_s, 0.06, 0.0051);
    EXPECT_NEAR(m.pressure_lag_s, fill_s, 0.03 * fill_s)
        << m.dead_time_s << " " << m.exhaust_lag_s << " " << m.pressure_rate_kpa_per_s;
    EXPECT_NEAR(m.exhaust_lag_s, exhaust_s, 0.03 * exhaust_s);
    if (std::isfinite(rate_kpa_per_s))
      EXPECT_NEAR(m.pressure_rate_kpa_per_s, rate_kpa_per_s, 0.03 * rate_kpa_per_s);
    else
      EXPECT_FALSE(std::isfinite(m.pressure_rate_kpa_per_s)) << m.pressure_rate_kpa_per_s;
    IdentifySettings one_lag;
    one_lag.fit_asymmetric_lag = false;
    const PlantModel sym = identify_plant(data, "asymmetric", one_lag);
    EXPECT_EQ(sym.exhaust_lag_s, sym.pressure_lag_s);
    EXPECT_GT(sym.fit_pressure_rmse_kpa, 1.5 * m.fit_pressure_rmse_kpa);
  }
}

TEST(PlantModel, IdentifyRecoversAKnownCreep) {
  PlantModel truth = PlantModel::nominal();
  truth.dead_time_s = 0.06;
  truth.pressure_lag_s = 0.2;
  truth.exhaust_lag_s = 0.2;
  truth.length_lag_s = 0.08;
  truth.creep_fraction = 0.3;
  truth.creep_time_s = 4.0;
  ModelPlant plant(truth);
  Dataset data;
  std::uint64_t state = 5;
  int run = 0;
  for (double load : {1.2, 2.6}) {
    plant.set_load(load);
    plant.reset(1);
    double u = 0.0;
    for (int k = 0; k < 3000; ++k) {  // 50 Hz, random levels every 6 s
      if (k % 300 == 0) {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        u = 300.0 * static_cast<double>(state >> 11) / 9007199254740992.0;
      }
      Sample s = plant.step(u, 0.02);
      data.append(s, run, "random");
    }
    ++run;
  }
  const PlantModel m = identify_plant(data, "creep");
  EXPECT_NEAR(m.creep_fraction, 0.3, 0.05);
  EXPECT_NEAR(m.creep_time_s, 4.0, 1.0);
  EXPECT_NEAR(m.length_lag_s, 0.08, 0.04);
  EXPECT_LT(m.fit_simulation_rmse_mm, 0.1);
  IdentifySettings no_creep;
  no_creep.fit_creep = false;
  const PlantModel first_order = identify_plant(data, "creep", no_creep);
  EXPECT_EQ(first_order.creep_fraction, 0.0);
  EXPECT_GT(first_order.fit_simulation_rmse_mm, 3.0 * m.fit_simulation_rmse_mm);
}

// The preset PlantModel::simulated_rig() is what `pamctl identify` gives on the current
// simulator's training set at 100 Hz (`pamctl simulate --protocol train --seed 1 --rate-hz
// 100`): re-identify and compare, so a change to the simulator that the preset no longer
// matches fails here (re-fit: see the comment on simulated_rig()).
TEST(PlantModel, SimulatedRigPresetMatchesAFreshIdentification) {
  SimulateOptions o;
  o.seed = 1;
  o.rate_hz = 100.0;
  const Dataset data = simulate_set(ProtocolSet::kTrain, o);
  IdentifySettings is;
  is.max_dead_time_s = 0.3;  // the simulator's is 0.08 s; a shorter search keeps this test fast
  const PlantModel fresh = identify_plant(data, "train100", is);
  const PlantModel preset = PlantModel::simulated_rig();
  EXPECT_NEAR(fresh.dead_time_s, preset.dead_time_s, 0.003);
  EXPECT_NEAR(fresh.pressure_lag_s, preset.pressure_lag_s, 0.02 * preset.pressure_lag_s);
  EXPECT_NEAR(fresh.exhaust_lag_s, preset.exhaust_lag_s, 0.02 * preset.exhaust_lag_s);
  EXPECT_NEAR(fresh.pressure_rate_kpa_per_s, preset.pressure_rate_kpa_per_s,
              0.03 * preset.pressure_rate_kpa_per_s);
  EXPECT_NEAR(fresh.length_lag_s, preset.length_lag_s, 0.1 * preset.length_lag_s);
  EXPECT_NEAR(fresh.creep_fraction, preset.creep_fraction, 0.03);
  EXPECT_NEAR(fresh.creep_time_s, preset.creep_time_s, 0.1 * preset.creep_time_s);
  for (double load : {1.2, 1.7, 2.1, 2.6})
    for (double p = 0.0; p <= 300.0; p += 25.0)
      EXPECT_NEAR(fresh.static_length_mm(p, load), preset.static_length_mm(p, load), 0.1)
          << p << " kPa, " << load << " N";
  EXPECT_NEAR(fresh.fit_simulation_rmse_mm, preset.fit_simulation_rmse_mm, 0.02);
  // The hysteresis term: the same plays, and the same term along a path through both branches.
  ASSERT_EQ(fresh.hysteresis_play_mm.size(), preset.hysteresis_play_mm.size());
  EXPECT_NEAR(fresh.hysteresis_pressure_kpa, preset.hysteresis_pressure_kpa, 1.0);
  double zf[PlantModel::kMaxHysteresisElements];
  double zp[PlantModel::kMaxHysteresisElements];
  std::fill(std::begin(zf), std::end(zf), 99.0);
  std::fill(std::begin(zp), std::end(zp), 99.0);
  for (int k = 0; k <= 80; ++k) {  // 99 -> 85 -> 99 mm, 20 -> 250 -> 20 kPa
    const double x = k <= 40 ? k / 40.0 : (80 - k) / 40.0;
    const double l = 99.0 - 14.0 * x;
    const double p = 20.0 + 230.0 * x;
    EXPECT_NEAR(fresh.hysteresis_step_mm(zf, l, p), preset.hysteresis_step_mm(zp, l, p), 0.02) << k;
  }
}

// A log without command_kpa (a hand-turned regulator, a recording of the pressure alone): the
// regulator comes from a given model, and the rest is fitted exactly as from the full log, since
// the length part works on the measured pressure only.
TEST(PlantModel, IdentifyTakesTheRegulatorFromAGivenModel) {
  const Dataset full = random_levels(known_dynamics(), 3, 1200);
  const PlantModel fitted = identify_plant(full, "full.csv");
  Dataset bare = full;
  bare.remove(col::kCommand);
  try {
    (void)identify_plant(bare, "bare.csv");
    FAIL() << "identified a regulator without commands";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), "bare.csv");
    EXPECT_EQ(e.column(), "command_kpa");
    EXPECT_NE(std::string(e.what()).find("regulator_from"), std::string::npos) << e.what();
  }
  PlantModel given = PlantModel::simulated_rig();
  given.dead_time_s = 0.15;
  given.source = "given.json";
  IdentifySettings s;
  s.regulator_from = given;
  const PlantModel m = identify_plant(bare, "bare.csv", s);
  EXPECT_EQ(m.dead_time_s, 0.15);
  EXPECT_EQ(m.pressure_lag_s, given.pressure_lag_s);
  EXPECT_EQ(m.exhaust_lag_s, given.exhaust_lag_s);
  EXPECT_EQ(m.lag_blend_kpa, given.lag_blend_kpa);
  EXPECT_EQ(m.pressure_rate_kpa_per_s, given.pressure_rate_kpa_per_s);
  EXPECT_FALSE(std::isfinite(m.fit_pressure_rmse_kpa)) << "no commands: not measured";
  EXPECT_NE(m.source.find("given.json"), std::string::npos) << m.source;
  EXPECT_EQ(m.length_lag_s, fitted.length_lag_s);
  EXPECT_EQ(m.creep_fraction, fitted.creep_fraction);
  EXPECT_EQ(m.creep_time_s, fitted.creep_time_s);
  EXPECT_EQ(m.offset_mm, fitted.offset_mm);
  EXPECT_EQ(m.low_load_mm, fitted.low_load_mm);
  EXPECT_EQ(m.high_load_mm, fitted.high_load_mm);
  EXPECT_EQ(m.hysteresis_weights, fitted.hysteresis_weights);
  EXPECT_EQ(m.fit_simulation_rmse_mm, fitted.fit_simulation_rmse_mm);
  // With the commands there, the given regulator's one-step error is measured on them: the
  // fitted regulator's own figure for itself (these data are noise-free: about 0), and kPa for
  // a wrong one.
  s.regulator_from = fitted;
  EXPECT_NEAR(identify_plant(full, "full.csv", s).fit_pressure_rmse_kpa,
              fitted.fit_pressure_rmse_kpa, 1e-6);
  s.regulator_from = given;
  EXPECT_GT(identify_plant(full, "full.csv", s).fit_pressure_rmse_kpa, 0.5);
  // An invalid given model is refused before any fitting.
  given.pressure_lag_s = -0.1;
  s.regulator_from = given;
  EXPECT_THROW((void)identify_plant(bare, "bare.csv", s), ModelError);
}

// A recording with dropouts (empty fields: NaN) in the pressure, the length and the command:
// short ones are bridged by interpolation, so the simulation runs through them and the known
// dynamics come out as from the complete log; a long one is left out and splits its run (the
// piece after it starts anew). Counts and the first missing value are recorded, the counts kept
// in the file.
TEST(PlantModel, IdentifyBridgesShortDropoutsAndSplitsAtLongOnes) {
  const PlantModel truth = known_dynamics();
  Dataset data = random_levels(truth, 3, 1200);  // 100 Hz
  const std::size_t n = data.rows();
  std::size_t holes = 0, missing = 0;
  for (std::size_t i = 97; i + 3 < n; i += 211) {  // 1-3 rows (10-30 ms) every 2 s
    const char* column = holes % 3 == 0   ? col::kPressure
                         : holes % 3 == 1 ? col::kLength
                                          : col::kCommand;
    for (std::size_t k = 0; k <= holes % 3; ++k, ++missing) data.numeric(column)[i + k] = NAN;
    ++holes;
  }
  ASSERT_GT(holes, 10u);
  const PlantModel m = identify_plant(data, "gappy.csv");
  EXPECT_EQ(m.fit_rows_interpolated, missing);
  EXPECT_EQ(m.fit_rows_skipped, 0u);
  EXPECT_EQ(m.fit_first_missing_row, 97);
  EXPECT_EQ(m.fit_first_missing_column, col::kPressure);
  EXPECT_NEAR(m.dead_time_s, 0.08, 0.0051);
  EXPECT_NEAR(m.pressure_lag_s, 0.25, 0.01);
  EXPECT_NEAR(m.length_lag_s, 0.1, 0.03);
  EXPECT_LT(m.fit_simulation_rmse_mm, 0.1);
  for (double p : {20.0, 100.0, 200.0, 280.0})
    EXPECT_NEAR(m.static_length_mm(p, 1.9), truth.static_length_mm(p, 1.9), 0.15) << p;
  // The bridged rows are the straight line in time between the rows around each gap: the
  // same data interpolated by hand give the same model.
  Dataset hand = data;
  for (const char* c : {col::kPressure, col::kLength, col::kCommand}) {
    std::vector<double>& v = hand.numeric(c);
    const std::vector<double>& t = hand.numeric(col::kTime);
    for (std::size_t i = 1; i < n; ++i) {
      if (std::isfinite(v[i])) continue;
      std::size_t j = i;
      while (!std::isfinite(v[j])) ++j;
      const double t0 = t[i - 1], v0 = v[i - 1];
      for (std::size_t k = i; k < j; ++k) v[k] = v0 + (v[j] - v0) * (t[k] - t0) / (t[j] - t0);
      i = j;
    }
  }
  const PlantModel by_hand = identify_plant(hand, "hand.csv");
  EXPECT_EQ(by_hand.fit_rows_interpolated, 0u);
  EXPECT_EQ(m.pressure_lag_s, by_hand.pressure_lag_s);
  EXPECT_EQ(m.length_lag_s, by_hand.length_lag_s);
  EXPECT_EQ(m.offset_mm, by_hand.offset_mm);
  EXPECT_EQ(m.low_load_mm, by_hand.low_load_mm);
  EXPECT_EQ(m.fit_simulation_rmse_mm, by_hand.fit_simulation_rmse_mm);
  const PlantModel back = parse_plant_model(to_json(m), "gappy.json");
  EXPECT_EQ(back.fit_rows_interpolated, missing);

  // With bridging off, the same rows split their runs: counted as left out.
  IdentifySettings no_bridge;
  no_bridge.max_gap_s = 0.0;
  EXPECT_EQ(identify_plant(data, "gappy.csv", no_bridge).fit_rows_skipped, missing);
  // A 0.6 s dropout of the length, beyond the default 0.25 s: left out, the run split.
  Dataset long_gap = random_levels(truth, 3, 1200);
  for (std::size_t k = 1500; k < 1560; ++k) long_gap.numeric(col::kLength)[k] = NAN;
  const PlantModel split = identify_plant(long_gap, "long.csv");
  EXPECT_EQ(split.fit_rows_skipped, 60u);
  EXPECT_EQ(split.fit_rows_interpolated, 0u);
  EXPECT_EQ(parse_plant_model(to_json(split), "long.json").fit_rows_skipped, 60u);
  EXPECT_NEAR(split.dead_time_s, 0.08, 0.0051);
  EXPECT_NEAR(split.pressure_lag_s, 0.25, 0.01);
  for (double p : {20.0, 100.0, 200.0, 280.0})
    EXPECT_NEAR(split.static_length_mm(p, 1.9), truth.static_length_mm(p, 1.9), 0.3) << p;
  // Only commands missing, with the regulator given: they are not needed, nothing is missing.
  Dataset no_u = random_levels(truth, 3, 1200);
  no_u.numeric(col::kCommand)[500] = NAN;
  IdentifySettings given;
  given.regulator_from = truth;
  const PlantModel gm = identify_plant(no_u, "u.csv", given);
  EXPECT_EQ(gm.fit_rows_interpolated + gm.fit_rows_skipped, 0u);
  EXPECT_EQ(identify_plant(no_u, "u.csv").fit_rows_interpolated, 1u);
}

TEST(PlantModel, IdentifyRejectsUnusableData) {
  Dataset data;
  for (int k = 0; k < 100; ++k) {
    Sample s;
    s.time_s = 0.1 * k;
    s.command_kpa = 20.0;
    s.pressure_kpa = 20.0;
    s.load_n = 1.0;
    s.length_mm = 99.0;
    data.append(s, 0, "flat");
  }
  try {
    (void)identify_plant(data, "flat.csv");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), "flat.csv");
    EXPECT_EQ(e.column(), "pressure_kpa");
  }
  Dataset none;
  EXPECT_THROW((void)identify_plant(none, "none.csv"), DataError);
}

}  // namespace
}  // namespace pamctl
