// Every option value of every command is checked before any work, and the messages help
// (docs/errors.md, "Options and names"): the tool is run as a user runs it, on real files; each
// refusal is exit 2 with one line on stderr naming the option (file, line, column) and what was
// expected, and no file is created.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

/// A refused command: its arguments, the start of the message and parts it must hold.
struct RefusedCase {
  RefusedCase(std::string args_, std::string start_, std::vector<std::string> parts_ = {})
      : args(std::move(args_)), start(std::move(start_)), parts(std::move(parts_)) {}
  std::string args, start;
  std::vector<std::string> parts;
};

class InputChecks : public ToolTest {
 protected:
  void SetUp() override {
    ToolTest::SetUp();
    write_text(p("good.csv"), kLinearLogHeader + linear_log_rows());
    const ToolResult r =
        run("train --model linear --data " + p("good.csv") + " --out " + p("lin.json"));
    ASSERT_EQ(r.code, 0) << r.err;
  }

  /// Runs a command that must be refused: exit 2, exactly one stderr line that starts with
  /// "pamctl: <start>" and holds every `parts`, and no file added to the folder (the output
  /// options all point into it).
  void expect_refused(const std::string& args, const std::string& start,
                      const std::vector<std::string>& parts = {}) {
    SCOPED_TRACE("pamctl " + args);
    const std::vector<std::string> before = entries();
    const ToolResult r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line only:\n" << r.err;
    const std::string msg = r.last_err_line();
    EXPECT_EQ(msg.rfind("pamctl: " + start, 0), 0u) << msg;
    for (const auto& part : parts) EXPECT_NE(msg.find(part), std::string::npos) << part;
    EXPECT_EQ(entries(), before) << "a file was added or removed";
  }

  /// A track command with the given extra options (the estimator is the truth).
  std::string track(const std::string& extra, const std::string& reference = "step",
                    const std::string& controller = "pid", double duration_s = 2.0) const {
    return "track --controller " + controller + " --estimator truth --reference " + reference +
           " --load-n 1.7 --duration-s " + std::to_string(duration_s) + " --out " + p("log.csv") +
           " " + extra;
  }
};

// The values `pamctl train` used to take for "not given" (issue 17): each one is refused, and
// before any file is read (the data file does not exist: the option is named, not the file).
TEST_F(InputChecks, TrainRefusesEveryBadValueBeforeReadingTheData) {
  const std::string train = "train --model lstm --preset fast --data " + p("missing.csv") +
                            " --out " + p("m.json") + " --log " + p("log.csv") + " ";
  using Case = RefusedCase;
  const std::vector<Case> cases = {
      {"--lr -1", "--lr: setting 'TrainSettings.lr'", {"found -1", "(0, 1]"}},
      {"--lr 0", "--lr: setting 'TrainSettings.lr'", {"found 0", "(0, 1]"}},
      {"--lr nan", "--lr: setting 'TrainSettings.lr'", {"found nan"}},
      {"--lr inf", "--lr: setting 'TrainSettings.lr'", {"found inf"}},
      {"--val-split -0.1", "--val-split: setting 'TrainSettings.val_split'", {"-0.1", "[0, 0.5]"}},
      {"--val-split nan", "--val-split: setting 'TrainSettings.val_split'", {"nan", "[0, 0.5]"}},
      {"--patience -1", "--patience: setting 'TrainSettings.patience'", {"found -1", ">= 0"}},
      {"--seed -1", "--seed: expected a whole number >= 0, found '-1'"},
      {"--seed 1.5", "--seed: expected a whole number >= 0, found '1.5'"},
      {"--epochs abc", "--epochs: expected a whole number, found 'abc'", {"pamctl train --help"}},
      {"--batch 1", "--batch: setting 'TrainSettings.batch'", {"found 1", "2..1000000"}},
      {"--hidden 0", "--hidden/--layers: setting 'TrainSettings.hidden'", {"found 0"}},
      {"--threads 0", "--threads: setting 'TrainSettings.threads'", {"found 0", "1..64"}},
      {"--filter -2", "--filter: expected a count >= 1, found -2"},
  };
  for (const Case& c : cases) expect_refused(train + c.args, c.start, c.parts);
  // A given value that is valid is used (not the preset's): the model says so.
  ASSERT_EQ(run("train --model lstm --preset fast --epochs 1 --lookback 7 --hidden 3 --layers 1 "
                "--threads 1 --data " +
                p("good.csv") + " --out " + p("m.json"))
                .code,
            0);
  EXPECT_EQ(nlohmann::json::parse(slurp(p("m.json")))["lookback"].get<int>(), 7);
}

// The other commands: a value out of range, not finite or not of the option's type is refused
// naming the option and the range, before any input file is read (the inputs do not exist).
TEST_F(InputChecks, EveryCommandRefusesBadValuesBeforeReadingAnyFile) {
  const std::string missing = p("missing.json");
  const std::string track_missing =
      "track --controller mpc --estimator " + missing + " --reference step --out " + p("log.csv");
  using Case = RefusedCase;
  const std::vector<Case> cases = {
      {"simulate --protocol manual --rate-hz nan --out " + p("s.csv"),
       "--rate-hz: setting 'SimulateOptions.rate_hz'",
       {"nan", "(0, 1000]"}},
      {"simulate --protocol manual --rate-hz -5 --out " + p("s.csv"),
       "--rate-hz: setting 'SimulateOptions.rate_hz'",
       {"-5"}},
      {"simulate --protocol manual --seed -1 --out " + p("s.csv"),
       "--seed: expected a whole number >= 0, found '-1'"},
      {track_missing + " --load-n nan", "--load-n: expected 0 ... 3 N", {"found nan"}},
      {track_missing + " --load-n 3.5", "--load-n: expected 0 ... 3 N", {"found 3.5"}},
      {track_missing + " --load-n 1 --duration-s inf",
       "--duration-s: setting 'ClosedLoopSettings.duration_s'",
       {"inf"}},
      {track_missing + " --load-n 1 --rate-hz nan",
       "--rate-hz: setting 'ClosedLoopSettings.rate_hz'",
       {"nan", "0.1 <= rate_hz <= 1000"}},
      {track_missing + " --load-n 1 --horizon 1",
       "--horizon: setting 'MpcSettings.horizon'",
       {"2 ... 200"}},
      {track_missing + " --load-n 1 --deadline-ms nan",
       "--deadline-ms: setting 'MpcSettings.deadline_ms'",
       {"nan", "> 0 ms"}},
      {track_missing + " --load-n 1 --mpc-dt-s nan",
       "--mpc-dt-s: expected a whole multiple of the loop period, found nan"},
      {track_missing + " --load-n 1 --frozen-after-s nan",
       "--frozen-after-s: setting 'SensorCheckSettings.frozen_after_s'",
       {"nan"}},
      {track_missing + " --load-n 1 --seed -3", "--seed: expected a whole number >= 0, found '-3'"},
      {"track --controller pid --estimator " + missing +
           " --reference step --load-n 1 "
           "--horizon 5 --out " +
           p("log.csv"),
       "--horizon: only used by --controller mpc (given pid)"},
      {"identify --data " + p("missing.csv") + " --out " + p("plant.json") + " --basis 1",
       "--basis: setting 'IdentifySettings.basis_size'",
       {"got 1", "2 ... 40"}},
      {"identify --data " + p("missing.csv") + " --out " + p("plant.json") + " --max-gap-s nan",
       "--max-gap-s: setting 'IdentifySettings.max_gap_s'",
       {"nan", "0 ... 10 s"}},
      {"identify --data " + p("missing.csv") + " --out " + p("plant.json") + " --hold-band-kpa -1",
       "--hold-band-kpa: setting 'IdentifySettings.hold_band_kpa'",
       {"got -1", "0 ... 300 kPa"}},
      {"identify --data " + p("missing.csv") + " --out " + p("plant.json") +
           " --max-dead-time-s inf",
       "--max-dead-time-s: setting 'IdentifySettings.max_dead_time_s'",
       {"inf"}},
      {"identify --data " + p("missing.csv") + " --regulator-from " + missing + " --out " +
           p("plant.json") + " --lag-blend-kpa 0",
       "--lag-blend-kpa: setting 'IdentifySettings.lag_blend_kpa'",
       {"got 0"}},
      {"evaluate --model " + missing + " --data " + p("missing.csv") + " --format xml",
       "--format: expected text or json, found 'xml'"},
  };
  for (const Case& c : cases) expect_refused(c.args, c.start, c.parts);
}

#ifdef PAMCTL_TEST_FASTDDS
// The nodes check their options the same way; `node rig --load-n` has track's limits.
TEST_F(InputChecks, NodeOptionsAreCheckedBeforeAnyFileOrParticipant) {
  const std::string missing = p("missing.json");
  const std::string control = "node control --domain 88 --estimator " + missing + " ";
  using Case = RefusedCase;
  const std::vector<Case> cases = {
      {"node rig --domain 88 --load-n 5", "--load-n: expected 0 ... 3 N", {"found 5"}},
      {"node rig --domain 88 --load-n nan", "--load-n: expected 0 ... 3 N", {"found nan"}},
      {"node rig --domain 88 --load-n -0.5", "--load-n: expected 0 ... 3 N", {"found -0.5"}},
      {"node rig --domain 88 --seed -1", "--seed: expected a whole number >= 0, found '-1'"},
      {"node rig --domain 88 --rate-hz nan",
       "--rate-hz: setting 'TransportOptions.rate_hz'",
       {"nan"}},
      {"node rig --domain 300", "--domain: setting 'FastDdsOptions.domain_id'", {"[0, 232]"}},
      {"node rig --domain 88 --transport shm",
       "--transport: expected default or loopback, found 'shm'"},
      {control + "--controller pdi",
       "--controller: expected pid, mpc or constant, found 'pdi' (did you mean 'pid'?)"},
      {control + "--controller constant --command-kpa 400",
       "--command-kpa: expected 0 ... 300 kPa, found 400"},
      {control + "--controller pid --command-kpa 100",
       "--command-kpa: only used by --controller constant (given pid)"},
      {control + "--controller pid --horizon 5",
       "--horizon: only used by --controller mpc (given pid)"},
      {control + "--controller mpc --horizon 500", "--horizon: setting 'MpcSettings.horizon'"},
      {control + "--controller pid --reference-mm 120",
       "--reference-mm: expected 85 ... 99 mm",
       {"found 120"}},
      {control + "--controller pid --reference-mm nan",
       "--reference-mm: expected 85 ... 99 mm",
       {"found nan"}},
      {control + "--controller pid --reference triangle --preroll-s -1",
       "--preroll-s: setting 'ControlNodeSettings.preroll_s'",
       {"-1"}},
      {control + "--controller mpc --mpc-dt-s nan",
       "--mpc-dt-s: expected a whole multiple of the period, found nan"},
      {control + "--controller mpc --deadline-ms nan",
       "--deadline-ms: setting 'MpcSettings.deadline_ms'",
       {"nan"}},
      {control + "--controller pid --reference-mm 90 --preroll-s 2",
       "--preroll-s: only used with --reference"},
      {control + "--controller pid --reference-seed -2",
       "--reference-seed: expected a whole number >= 0, found '-2'"},
  };
  for (const Case& c : cases) expect_refused(c.args, c.start, c.parts);
}

// `node rig` and `node control` at different rates say so instead of waiting silently: the
// control node measures the rig's sample period from the samples (a faster rig: samples
// arrive, at the wrong rate), the rig sees the control node's commands refused for their QoS
// (its deadline follows its rate); with a slower rig the control node sees its samples refused.
TEST_F(InputChecks, NodesAtDifferentRatesSaySo) {
  const std::string tool = PAMCTL_TOOL_PATH;
  const std::string common = " --domain 88 --rig ratecheck --transport loopback --duration-s 4";
  const std::string cmd = "'" + tool + "' node rig --rate-hz 50" + common + " >'" + p("rig.out") +
                          "' 2>&1 & '" + tool + "' node control --rate-hz 10" + common +
                          " --estimator truth --controller constant --command-kpa 100 "
                          "--reference-mm 90 >'" +
                          p("control.out") + "' 2>&1; wait";
  ASSERT_EQ(std::system(("sh -c \"" + cmd + "\"").c_str()), 0);
  const std::string control = slurp(p("control.out")), rig = slurp(p("rig.out"));
  // The period is measured from the samples' stamps (about 0.02 s, with the rig's jitter).
  const std::string warning = "control: warning: rig ratecheck: sensor samples come every ";
  const auto at = control.find(warning);
  ASSERT_NE(at, std::string::npos) << control;
  EXPECT_NEAR(std::atof(control.c_str() + at + warning.size()), 0.02, 0.003) << control;
  EXPECT_NE(control.find("Hz) but this node runs at 10 Hz", at), std::string::npos) << control;
  EXPECT_NE(control.find("give both nodes the same --rate-hz"), std::string::npos) << control;
  EXPECT_NE(rig.find("rig: warning: rig ratecheck: a pressure-command publisher was refused for "
                     "incompatible QoS: is the control node at another --rate-hz than this "
                     "node's 50 Hz?"),
            std::string::npos)
      << rig;

  // A slower rig: its samples never reach the control node, which says why.
  const std::string slow = "'" + tool + "' node rig --rate-hz 10" + common + " >'" + p("rig.out") +
                           "' 2>&1 & '" + tool + "' node control --rate-hz 50" + common +
                           " --estimator truth --controller constant --command-kpa 100 "
                           "--reference-mm 90 >'" +
                           p("control.out") + "' 2>&1; wait";
  ASSERT_EQ(std::system(("sh -c \"" + slow + "\"").c_str()), 0);
  const std::string waiting = slurp(p("control.out"));
  EXPECT_NE(waiting.find("control: warning: rig ratecheck: a sensor publisher was refused for "
                         "incompatible QoS: is the rig node at another --rate-hz than this "
                         "node's 50 Hz?"),
            std::string::npos)
      << waiting;
}
#endif

// A reference file with a row outside the lengths the loop can reach (85-99 mm, `track
// --help`) is refused naming the file, the line, the column and the value.
TEST_F(InputChecks, ReferenceFileOutsideTheReachableRangeNamesTheRow) {
  write_text(p("high.csv"), "# a comment\ntime_s,reference_mm\n0,90\n5,95\n10,120\n20,95\n");
  expect_refused(track("", p("high.csv")), p("high.csv") + ":5: column 'reference_mm'",
                 {"found 120 mm at time 10 s", "expected 85 ... 99 mm"});
  write_text(p("low.csv"), "time_s,reference_mm\n0,84.9\n");
  expect_refused(track("", p("low.csv")), p("low.csv") + ":2: column 'reference_mm'",
                 {"found 84.9 mm"});
  // The ends of the range are reachable.
  write_text(p("edges.csv"), "time_s,reference_mm\n0,85\n1,99\n");
  EXPECT_EQ(run(track("", p("edges.csv"))).code, 0);
#ifdef PAMCTL_TEST_FASTDDS
  expect_refused(
      "node control --domain 88 --estimator truth --controller pid --reference " + p("high.csv"),
      p("high.csv") + ":5: column 'reference_mm'", {"found 120 mm"});
#endif
}

// An unknown name lists the valid ones and suggests the nearest.
TEST_F(InputChecks, UnknownNamesListTheValidOnesAndTheNearest) {
  struct Case {
    std::string args, start;
  };
  const std::vector<Case> cases = {
      {track("", "stepp"),
       "--reference: expected step, triangle, sine, random, smooth-random or a CSV file "
       "(time_s,reference_mm), found 'stepp' (did you mean 'step'?)"},
      {track("", "smooth"),
       "--reference: expected step, triangle, sine, random, smooth-random or a CSV file "
       "(time_s,reference_mm), found 'smooth' (did you mean 'smooth-random'?)"},
      {track("", "step", "pdi"),
       "--controller: expected pid or mpc, found 'pdi' (did you mean 'pid'?)"},
      {track("--format jsno"),
       "--format: expected text or json, found 'jsno' (did you mean "
       "'json'?)"},
      {"train --model lstn --data " + p("good.csv") + " --out " + p("m.json"),
       "--model: expected linear, mlp or lstm, found 'lstn' (did you mean 'lstm'?)"},
      {"train --model gru --data " + p("good.csv") + " --out " + p("m.json"),
       "--model: expected linear, mlp or lstm, found 'gru'"},
      {"train --model lstm --preset fsat --data " + p("good.csv") + " --out " + p("m.json"),
       "--preset: expected paper or fast, found 'fsat' (did you mean 'fast'?)"},
      {"simulate --protocol tran --out " + p("s.csv"),
       "--protocol: expected train, test, manual or train-rich, found 'tran' (did you mean "
       "'train'?)"},
      {"evaluate --model " + p("lin.json") + " --data " + p("good.csv") + " --format jsn",
       "--format: expected text or json, found 'jsn' (did you mean 'json'?)"},
  };
  for (const Case& c : cases) expect_refused(c.args, c.start);
  // The kind in a model file, too.
  std::string model = slurp(p("lin.json"));
  model.replace(model.find("\"linear\""), 8, "\"linaer\"");
  write_text(p("typo.json"), model);
  expect_refused(
      "predict --model " + p("typo.json") + " --data " + p("good.csv") + " --out " + p("o.csv"),
      p("typo.json") + ": field 'kind'", {"(did you mean \"linear\"?)"});
  // A name nothing is near gets the list but no guess.
  const ToolResult r = run(track("--format yaml"));
  EXPECT_EQ(r.last_err_line().find("did you mean"), std::string::npos) << r.err;
}

// An unknown option (or subcommand) is named with the nearest known one of its subcommand.
TEST_F(InputChecks, UnknownOptionsNameTheNearestKnownOne) {
  expect_refused(
      "train --model linear --data " + p("good.csv") + " --out " + p("m.json") + " --lrr 0.1",
      "train: unknown option --lrr; --lrr: did you mean --lr? (see pamctl train --help)");
  expect_refused(track("--refrence-rate-mm-s 3"),
                 "track: unknown option --refrence-rate-mm-s; --refrence-rate-mm-s: did you mean "
                 "--reference-rate-mm-s?");
  expect_refused(track("--frozen-afterr-s 3"), "track: unknown option --frozen-afterr-s",
                 {"did you mean --frozen-after-s?"});  // an option of an option group
  expect_refused("trian", "A subcommand is required; trian: did you mean train?");
  // Nothing near: the option is still named, with the help to read.
  expect_refused(track("--colour red"), "track: unknown option --colour (see pamctl track --help)");
}

// A missing input file has one wording for every input option of every command.
TEST_F(InputChecks, AMissingInputFileHasOneWordingEverywhere) {
  const std::string none = p("none.csv"), nonej = p("none.json");
  const std::string lin = p("lin.json"), good = p("good.csv");
  struct Case {
    std::string args, option, path;
  };
  const std::vector<Case> cases = {
      {"train --model linear --data " + none + " --out " + p("m.json"), "--data", none},
      {"train --model linear --data " + good + " --data " + none + " --out " + p("m.json"),
       "--data", none},
      {"predict --model " + nonej + " --data " + good + " --out " + p("o.csv"), "--model", nonej},
      {"predict --model " + lin + " --data " + none + " --out " + p("o.csv"), "--data", none},
      {"evaluate --model " + lin + " --model " + nonej + " --data " + good, "--model", nonej},
      {"evaluate --model " + lin + " --data " + none, "--data", none},
      {"identify --data " + none + " --out " + p("plant.json"), "--data", none},
      {"identify --data " + good + " --regulator-from " + nonej + " --out " + p("plant.json"),
       "--regulator-from", nonej},
      {"track --controller pid --estimator " + nonej + " --reference step --load-n 1 --out " +
           p("log.csv"),
       "--estimator", nonej},
      {track("--plant " + nonej), "--plant", nonej},
      {track("", none), "--reference", none},
#ifdef PAMCTL_TEST_FASTDDS
      {"node control --domain 88 --estimator " + nonej + " --controller pid", "--estimator", nonej},
      {"node control --domain 88 --estimator truth --controller pid --plant " + nonej, "--plant",
       nonej},
      {"node control --domain 88 --estimator truth --controller pid --reference " + none,
       "--reference", none},
#endif
  };
  for (const Case& c : cases) expect_refused(c.args, c.option + " '" + c.path + "': no such file");
  // A given empty path is refused, never taken for "not given" (the built-in plant, the
  // reference topic).
  expect_refused(track("--plant ''"), "--plant: the path is empty; expected a file");
  expect_refused("identify --data " + good + " --regulator-from '' --out " + p("plant.json"),
                 "--regulator-from: the path is empty; expected a file");
#ifdef PAMCTL_TEST_FASTDDS
  expect_refused("node control --domain 88 --estimator truth --controller pid --reference ''",
                 "--reference: the path is empty; expected a file");
#endif
  // A folder is not a file either.
  expect_refused("predict --model " + dir_.string() + " --data " + good + " --out " + p("o.csv"),
                 "--model '" + dir_.string() + "': is a folder; expected a file");
}

// A column typo suggests the nearest name, and the list of columns found is complete (every
// name, also past the 40 characters a single value is cut at).
TEST_F(InputChecks, AColumnTypoSuggestsTheNearestNameAndListsEveryColumn) {
  std::string text =
      "time_s,pressure_kpa,fibre,length_mm,a_rather_long_extra_column_name_one,"
      "a_rather_long_extra_column_name_two,last_column\n";
  for (int i = 0; i < 5; ++i) text += std::to_string(0.1 * i) + ",150,0.5,95,1,2,3\n";
  write_text(p("typo.csv"), text);
  const std::vector<std::string> parts = {
      "found the columns 'time_s', 'pressure_kpa', 'fibre', 'length_mm', "
      "'a_rather_long_extra_column_name_one', 'a_rather_long_extra_column_name_two', "
      "'last_column'",
      "expected a column named 'fiber' (found 'fibre': did you mean 'fiber'?)"};
  expect_refused(
      "predict --model " + p("lin.json") + " --data " + p("typo.csv") + " --out " + p("o.csv"),
      p("typo.csv") + ":1: column 'fiber'",
      {"the model " + p("lin.json") + " needs input column 'fiber'", parts[0], parts[1]});
  expect_refused("evaluate --model " + p("lin.json") + " --data " + p("typo.csv"),
                 p("typo.csv") + ":1: column 'fiber'", parts);
  expect_refused("train --model linear --data " + p("typo.csv") + " --out " + p("m.json"),
                 p("typo.csv") + ":1: column 'fiber'",
                 {"required column is missing", parts[0], parts[1]});
  // identify names the columns it needs itself (their values may be empty: dropouts).
  ASSERT_EQ(run("simulate --protocol manual --out " + p("manual.csv")).code, 0);
  std::string manual = slurp(p("manual.csv"));
  manual.replace(manual.find("pressure_kpa"), 12, "presure_kpa");
  write_text(p("manual.csv"), manual);
  expect_refused("identify --data " + p("manual.csv") + " --out " + p("plant.json"),
                 p("manual.csv") +
                     ": column 'pressure_kpa': identification needs column "
                     "'pressure_kpa', found the columns 'time_s', 'presure_kpa'",
                 {"(found 'presure_kpa': did you mean 'pressure_kpa'?)"});
  // A typo in the option rather than in the file: the option is named, the file's column
  // suggested.
  expect_refused("train --model linear --inputs pressure_kpa,fiebr --data " + p("good.csv") +
                     " --out " + p("m.json"),
                 p("good.csv") + ":1: column 'fiebr'",
                 {"--inputs names column 'fiebr', which this file lacks (did you mean 'fiber'?); "
                  "found the columns 'time_s', 'pressure_kpa', 'fiber', 'length_mm'"});
  expect_refused(
      "train --model linear --target lenght_mm --data " + p("good.csv") + " --out " + p("m.json"),
      p("good.csv") + ":1: column 'lenght_mm'",
      {"--target names column 'lenght_mm', which this file lacks (did you mean "
       "'length_mm'?)"});
  // A frozen-check input that the model does not have.
  expect_refused("track --controller pid --estimator " + p("lin.json") +
                     " --reference step --load-n 1.7 --duration-s 2 --frozen-inputs fibre --out " +
                     p("log.csv"),
                 "--frozen-inputs: setting 'SensorCheckSettings.frozen_inputs': 'fibre' is not an "
                 "input of this linear model (its inputs: pressure_kpa, fiber) (did you mean "
                 "'fiber'?)");
}

// A ';'-separated file, or decimal commas, get a hint.
TEST_F(InputChecks, SemicolonsAndDecimalCommasGetAHint) {
  const std::string hint =
      "(the file looks ';'-separated: rig logs are comma-separated with '.' decimals)";
  write_text(p("semi.csv"), "time_s;pressure_kpa;fiber;length_mm\n0;150,5;0,5;95\n");
  expect_refused(
      "predict --model " + p("lin.json") + " --data " + p("semi.csv") + " --out " + p("o.csv"),
      p("semi.csv") + ":1:", {hint});
  expect_refused("train --model linear --data " + p("semi.csv") + " --out " + p("m.json"),
                 p("semi.csv") + ":1:", {hint});
  // A comma header with rows in the other locale's format.
  write_text(p("rows.csv"), std::string(kLinearLogHeader) + "0;150,5;0,5;95\n");
  expect_refused(
      "predict --model " + p("lin.json") + " --data " + p("rows.csv") + " --out " + p("o.csv"),
      p("rows.csv") + ":2: column 'time_s'", {"found '0;150'", hint});
  // A reference file from the same spreadsheet, and one with a misspelt column.
  write_text(p("ref_semi.csv"), "time_s;reference_mm\n0;90,5\n");
  expect_refused(track("", p("ref_semi.csv")), p("ref_semi.csv") + ":1: column 'time_s'",
                 {"header lacks column time_s", hint});
  write_text(p("ref_commas.csv"), "time_s,reference_mm\n0,90,5\n");
  expect_refused(track("", p("ref_commas.csv")),
                 p("ref_commas.csv") + ":2:", {"expected 2 cells, got 3 (decimals use '.')"});
  write_text(p("ref_typo.csv"), "time_s,refrence_mm\n0,90\n");
  expect_refused(track("", p("ref_typo.csv")), p("ref_typo.csv") + ":1: column 'reference_mm'",
                 {"found 'time_s', 'refrence_mm' (found 'refrence_mm': did you mean "
                  "'reference_mm'?)"});
  write_text(p("tabs.csv"), "time_s\tpressure_kpa\tfiber\tlength_mm\n0\t150\t0.5\t95\n");
  expect_refused(
      "predict --model " + p("lin.json") + " --data " + p("tabs.csv") + " --out " + p("o.csv"),
      p("tabs.csv") + ":1:", {"the file looks tab-separated"});
}

// `evaluate --format json` has one shape whatever the number of models: {"models": [...]}.
TEST_F(InputChecks, EvaluateJsonHasOneShapeForAnyNumberOfModels) {
  ASSERT_EQ(run("train --model linear --inputs pressure_kpa --data " + p("good.csv") + " --out " +
                p("lin1.json"))
                .code,
            0);
  const ToolResult one =
      run("evaluate --model " + p("lin.json") + " --data " + p("good.csv") + " --format json");
  ASSERT_EQ(one.code, 0) << one.err;
  const ToolResult two = run("evaluate --model " + p("lin.json") + " --model " + p("lin1.json") +
                             " --data " + p("good.csv") + " --format json");
  ASSERT_EQ(two.code, 0) << two.err;
  const auto j1 = nlohmann::json::parse(one.out), j2 = nlohmann::json::parse(two.out);
  ASSERT_EQ(j1.size(), 1u) << one.out;
  ASSERT_EQ(j1.at("models").size(), 1u);
  ASSERT_EQ(j2.size(), 1u) << two.out;
  ASSERT_EQ(j2.at("models").size(), 2u);
  // The same object for the same model, wherever it stands.
  EXPECT_EQ(j1["models"][0], j2["models"][0]);
  EXPECT_EQ(j2["models"][1]["model"], p("lin1.json"));
  for (const auto& m : j2["models"])
    for (const char* key : {"model", "kind", "runs", "rows", "rmse_mm", "targets"})
      EXPECT_TRUE(m.contains(key)) << key;
}

// The text summary of track says "not settled" (never "nan") for a step the run ends before
// the muscle settles.
TEST_F(InputChecks, TrackTextSummaryHasNoNan) {
  write_text(p("late.csv"), "time_s,reference_mm\n0,90\n9.8,90\n9.8,96\n10,96\n");
  const ToolResult r = run(track("", p("late.csv"), "pid", 10.0));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("max 2% settling not settled"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  // JSON keeps null for the same value.
  const ToolResult j = run(track("--format json", p("late.csv"), "pid", 10.0));
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_TRUE(nlohmann::json::parse(j.out)["max_settling_s"].is_null()) << j.out;
}

// Training without a validation split says so in words on its progress lines and summary.
TEST_F(InputChecks, TrainWithoutValidationPrintsNoNan) {
  const ToolResult r =
      run("train --model mlp --preset fast --epochs 2 --hidden 4 --layers 1 "
          "--val-split 0 --patience 0 --threads 1 --data " +
          p("good.csv") + " --out " + p("m.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("val_rmse none (--val-split 0)"), std::string::npos) << r.err;
  // the best epoch is chosen on the training loss then, and the summary says so
  EXPECT_NE(r.err.find("training RMSE (no validation split)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("nan"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pamctl::test
