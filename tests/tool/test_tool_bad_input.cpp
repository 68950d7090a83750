// What a user of the `pamctl` tool sees on bad input (docs/errors.md): exit code 2, one line on
// stderr that names the file, the line, the column or field, the value found and what was
// expected, and an output file that existed before is left exactly as it was.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/rig_log.hpp>

#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

class ToolBadInput : public ToolTest {
 protected:
  void SetUp() override {
    ToolTest::SetUp();
    write_text(p("good.csv"), kLinearLogHeader + linear_log_rows());
    const ToolResult r =
        run("train --model linear --data " + p("good.csv") + " --out " + p("lin.json"));
    ASSERT_EQ(r.code, 0) << r.err;
  }

  /// Runs a command that fails on bad input; checks exit code 2, exactly one stderr line
  /// "pamctl: <where>..." holding every `parts`, and that `keep` (if given) is unchanged and no
  /// file was added to the folder.
  void expect_refused(const std::string& what, const std::string& args, const std::string& where,
                      const std::vector<std::string>& parts, const std::string& keep = "") {
    SCOPED_TRACE(what + ": pamctl " + args.substr(0, 200));
    std::string before;
    if (!keep.empty()) {
      write_text(keep, "previous contents\n");
      before = slurp(keep);
    }
    const std::vector<std::string> files_before = entries();
    const ToolResult r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.back(), '\n');
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line only:\n" << r.err;
    const std::string msg = r.last_err_line();
    EXPECT_EQ(msg.rfind("pamctl: " + where, 0), 0u) << msg;
    for (const auto& part : parts)
      EXPECT_NE(msg.find(part), std::string::npos) << part << " in " << msg;
    EXPECT_LT(msg.size(), 1000u) << "the message must stay readable";
    if (!keep.empty()) {
      EXPECT_EQ(slurp(keep), before) << "the existing output was changed";
    }
    EXPECT_EQ(entries(), files_before) << "a file was added or removed";
  }
};

struct BadLog {
  std::string what;
  std::string text;
  int line;
  std::vector<std::string> parts;  // column, value, expectation
};

std::vector<BadLog> bad_logs() {
  const std::string h = kLinearLogHeader;
  return {
      {"empty file", "", 1, {"empty", "expected a header"}},
      {"only a byte-order mark", "\xEF\xBB\xBF", 1, {"empty"}},
      {"missing header",
       "0,150,0.5,100\n0.1,151,0.5,100\n",
       1,
       {"missing header", "'0,150,0.5,100'"}},
      {"duplicate column",
       "time_s,pressure_kpa,fiber,fiber\n0,1,2,3\n",
       1,
       {"column 'fiber'", "duplicate"}},
      {"non-numeric value",
       h + "0,150,0.5,100\n0.1,abc,0.5,100\n",
       3,
       {"column 'pressure_kpa'", "'abc'", "expected a number", "field 2 of 4"}},
      {"value with a unit", h + "0,150kPa,0.5,100\n", 2, {"column 'pressure_kpa'", "'150kPa'"}},
      {"NaN in a required column",
       h + "0,nan,0.5,100\n",
       2,
       {"column 'pressure_kpa'", "'nan'", "expected a finite number"}},
      {"infinity",
       h + "0,150,0.5,100\n0.1,150,-inf,100\n",
       3,
       {"column 'fiber'", "'-inf'", "finite"}},
      {"empty required value", h + "0,150,,100\n", 2, {"column 'fiber'", "finite"}},
      {"time repeated",
       h + "0,150,0.5,100\n0.1,150,0.5,100\n0.1,150,0.5,100\n",
       4,
       {"column 'time_s'", "increase", "0.1 after 0.1 on line 3"}},
      {"time going back",
       h + "0,150,0.5,100\n0.2,150,0.5,100\n0.1,150,0.5,100\n",
       4,
       {"column 'time_s'", "0.1 after 0.2"}},
      {"too few fields", h + "0,150,0.5,100\n0.1,150\n", 3, {"expected 4 fields", "found 2"}},
      {"a decimal comma", h + "0,150,0,5,100\n", 2, {"expected 4 fields", "found 5"}},
      {"a 2 MiB line",
       h + "0," + std::string(2u << 20, '5') + ",0.5,100\n",
       2,
       {"longer than 1048576 bytes", "starting with '0,555"}},
      {"invalid UTF-8 in a column name",
       "time_s,pressure_kpa,fiber,l\xe9ngth\n0,1,2,3\n",
       1,
       {"invalid UTF-8"}},
  };
}

TEST_F(ToolBadInput, BadRigLogsExitTwoWithOneMessageAndTheOutputUntouched) {
  for (const BadLog& c : bad_logs()) {
    write_text(p("bad.csv"), c.text);
    const std::string where = p("bad.csv") + ":" + std::to_string(c.line) + ":";
    expect_refused(
        c.what + " (predict)",
        "predict --model " + p("lin.json") + " --data " + p("bad.csv") + " --out " + p("out.csv"),
        where, c.parts, p("out.csv"));
    expect_refused(c.what + " (evaluate)",
                   "evaluate --model " + p("lin.json") + " --data " + p("bad.csv"), where, c.parts);
    expect_refused(c.what + " (train)",
                   "train --model linear --data " + p("bad.csv") + " --out " + p("out.json"), where,
                   c.parts, p("out.json"));
    std::filesystem::remove(p("bad.csv"));
    std::filesystem::remove(p("out.csv"));
    std::filesystem::remove(p("out.json"));
  }
}

TEST_F(ToolBadInput, DataLackingAModelInputNamesTheModelAndTheColumn) {
  write_text(p("bad.csv"), "time_s,pressure_kpa,length_mm\n0,150,100\n0.1,151,100\n");
  expect_refused(
      "no fiber column",
      "predict --model " + p("lin.json") + " --data " + p("bad.csv") + " --out " + p("out.csv"),
      p("bad.csv") + ":1:",
      {"column 'fiber'", "the model " + p("lin.json"), "needs input column 'fiber'"}, p("out.csv"));
  // Training names the missing column too (it is required by the settings).
  expect_refused("no fiber column (train)",
                 "train --model linear --data " + p("bad.csv") + " --out " + p("out.json"),
                 p("bad.csv") + ":1:", {"column 'fiber'", "missing"}, p("out.json"));
}

TEST_F(ToolBadInput, CrlfLineEndingsAndAByteOrderMarkAreAccepted) {
  std::string crlf = "\xEF\xBB\xBF";
  for (char ch : std::string(kLinearLogHeader) + linear_log_rows()) {
    if (ch == '\n') crlf += '\r';
    crlf += ch;
  }
  write_text(p("crlf.csv"), crlf);
  ToolResult r =
      run("predict --model " + p("lin.json") + " --data " + p("crlf.csv") + " --out " + p("a.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("predict --model " + p("lin.json") + " --data " + p("good.csv") + " --out " + p("b.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset a = read_rig_log(p("a.csv")), b = read_rig_log(p("b.csv"));
  ASSERT_EQ(a.rows(), 80u);
  EXPECT_EQ(a.numeric("length_est_mm"), b.numeric("length_est_mm"));
  // An error in such a file still reports the right line.
  write_text(p("bad.csv"), crlf.substr(0, crlf.find("\r\n", 40) + 2) + "0.1,abc,0.5,100\r\n");
  expect_refused(
      "CRLF file with a bad value",
      "predict --model " + p("lin.json") + " --data " + p("bad.csv") + " --out " + p("out.csv"),
      p("bad.csv") + ":3:", {"'abc'"}, p("out.csv"));
}

// A run shorter than the lookback: its window is padded with its first sample (estimates are
// warming up), and evaluate scores only rows from the lookback on, so such a run adds no rows.
TEST_F(ToolBadInput, RunsShorterThanTheLookbackAreNotScored) {
  ToolResult r =
      run("train --model lstm --preset fast --epochs 2 --hidden 4 --layers 1 "
          "--lookback 30 --threads 1 --data " +
          p("good.csv") + " --out " + p("lstm.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  // Run 0: 10 rows (shorter than 30); run 1: the 80 good rows.
  std::string text = "time_s,pressure_kpa,fiber,length_mm,run\n";
  const std::string rows = linear_log_rows();
  std::size_t pos = 0;
  for (int k = 0; k < 80; ++k) {
    const std::size_t nl = rows.find('\n', pos);
    const std::string row = rows.substr(pos, nl - pos);
    if (k < 10) text += row + ",0\n";
    pos = nl + 1;
  }
  pos = 0;
  for (int k = 0; k < 80; ++k) {
    const std::size_t nl = rows.find('\n', pos);
    text += rows.substr(pos, nl - pos) + ",1\n";
    pos = nl + 1;
  }
  write_text(p("runs.csv"), text);
  r = run("evaluate --model " + p("lstm.json") + " --data " + p("runs.csv") + " --format json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto all = nlohmann::json::parse(r.out);
  ASSERT_EQ(all.at("models").size(), 1u) << "one shape for one model as for several";
  const auto& j = all.at("models")[0];
  EXPECT_EQ(j["excluded_per_run"].get<int>(), 29);
  EXPECT_EQ(j["runs"].get<int>(), 2);
  EXPECT_EQ(j["rows"].get<int>(), 80 - 29) << "only the long run is scored";
  // predict still gives an estimate for every row of the short run.
  r = run("predict --model " + p("lstm.json") + " --data " + p("runs.csv") + " --out " +
          p("pred.csv"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Dataset d = read_rig_log(p("pred.csv"));
  ASSERT_EQ(d.rows(), 90u);
  for (std::size_t k = 0; k < 10; ++k) EXPECT_TRUE(std::isfinite(d.numeric("length_est_mm")[k]));

  // Only short runs: nothing can be scored, which is an input error (exit 2), not an RMSE.
  std::string only_short = "time_s,pressure_kpa,fiber,length_mm,run\n";
  for (std::size_t k = 0, at = text.find('\n') + 1; k < 10; ++k) {
    const std::size_t nl = text.find('\n', at);
    only_short += text.substr(at, nl - at + 1);
    at = nl + 1;
  }
  write_text(p("short.csv"), only_short);
  r = run("evaluate --model " + p("lstm.json") + " --data " + p("short.csv"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.err.find("short.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("shorter than its lookback (30 rows)"), std::string::npos) << r.err;
}

// Model files: truncated, wrong format or version, wrong shapes, non-finite weights.
TEST_F(ToolBadInput, BadModelFilesExitTwoNamingFileAndField) {
  const std::string text = slurp(p("lin.json"));
  const auto doc = nlohmann::ordered_json::parse(text);
  auto mutate = [&](auto f) {
    auto j = doc;
    f(j);
    return j.dump(1);
  };
  struct Case {
    std::string what, text, field;
    std::vector<std::string> parts;
  };
  std::string overflow = text;
  {
    // A number beyond double range, as the fuzzer found (nlohmann's out_of_range).
    const auto at = overflow.find("\"values\"");
    ASSERT_NE(at, std::string::npos) << text;
    const auto num = overflow.find_first_of("-0123456789", overflow.find('[', at));
    overflow.insert(num, "1e999,");
  }
  const std::vector<Case> cases = {
      {"truncated", text.substr(0, text.size() / 2), "", {"JSON"}},
      {"empty", "", "", {}},
      {"not JSON", "lookback: 30\n", "", {}},
      {"wrong format name", mutate([](auto& j) { j["format"] = "onnx"; }), "format", {"onnx"}},
      {"wrong version", mutate([](auto& j) { j["version"] = 99; }), "version", {"99"}},
      {"unknown kind", mutate([](auto& j) { j["kind"] = "gru"; }), "kind", {"gru"}},
      {"lookback 0", mutate([](auto& j) { j["lookback"] = 0; }), "lookback", {"0"}},
      {"no inputs", mutate([](auto& j) { j.erase("inputs"); }), "inputs", {}},
      {"wrong weight shape",
       mutate([](auto& j) {
         auto& w = j["weights"][0];
         w["shape"][0] = w["shape"][0].template get<int>() + 1;
       }),
       "weights[0]",
       {}},
      {"non-finite weight (beyond float)",
       mutate([](auto& j) { j["weights"][0]["values"][0] = 1e39; }),
       "weights[0]",
       {}},
      {"weight beyond double", overflow, "", {}},
  };
  for (const Case& c : cases) {
    write_text(p("bad.json"), c.text);
    std::vector<std::string> parts = c.parts;
    if (!c.field.empty()) parts.push_back("field '" + c.field);
    expect_refused(
        "model file: " + c.what,
        "predict --model " + p("bad.json") + " --data " + p("good.csv") + " --out " + p("out.csv"),
        p("bad.json"), parts, p("out.csv"));
    expect_refused("model file: " + c.what + " (evaluate)",
                   "evaluate --model " + p("bad.json") + " --data " + p("good.csv"), p("bad.json"),
                   parts);
  }
}

// Plant files (the MPC's and the PID's prediction model): truncated, wrong format or version,
// wrong shapes, non-finite numbers.
TEST_F(ToolBadInput, BadPlantFilesExitTwoNamingFileAndField) {
  const std::string good = to_json(PlantModel::simulated_rig());
  const auto doc = nlohmann::ordered_json::parse(good);
  auto mutate = [&](auto f) {
    auto j = doc;
    f(j);
    return j.dump(2);
  };
  std::string overflow = good;
  {
    const std::string key = "\"dead_time_s\": ";
    const auto at = overflow.find(key);
    ASSERT_NE(at, std::string::npos) << good;
    const auto end = overflow.find_first_of(",\n}", at + key.size());
    overflow.replace(at + key.size(), end - at - key.size(), "1e999");
  }
  struct Case {
    std::string what, text, field;
  };
  const std::vector<Case> cases = {
      {"truncated", good.substr(0, good.size() / 2), ""},
      {"empty", "", ""},
      {"wrong format name", mutate([](auto& j) { j["format"] = "pamctl-model"; }), "format"},
      {"wrong version", mutate([](auto& j) { j["version"] = 7; }), "version"},
      {"static map of the wrong size",
       mutate([](auto& j) { j["static_map"]["low_load_mm"].push_back(1.0); }),
       "static_map.low_load_mm"},
      {"negative lag", mutate([](auto& j) { j["length"]["lag_s"] = -0.5; }), "length.lag_s"},
      {"dead time beyond double", overflow, ""},
  };
  write_text(p("good_plant.json"), good);
  for (const Case& c : cases) {
    write_text(p("bad_plant.json"), c.text);
    expect_refused("plant file: " + c.what,
                   "track --controller mpc --estimator truth --reference step --load-n 1.7 "
                   "--duration-s 1 --plant " +
                       p("bad_plant.json") + " --out " + p("log.csv"),
                   p("bad_plant.json"),
                   c.field.empty() ? std::vector<std::string>{}
                                   : std::vector<std::string>{"field '" + c.field},
                   p("log.csv"));
  }
  // The good file goes through (so the failures above are the files' fault).
  const ToolResult r =
      run("track --controller pid --estimator truth --reference step --load-n 1.7 "
          "--duration-s 1 --plant " +
          p("good_plant.json") + " --out " + p("log.csv"));
  EXPECT_EQ(r.code, 0) << r.err;
}

// A log without command_kpa (a hand-turned regulator, a recording of the pressure alone):
// identify says it cannot fit the regulator and names the option that gives it one; with
// --regulator-from it fits the rest and takes the regulator from that file, whose own errors
// are refused like any plant file's.
TEST_F(ToolBadInput, IdentifyWithoutCommandsNeedsAGivenRegulator) {
  ASSERT_EQ(run("simulate --protocol manual --seed 1 --out " + p("manual.csv")).code, 0);
  Dataset bare = read_rig_log(p("manual.csv"));
  ASSERT_TRUE(bare.remove(col::kCommand));
  write_rig_log(p("bare.csv"), bare);
  expect_refused("no command_kpa", "identify --data " + p("bare.csv") + " --out " + p("plant.json"),
                 p("bare.csv"), {"column 'command_kpa'", "--regulator-from PLANT.json"},
                 p("plant.json"));
  PlantModel given = PlantModel::simulated_rig();
  auto doc = nlohmann::ordered_json::parse(to_json(given));
  doc["regulator"]["fill_lag_s"] = -0.3;
  write_text(p("bad_plant.json"), doc.dump(2));
  expect_refused("bad regulator file",
                 "identify --data " + p("bare.csv") + " --regulator-from " + p("bad_plant.json") +
                     " --out " + p("plant.json"),
                 p("bad_plant.json"), {"regulator.fill_lag_s"}, p("plant.json"));
  given.dead_time_s = 0.12;  // not the simulator's: the file's value is the one kept
  save_plant_model(given, p("given.json"));
  const ToolResult r = run("identify --data " + p("bare.csv") + " --regulator-from " +
                           p("given.json") + " --out " + p("plant.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("from " + p("given.json")), std::string::npos) << r.out;
  const PlantModel m = load_plant_model(p("plant.json"));
  EXPECT_EQ(m.dead_time_s, 0.12);
  EXPECT_EQ(m.pressure_lag_s, given.pressure_lag_s);
  EXPECT_EQ(m.exhaust_lag_s, given.exhaust_lag_s);
  EXPECT_FALSE(std::isfinite(m.fit_pressure_rmse_kpa)) << "no commands: not measured";
  EXPECT_LT(m.fit_simulation_rmse_mm, 2.0);
}

// A recording with dropouts (empty fields in pressure_kpa and length_mm) is identified, not
// refused: short gaps are bridged, a long one splits its run, and the tool says how many rows
// and where the first one is.
TEST_F(ToolBadInput, IdentifyBridgesEmptyFieldsAndSaysSo) {
  ASSERT_EQ(run("simulate --protocol manual --seed 1 --out " + p("manual.csv")).code, 0);
  Dataset log = read_rig_log(p("manual.csv"));
  log.numeric(col::kPressure)[40] = std::nan("");  // one row at 10 Hz: bridged
  for (std::size_t k = 600; k < 610; ++k) log.numeric(col::kLength)[k] = std::nan("");  // 1 s
  write_rig_log(p("gappy.csv"), log);
  const ToolResult r = run("identify --data " + p("gappy.csv") + " --out " + p("plant.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  for (const std::string part :
       {"11 row(s) miss a value", "data row 41, column pressure_kpa", "1 bridged", "10 left out"})
    EXPECT_NE(r.err.find(part), std::string::npos) << part << " in " << r.err;
  const PlantModel m = load_plant_model(p("plant.json"));
  EXPECT_EQ(m.fit_rows_interpolated, 1u);
  EXPECT_EQ(m.fit_rows_skipped, 10u);
  EXPECT_LT(m.fit_simulation_rmse_mm, 2.0);
}

// Options on the command line: exit 2 and the option or setting named.
TEST_F(ToolBadInput, OutOfRangeOptionsExitTwoNamingTheSetting) {
  const std::string track = "track --estimator truth --reference step --out " + p("log.csv");
  struct Case {
    std::string what, args, where;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"rate 0",
       track + " --load-n 1.7 --controller pid --rate-hz 0",
       "--rate-hz: setting 'ClosedLoopSettings.rate_hz'",
       {"got 0", "0.1 <= rate_hz <= 1000"}},
      {"rate above 1 kHz",
       track + " --load-n 1.7 --controller pid --rate-hz 5000",
       "--rate-hz: setting 'ClosedLoopSettings.rate_hz'",
       {"got 5000"}},
      {"horizon 0",
       track + " --load-n 1.7 --controller mpc --horizon 0",
       "--horizon: setting 'MpcSettings.horizon'",
       {"got 0", "2 ... 200"}},
      {"duration 0",
       track + " --load-n 1.7 --controller pid --duration-s 0",
       "--duration-s: setting 'ClosedLoopSettings.duration_s'",
       {"got 0"}},
      {"load above 3 N", track + " --controller pid --load-n 7", "--load-n", {"0 ... 3", "7"}},
      {"unknown controller",
       track + " --load-n 1.7 --controller lqr",
       "--controller",
       {"expected pid or mpc", "'lqr'"}},
      {"MPC deadline -1 ms",
       track + " --load-n 1.7 --controller mpc --deadline-ms -1",
       "--deadline-ms: setting 'MpcSettings.deadline_ms'",
       {"-1"}},
      {"PID reference rate 0 mm/s",
       track + " --load-n 1.7 --controller pid --reference-rate-mm-s 0",
       "--reference-rate-mm-s: setting 'PidGains.reference_rate_mm_per_s'",
       {"got 0", "> 0 mm/s"}},
      {"MPC grid step not a multiple of the loop period",
       track + " --load-n 1.7 --controller mpc --rate-hz 100 --mpc-dt-s 0.015",
       "--mpc-dt-s",
       {"whole multiple of the loop period 0.01", "0.015"}},
      {"MPC grid step below the loop period",
       track + " --load-n 1.7 --controller mpc --rate-hz 10 --mpc-dt-s 0.05",
       "--mpc-dt-s",
       {"whole multiple", "0.05"}},
      {"MPC reference rate -3 mm/s",
       track + " --load-n 1.7 --controller mpc --reference-rate-mm-s -3",
       "--reference-rate-mm-s: setting 'MpcSettings.reference_rate_mm_per_s'",
       {"-3", "> 0 mm/s"}},
      // a given 0 is a value, never "not given": validate() refuses it
      {"lookback 0",
       "train --model lstm --preset fast --data " + p("good.csv") + " --lookback 0 --out " +
           p("log.csv"),
       "--lookback: setting 'TrainSettings.lookback'",
       {"found 0"}},
      {"epochs 0",
       "train --model lstm --preset fast --data " + p("good.csv") + " --epochs 0 --out " +
           p("log.csv"),
       "--epochs: setting 'TrainSettings.epochs'",
       {"found 0"}},
      {"negative lookback",
       "train --model lstm --data " + p("good.csv") + " --lookback -3 --out " + p("log.csv"),
       "--lookback",
       {"found -3"}},
  };
  for (const Case& c : cases) {
    write_text(p("log.csv"), "previous\n");
    expect_refused(c.what, c.args, c.where, c.parts, p("log.csv"));
  }
}

// Output paths: a missing folder, a file size limit (a full disk) part-way through, and an
// existing file that is replaced only whole.
TEST_F(ToolBadInput, OutputErrorsKeepTheExistingFile) {
  const std::string track =
      "track --controller pid --estimator truth --reference step --load-n 1.7 --duration-s 60 "
      "--out ";
  // Found before the run (docs/errors.md, "Data safety").
  expect_refused("missing folder", track + p("no/such/log.csv"),
                 "--out: cannot write '" + p("no/such/log.csv") + "'",
                 {"the folder '" + p("no/such") + "' does not exist"});
  write_text(p("log.csv"), "previous contents\n");
  const ToolResult full = run(track + p("log.csv"), "trap '' XFSZ; ulimit -f 16; ");
  EXPECT_EQ(full.code, 2) << full.err;
  EXPECT_EQ(
      full.last_err_line().rfind("pamctl: cannot write '" + p("log.csv") + "': writing failed", 0),
      0u)
      << full.err;
  EXPECT_EQ(slurp(p("log.csv")), "previous contents\n");
  // predict on a full disk, too.
  const ToolResult full2 = run(
      "predict --model " + p("lin.json") + " --data " + p("good.csv") + " --out " + p("log.csv"),
      "trap '' XFSZ; ulimit -f 1; ");
  EXPECT_EQ(full2.code, 2) << full2.err;
  EXPECT_EQ(slurp(p("log.csv")), "previous contents\n");
  EXPECT_EQ(entries(), (std::vector<std::string>{"good.csv", "lin.json", "log.csv"}));
  // Without the limit the file is replaced by the complete log.
  const ToolResult ok = run(track + p("log.csv"));
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(read_rig_log(p("log.csv")).rows(), 600u);
  EXPECT_EQ(entries(), (std::vector<std::string>{"good.csv", "lin.json", "log.csv"}));
}

}  // namespace
}  // namespace pamctl::test
