// Provenance and inspection, run as a user would: every file the tool writes records the
// pamctl version, the command line and its inputs; `pamctl info` says what a file is;
// `train --init` fine-tunes; `train`, `identify` and `track --plant` warn where the data is
// too small or the model extrapolates (docs/model-format.md, docs/plant-format.md,
// docs/rig-log.md).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <pamctl/provenance.hpp>
#include <pamctl/rig_log.hpp>
#include <string>
#include <vector>

#include "../estimators/synthetic.hpp"
#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

using Json = nlohmann::json;

// The val_loss of the first epoch in a training log (epoch,train_loss,val_loss,...).
double first_val_loss(const std::string& log) {
  // The header comes after the provenance lines; the first epoch's row after it.
  const auto header_end = log.find('\n', log.find("\nepoch,") + 1);
  const auto row_end = log.find('\n', header_end + 1);
  std::string row = log.substr(header_end + 1, row_end - header_end - 1);
  for (int field = 0; field < 2; ++field) row = row.substr(row.find(',') + 1);
  return std::stod(row.substr(0, row.find(',')));
}

class ProvenanceTool : public ToolTest {
 protected:
  void SetUp() override {
    ToolTest::SetUp();
    write_rig_log(p("train.csv"), muscle_data({1.2, 2.6}, 100, 1, 0.0005));  // 600 rows
    write_rig_log(p("more.csv"), muscle_data({1.7}, 100, 2, 0.0005));        // 300 rows
  }
  // `pamctl info FILE --format json`, parsed.
  Json info(const std::string& file) {
    // Double quotes inside run()'s sh -c "...": a path may hold a single quote.
    const ToolResult r = run("info \\\"" + file + "\\\" --format json");
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? Json::parse(r.out) : Json();
  }
  static constexpr const char* kTinyLstm =
      " --preset fast --hidden 8 --layers 1 --lookback 10 --batch 32 --threads 1";
};

TEST_F(ProvenanceTool, SimulateRecordsTheCommandLineWordForWord) {
  // A path a shell must quote: a blank and a single quote.
  const std::string out = p("it's a run.csv");
  const ToolResult r =
      run("simulate --protocol manual --seed 3 --rate-hz 5 --out \\\"" + out + "\\\"");
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset d = read_rig_log(out);
  const pamctl::Provenance prov = provenance_from_metadata(d.metadata);
  EXPECT_EQ(prov.pamctl_version, PAMCTL_VERSION);  // the version of the tool that ran
  EXPECT_EQ(split_shell_words(prov.command),
            (std::vector<std::string>{"pamctl", "simulate", "--protocol", "manual", "--seed", "3",
                                      "--rate-hz", "5", "--out", out}))
      << prov.command;
  EXPECT_EQ(prov.created_utc.size(), 20u) << prov.created_utc;  // 2026-12-21T10:50:00Z
  EXPECT_TRUE(prov.inputs.empty());
  EXPECT_EQ(d.meta("set"), "manual");  // the command's own metadata stays

  const Json j = info(out);
  EXPECT_EQ(j["type"], "rig_log");
  EXPECT_EQ(j["rows"].get<std::size_t>(), d.rows());
  EXPECT_EQ(j["runs"].get<std::size_t>(), d.runs().size());
  EXPECT_NEAR(j["sample_period_s"].get<double>(), 0.2, 1e-9);
  EXPECT_EQ(j["provenance"]["command"], prov.command);
  EXPECT_EQ(j["loads_n"], Json::array({1.5}));
}

TEST_F(ProvenanceTool, TrainRecordsItsDataAndInfoShowsTheModel) {
  ToolResult r = run("train --model linear --data " + p("train.csv") + " --data " + p("more.csv") +
                     " --out " + p("lin.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Json model = Json::parse(slurp(p("lin.json")));
  const Json& prov = model["provenance"];
  EXPECT_EQ(prov["pamctl_version"], PAMCTL_VERSION);
  EXPECT_EQ(prov["command"], "pamctl train --model linear --data " + p("train.csv") + " --data " +
                                 p("more.csv") + " --out " + p("lin.json"));
  ASSERT_EQ(prov["inputs"].size(), 2u);
  EXPECT_EQ(prov["inputs"][0]["path"], p("train.csv"));
  EXPECT_EQ(prov["inputs"][0]["role"], "data");
  EXPECT_EQ(prov["inputs"][0]["rows"], 600);
  EXPECT_EQ(prov["inputs"][0]["bytes"].get<std::uintmax_t>(), fs::file_size(p("train.csv")));
  EXPECT_EQ(prov["inputs"][1]["rows"], 300);

  const Json j = info(p("lin.json"));
  EXPECT_EQ(j["type"], "model");
  EXPECT_EQ(j["kind"], "linear");
  EXPECT_EQ(j["inputs"], model["inputs"]);
  EXPECT_EQ(j["targets"], model["targets"]);
  EXPECT_EQ(j["parameters"], 3);
  EXPECT_EQ(j["training"]["rows"], "900");
  EXPECT_EQ(j["provenance"], prov);
  EXPECT_NEAR(j["sample_period_s"].get<double>(), 0.1, 1e-9);

  r = run("info " + p("lin.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* s :
       {"model file", "linear", "pressure_kpa [kPa], fiber", "length_mm [mm]",
        "fit_rmse_mm=", "made by", "pamctl train --model linear", "train.csv (data, 600 rows"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
}

TEST_F(ProvenanceTool, PredictReplacesTheInheritedProvenanceAndNamesItsInputs) {
  ASSERT_EQ(run("simulate --protocol manual --rate-hz 5 --out " + p("sim.csv")).code, 0);
  ASSERT_EQ(run("train --model linear --data " + p("train.csv") + " --out " + p("lin.json")).code,
            0);
  const ToolResult r = run("predict --model " + p("lin.json") + " --data " + p("sim.csv") +
                           " --out " + p("pred.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset d = read_rig_log(p("pred.csv"));
  int commands = 0;
  for (const auto& [k, v] : d.metadata) commands += k == "command";
  EXPECT_EQ(commands, 1);
  const pamctl::Provenance prov = provenance_from_metadata(d.metadata);
  EXPECT_EQ(prov.command.rfind("pamctl predict ", 0), 0u) << prov.command;
  ASSERT_EQ(prov.inputs.size(), 2u);
  EXPECT_EQ(prov.inputs[0].path, p("lin.json"));
  EXPECT_EQ(prov.inputs[0].role, "model");
  EXPECT_EQ(prov.inputs[1].path, p("sim.csv"));
  EXPECT_EQ(prov.inputs[1].rows, static_cast<long long>(d.rows()));
  EXPECT_EQ(d.meta("set"), "manual");
}

TEST_F(ProvenanceTool, FineTuningForZeroEpochsGivesBackTheSamePredictions) {
  ToolResult r = run("train --model lstm --data " + p("train.csv") + " --epochs 15" + kTinyLstm +
                     " --out " + p("lstm.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  // The architecture comes from the model: no --hidden, --layers, --lookback needed.
  r = run("train --model lstm --preset fast --data " + p("train.csv") + " --init " +
          p("lstm.json") + " --epochs 0 --out " + p("same.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("fine-tuning"), std::string::npos) << r.err;
  for (const char* m : {"lstm.json", "same.json"})
    ASSERT_EQ(run("predict --model " + p(m) + " --data " + p("more.csv") + " --out " +
                  p(std::string(m) + ".csv"))
                  .code,
              0);
  EXPECT_EQ(read_rig_log(p("lstm.json.csv")).numeric("length_est_mm"),
            read_rig_log(p("same.json.csv")).numeric("length_est_mm"));
  const Json tuned = Json::parse(slurp(p("same.json")));
  EXPECT_EQ(tuned["preprocessing"], Json::parse(slurp(p("lstm.json")))["preprocessing"]);
  const Json& inputs = tuned["provenance"]["inputs"];
  ASSERT_EQ(inputs.size(), 2u);
  EXPECT_EQ(inputs[1]["role"], "init");
  EXPECT_EQ(inputs[1]["path"], p("lstm.json"));
  EXPECT_TRUE(tuned["training"].contains("init_val_rmse_mm"));

  // A few epochs on new runs start from the model's validation loss, far below a fresh start.
  r = run("train --model lstm --data " + p("more.csv") + " --init " + p("lstm.json") +
          " --preset fast --lr 0.001 --epochs 2 --out " + p("tuned.json") + " --log " +
          p("tuned_log.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("train --model lstm --data " + p("more.csv") + " --epochs 2" + kTinyLstm + " --out " +
          p("fresh.json") + " --log " + p("fresh_log.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  // The training log records its provenance too.
  const std::string tuned_log = slurp(p("tuned_log.csv"));
  EXPECT_EQ(tuned_log.rfind(
                "# pamctl_version=" PAMCTL_VERSION "\n# command=pamctl train --model lstm ", 0),
            0u)
      << tuned_log;
  EXPECT_NE(tuned_log.find("# input=" + p("lstm.json") + " role=init"), std::string::npos);
  const double tuned_first = first_val_loss(tuned_log);
  const double fresh_first = first_val_loss(slurp(p("fresh_log.csv")));
  std::printf("first epoch val loss: fine-tuned %.4f, fresh %.4f\n", tuned_first, fresh_first);
  EXPECT_LT(tuned_first, 0.25 * fresh_first);
}

TEST_F(ProvenanceTool, InitMismatchesAreRefusedNamingTheOption) {
  ASSERT_EQ(run("train --model lstm --data " + p("train.csv") + " --epochs 2" + kTinyLstm +
                " --out " + p("lstm.json"))
                .code,
            0);
  const std::pair<std::string, std::string> cases[] = {
      {"--model lstm --hidden 16", "--hidden"},
      {"--model lstm --lookback 12", "--lookback"},
      {"--model lstm --inputs fiber,pressure_kpa", "--inputs"},
      {"--model mlp", "--init"},
      {"--model linear", "--init"}};
  for (const auto& [options, named] : cases) {
    const ToolResult r = run("train " + options + " --data " + p("train.csv") + " --init " +
                             p("lstm.json") + " --out " + p("x.json"));
    EXPECT_EQ(r.code, 2) << options << ": " << r.err;
    EXPECT_NE(r.last_err_line().find(named), std::string::npos) << options << ": " << r.err;
    EXPECT_FALSE(fs::exists(p("x.json"))) << options;
  }
}

TEST_F(ProvenanceTool, TrainWarnsWhenTheDataIsTooSmallForTheNetwork) {
  // 300 rows for a 2 x 64 LSTM (50 000 parameters): 0.006 rows per parameter.
  ToolResult r = run("train --model lstm --preset fast --epochs 1 --threads 1 --data " +
                     p("more.csv") + " --out " + p("big.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("train: warning: 300 training rows for "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("below 0.01"), std::string::npos) << r.err;
  // The tiny network has enough.
  r = run("train --model lstm --data " + p("more.csv") + " --epochs 1" + kTinyLstm + " --out " +
          p("tiny.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
}

TEST_F(ProvenanceTool, IdentifySaysTheRangesItSawAndTrackWarnsOutsideThem) {
  ASSERT_EQ(run("simulate --protocol test --rate-hz 5 --out " + p("test.csv")).code, 0);
  ToolResult r = run("identify --data " + p("test.csv") + " --out " + p("plant.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("data range  pressure"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("fitted on loads "), std::string::npos) << r.err;
  const Json plant = Json::parse(slurp(p("plant.json")));
  // The test set's loads, 1.4 ... 2.4 N, as the force gauge (with its noise) read them.
  const double lo = plant["fit"]["load_range_n"][0].get<double>();
  const double hi = plant["fit"]["load_range_n"][1].get<double>();
  EXPECT_NEAR(lo, 1.4, 0.1);
  EXPECT_NEAR(hi, 2.4, 0.1);
  char loads[64];
  std::snprintf(loads, sizeof loads, "fitted on loads %.2f ... %.2f N", lo, hi);
  EXPECT_NE(r.err.find(loads), std::string::npos) << r.err;
  EXPECT_EQ(plant["provenance"]["inputs"][0]["path"], p("test.csv"));
  EXPECT_EQ(plant["provenance"]["inputs"][0]["role"], "data");

  const Json j = info(p("plant.json"));
  EXPECT_EQ(j["type"], "plant");
  EXPECT_EQ(j["fit"]["load_range_n"], plant["fit"]["load_range_n"]);
  EXPECT_EQ(j["fit"]["pressure_range_kpa"], plant["fit"]["pressure_range_kpa"]);
  EXPECT_EQ(j["regulator"]["dead_time_s"], plant["regulator"]["dead_time_s"]);
  EXPECT_EQ(j["provenance"], plant["provenance"]);

  const std::string track =
      "track --controller pid --estimator truth --reference step "
      "--duration-s 2 --plant " +
      p("plant.json");
  r = run(track + " --load-n 3 --out " + p("outside.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("track: warning: " + p("plant.json") + " was identified on loads "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--load-n 3.00 N is outside them"), std::string::npos) << r.err;
  r = run(track + " --load-n 1.9 --out " + p("inside.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  // A plant fitted on low pressures only: the controller's top range is extrapolated.
  Json low = plant;
  low["fit"]["pressure_range_kpa"] = Json::array({0.0, 150.0});
  write_text(p("low.json"), low.dump());
  r = run("track --controller pid --estimator truth --reference step --duration-s 2 --plant " +
          p("low.json") + " --load-n 1.9 --out " + p("low.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("was identified on pressures up to 150.0 kPa and the controller may "
                       "command up to 300 kPa"),
            std::string::npos)
      << r.err;
  const pamctl::Provenance prov = provenance_from_metadata(read_rig_log(p("inside.csv")).metadata);
  ASSERT_EQ(prov.inputs.size(), 1u);
  EXPECT_EQ(prov.inputs[0].role, "plant");
  EXPECT_EQ(prov.inputs[0].path, p("plant.json"));
}

TEST_F(ProvenanceTool, InfoRefusesWhatIsNotAPamctlFileNamingIt) {
  write_text(p("notes.txt"), "just some words\n1,2\n");
  write_text(p("other.json"), R"({"format": "something-else", "version": 1})");
  write_text(p("cut.json"), R"({"format": "pamctl-model", "vers)");
  write_text(p("empty.csv"), "");
  for (const char* f : {"notes.txt", "other.json", "cut.json", "empty.csv"}) {
    const ToolResult r = run(std::string("info ") + p(f));
    EXPECT_EQ(r.code, 2) << f << ": " << r.err;
    EXPECT_NE(r.last_err_line().find(p(f)), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  // A model file with a malformed provenance is named with the field.
  ASSERT_EQ(run("train --model linear --data " + p("train.csv") + " --out " + p("lin.json")).code,
            0);
  Json model = Json::parse(slurp(p("lin.json")));
  model["provenance"]["inputs"] = "train.csv";
  write_text(p("bad.json"), model.dump());
  const ToolResult r = run("info " + p("bad.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.last_err_line().find("provenance.inputs"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pamctl::test
