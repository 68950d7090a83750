// `pamctl rig calibrate` as a user runs it, on synthetic recordings whose least-squares answer
// is known exactly (docs/board-protocol.md, "Calibrating a rig"): the fitted lines and their
// statistics, every refusal and its message, and the rules for --out (an input, an existing
// file, a symlink). The end-to-end run on the firmware in simavr is tests/board/
// test_rig_record.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pamctl/board/board_plant.hpp>
#include <pamctl/board/calibration.hpp>
#include <pamctl/error.hpp>

#include "tool_runner.hpp"

namespace pamctl::test {
namespace {

// The analytic lines of the synthetic recording.
constexpr double kPressureScale = 0.61, kPressureOffset = -61.0;  // kPa per count, kPa
constexpr double kLoadScale = 0.005, kLoadOffset = 0.02;          // N per count, N
constexpr double kNoiseKpa = 0.25, kNoiseN = 0.004;

// A recording whose references are the analytic lines plus noise that is orthogonal to 1 and
// to the counts (+e, -e at every count level), so the least-squares fit is exactly the
// analytic line and the residual RMS and maximum are exactly the noise amplitude: an
// independent reference, not a second copy of the fit. 6 staircase steps x 20 rows at 10 Hz,
// the pressure settling over the first 4 rows of each step.
std::string synthetic_recording() {
  std::string s =
      "# firmware=1.0.0\n"
      "time_s,setpoint_counts,pressure_counts,fiber_counts,load_counts,ref_kpa,ref_n\n";
  const int setpoints[] = {0, 100, 200, 300, 400, 500};
  const int pressure_levels[] = {100, 180, 260, 340, 420, 500};  // counts when settled
  char line[200];
  int row = 0;
  for (int step = 0; step < 6; ++step) {
    for (int k = 0; k < 20; ++k, ++row) {
      // settling: a few counts below the level in the first rows of a step (not at step 0)
      // settling: 4 and 2 counts below the level in rows 0-1 and 2-3 of a step (not step 0)
      const int pc = pressure_levels[step] - (step > 0 && k < 4 ? (k < 2 ? 4 : 2) : 0);
      const int lc = 200 + 40 * ((row / 8) % 6);      // another weight every 8 rows
      const double sign = (k % 2 == 0) ? 1.0 : -1.0;  // +e, -e at every count level
      std::snprintf(line, sizeof line, "%.1f,%d,%d,%d,%d,%.17g,%.17g\n", 0.1 * row, setpoints[step],
                    pc, 300 + step, lc, kPressureScale * pc + kPressureOffset + sign * kNoiseKpa,
                    kLoadScale * lc + kLoadOffset + sign * kNoiseN);
      s += line;
    }
  }
  return s;
}

class RigCalibrate : public ToolTest {
 protected:
  void SetUp() override {
    ToolTest::SetUp();
    write_text(p("rec.csv"), synthetic_recording());
  }
  // Runs `rig calibrate` expecting exit 2 with one stderr line holding every one of `parts`.
  void expect_refused(const std::string& args, const std::vector<std::string>& parts) {
    const ToolResult r = run("rig calibrate " + args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
    for (const auto& part : parts)
      EXPECT_NE(r.err.find(part), std::string::npos) << part << "\n" << r.err;
  }
};

TEST_F(RigCalibrate, SyntheticRecordingGivesTheAnalyticLinesAndTheNoiseAsResidual) {
  const ToolResult r =
      run("rig calibrate " + p("rec.csv") +
          " --known pressure_kpa=ref_kpa --known load_n=ref_n --out " + p("rig.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const board::RigConfig c = board::load_rig_config(p("rig.json"));
  EXPECT_NEAR(c.pressure_kpa.scale, kPressureScale, 1e-12);
  EXPECT_NEAR(c.pressure_kpa.offset, kPressureOffset, 1e-9);
  EXPECT_NEAR(c.load_n.scale, kLoadScale, 1e-12);
  EXPECT_NEAR(c.load_n.offset, kLoadOffset, 1e-10);
  // The other fields are the reference wiring's (no --rig-config).
  const board::RigConfig reference;
  EXPECT_EQ(c.fiber.scale, reference.fiber.scale);
  EXPECT_EQ(c.regulator_kpa_per_count, reference.regulator_kpa_per_count);
  EXPECT_EQ(c.rate_hz, reference.rate_hz);
  // The statistics recorded beside the fields.
  const auto j = nlohmann::json::parse(slurp(p("rig.json")));
  const auto& pk = j["calibration"]["channels"]["pressure_kpa"];
  EXPECT_EQ(pk["points"], 120);
  EXPECT_NEAR(pk["residual_rms"].get<double>(), kNoiseKpa, 1e-9);
  EXPECT_NEAR(pk["residual_max"].get<double>(), kNoiseKpa, 1e-9);
  EXPECT_EQ(pk["known_column"], "ref_kpa");
  EXPECT_EQ(j["calibration"]["provenance"]["inputs"][0]["role"], "data");
  EXPECT_NEAR(j["calibration"]["channels"]["load_n"]["residual_rms"].get<double>(), kNoiseN, 1e-9);
  // The report names each channel with its figures.
  EXPECT_NE(r.out.find("pressure_kpa  scale 0.61"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("120 points"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("residual RMS 0.25"), std::string::npos) << r.out;
}

TEST_F(RigCalibrate, TheRegulatorIsFittedFromTheSettledPressureOfEachStep) {
  // Settled pressure of step s: 0.61 * (100 + 80 s) - 61 = 48.8 s kPa at setpoint 100 s,
  // i.e. exactly 0.488 kPa per count, through the origin. 0.45 s at 10 Hz leaves out 5 rows.
  const ToolResult r =
      run("rig calibrate " + p("rec.csv") +
          " --known pressure_kpa=ref_kpa --fit-regulator --settle-s 0.45 --out " + p("rig.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const board::RigConfig c = board::load_rig_config(p("rig.json"));
  EXPECT_NEAR(c.regulator_kpa_per_count, 0.488, 1e-12);
  const auto j = nlohmann::json::parse(slurp(p("rig.json")));
  EXPECT_EQ(j["calibration"]["regulator"]["points"], 5);  // the vented step says nothing
  EXPECT_EQ(j["calibration"]["regulator"]["settled_rows"], 5 * 15);
  // Without leaving out the settling rows the steps' means are low: another, worse figure.
  ASSERT_EQ(
      run("rig calibrate " + p("rec.csv") +
          " --known pressure_kpa=ref_kpa --fit-regulator --settle-s 0 --out " + p("rig0.json"))
          .code,
      0);
  EXPECT_LT(board::load_rig_config(p("rig0.json")).regulator_kpa_per_count, 0.488 - 1e-4);
}

TEST_F(RigCalibrate, TheBaseConfigsOtherFieldsAreKept) {
  board::RigConfig base;
  base.rate_hz = 50;
  base.watchdog_ms = 400;
  base.baud = 115200;
  base.fiber = {2, 0.004, 0.1};
  base.max_kpa = 250;
  board::save_rig_config(p("base.json"), base);
  ASSERT_EQ(run("rig calibrate " + p("rec.csv") + " --known load_n=ref_n --rig-config " +
                p("base.json") + " --out " + p("rig.json"))
                .code,
            0);
  const board::RigConfig c = board::load_rig_config(p("rig.json"));
  EXPECT_EQ(c.rate_hz, 50);
  EXPECT_EQ(c.watchdog_ms, 400);
  EXPECT_EQ(c.baud, 115200);
  EXPECT_EQ(c.fiber.offset, 0.1);
  EXPECT_EQ(c.max_kpa, 250);
  EXPECT_EQ(c.pressure_kpa.scale, base.pressure_kpa.scale);
  EXPECT_NEAR(c.load_n.scale, kLoadScale, 1e-12);
}

TEST_F(RigCalibrate, ALaserFittedOnABaseWithoutOneIsWiredToChannelFour) {
  // A laser on ADC3: 0.08 mm per count from 60 mm, read against a ruler at four lengths.
  std::string text = "time_s,laser_counts,ref_mm\n";
  const int counts[] = {200, 400, 600, 800};
  for (int i = 0; i < 8; ++i)
    text += std::to_string(0.1 * i) + "," + std::to_string(counts[i / 2]) + "," +
            std::to_string(60.0 + 0.08 * counts[i / 2] + (i % 2 == 0 ? 0.01 : -0.01)) + "\n";
  write_text(p("laser.csv"), text);
  const ToolResult r =
      run("rig calibrate " + p("laser.csv") + " --known length_mm=ref_mm --out " + p("rig.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const board::RigConfig c = board::load_rig_config(p("rig.json"));
  EXPECT_EQ(c.length_mm.channel, 4);  // PAMCTL_WIRE_CH_LASER
  EXPECT_NEAR(c.length_mm.scale, 0.08, 1e-9);
  EXPECT_NEAR(c.length_mm.offset, 60.0, 1e-6);
  EXPECT_NE(r.out.find("length_mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" mm "), std::string::npos) << r.out;
}

// `pamctl info` says what a rig config is: its channels' maps, and the fits and provenance
// that `rig calibrate` recorded; a hand-written one says it has none; a bad one names its field.
TEST_F(RigCalibrate, InfoShowsARigConfigAndWhatItWasCalibratedFrom) {
  ASSERT_EQ(run("rig calibrate " + p("rec.csv") +
                " --known pressure_kpa=ref_kpa --known load_n=ref_n --out " + p("rig.json"))
                .code,
            0);
  ToolResult r = run("info " + p("rig.json") + " --format json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["type"], "rig-config");
  EXPECT_EQ(j["rate_hz"], board::RigConfig{}.rate_hz);
  EXPECT_NEAR(j["channels"]["pressure_kpa"]["scale"].get<double>(), kPressureScale, 1e-12);
  EXPECT_EQ(j["channels"]["pressure_kpa"]["unit"], "kPa");
  EXPECT_EQ(j["channels"]["length_mm"]["wired"], false);
  EXPECT_NEAR(j["calibration"]["channels"]["load_n"]["residual_rms"].get<double>(), kNoiseN, 1e-9);
  EXPECT_FALSE(j["calibration"].contains("provenance"));  // shown as the file's provenance
  EXPECT_EQ(j["provenance"]["inputs"][0]["path"], p("rec.csv"));
  r = run("info " + p("rig.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* part :
       {": rig config (pamctl-rig)", "channel 1: 0.61", "length_mm      not wired",
        "pressure_kpa from pressure_counts against ref_kpa: 120 points", "residual RMS 0.25 kPa",
        "rig calibrate"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << "\n" << r.out;
  // The reference wiring written by hand: no calibration, no provenance.
  write_text(p("hand.json"), R"({"format": "pamctl-rig", "rate_hz": 200})");
  r = run("info " + p("hand.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("200 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("calibration    none recorded"), std::string::npos) << r.out;
  // A misspelt field is refused naming the file and the field, and nothing is printed.
  write_text(p("typo.json"), R"({"format": "pamctl-rig", "channels": {"fiber": {"sclae": 1}}})");
  r = run("info " + p("typo.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.last_err_line().find(p("typo.json")), std::string::npos) << r.err;
  EXPECT_NE(r.last_err_line().find("channels.fiber.sclae"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(RigCalibrate, SaveRigConfigRoundTripsThroughTheLoader) {
  board::RigConfig c;
  c.rate_hz = 333.25;
  c.watchdog_ms = 1234;
  c.baud = 921600;
  c.pressure_kpa = {1, 0.1 + 0.2, -62.123456789012345};
  c.fiber = {2, 1.0 / 3.0, 1e-17};
  c.load_n = {3, -0.0048828125, 5.0};
  c.length_mm = {4, 0.07, 80.5};
  c.regulator_kpa_per_count = 500.0 / 1023.0;
  c.max_kpa = 299.9;
  board::save_rig_config(p("c.json"), c);
  const board::RigConfig back = board::load_rig_config(p("c.json"));
  EXPECT_EQ(back.rate_hz, c.rate_hz);
  EXPECT_EQ(back.watchdog_ms, c.watchdog_ms);
  EXPECT_EQ(back.baud, c.baud);
  for (const auto m : {&board::RigConfig::pressure_kpa, &board::RigConfig::fiber,
                       &board::RigConfig::load_n, &board::RigConfig::length_mm}) {
    EXPECT_EQ((back.*m).channel, (c.*m).channel);
    EXPECT_EQ((back.*m).scale, (c.*m).scale);  // bit for bit
    EXPECT_EQ((back.*m).offset, (c.*m).offset);
  }
  EXPECT_EQ(back.regulator_kpa_per_count, c.regulator_kpa_per_count);
  EXPECT_EQ(back.max_kpa, c.max_kpa);
  EXPECT_EQ(board::format_rig_config(back), board::format_rig_config(c));
  c.rate_hz = 0;  // what the loader would refuse is not written
  EXPECT_THROW(board::save_rig_config(p("bad.json"), c), ConfigError);
  EXPECT_FALSE(fs::exists(p("bad.json")));
}

TEST_F(RigCalibrate, FitLineAgreesWithTheClosedFormOnCountsNearFullScale) {
  // Counts near 1023 with a tiny slope: sums about the means keep the digits.
  std::vector<double> x, y;
  for (int i = 0; i < 50; ++i) {
    x.push_back(1000 + i % 5);
    y.push_back(1e-4 * (1000 + i % 5) + 3.0 + ((i / 5) % 2 == 0 ? 1e-7 : -1e-7));
  }
  const board::LineFit f = board::fit_line(x, y);
  EXPECT_NEAR(f.scale, 1e-4, 1e-12);
  EXPECT_NEAR(f.offset, 3.0, 1e-9);
  EXPECT_EQ(f.levels, 5u);
  EXPECT_NEAR(f.rms, 1e-7, 1e-12);
}

TEST_F(RigCalibrate, CalibrationSettingsAreCheckedAtBothEndsOfEachRange) {
  const auto refused = [](double fraction, double settle_s, const char* field) {
    board::CalibrationSettings s;
    s.max_rms_fraction = fraction;
    s.settle_s = settle_s;
    try {
      s.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  refused(0.9e-6, 1.0, "CalibrationSettings.max_rms_fraction");
  refused(1.01, 1.0, "CalibrationSettings.max_rms_fraction");
  refused(std::nan(""), 1.0, "CalibrationSettings.max_rms_fraction");
  refused(0.01, -0.01, "CalibrationSettings.settle_s");
  refused(0.01, 600.5, "CalibrationSettings.settle_s");
  board::CalibrationSettings edges;
  edges.max_rms_fraction = 1e-6;
  edges.settle_s = 600.0;
  EXPECT_NO_THROW(edges.validate());
}

TEST_F(RigCalibrate, BadRecordingsAreRefusedNamingFileLineColumnAndExpectation) {
  const std::string out = " --out " + p("rig.json");
  // a missing known column: the reader names the header line and lists the columns
  expect_refused(
      p("rec.csv") + " --known pressure_kpa=ref_kpaa" + out,
      {p("rec.csv") + ":2: column 'ref_kpaa'", "required column is missing", "'ref_kpa'"});
  // a missing counts column (a recording without a laser)
  expect_refused(p("rec.csv") + " --known length_mm=ref_kpa" + out,
                 {p("rec.csv") + ":2: column 'laser_counts'", "required column is missing"});
  // a non-finite and an empty reference value, with their line
  std::string text = synthetic_recording();
  {
    // line 5 (metadata, header, 2 rows) gets a nan reference
    std::vector<std::string> lines;
    std::string line;
    std::istringstream in(text);
    while (std::getline(in, line)) lines.push_back(line);
    std::string bad;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::string l = lines[i];
      if (i == 4)
        l = l.substr(0, l.rfind(',', l.rfind(',') - 1)) + ",nan," + l.substr(l.rfind(',') + 1);
      bad += l + "\n";
    }
    write_text(p("nan.csv"), bad);
  }
  expect_refused(p("nan.csv") + " --known pressure_kpa=ref_kpa" + out,
                 {p("nan.csv") + ":5: column 'ref_kpa'", "expected a finite number", "'nan'"});
  // one count level only
  write_text(p("flat.csv"),
             "time_s,pressure_counts,ref_kpa\n0,512,100.1\n0.1,512,100.3\n0.2,512,99.9\n");
  expect_refused(p("flat.csv") + " --known pressure_kpa=ref_kpa" + out,
                 {p("flat.csv") + ": column 'pressure_counts'", "found 1 distinct value(s)",
                  "expected at least 2 distinct count levels"});
  // known values that do not vary: a degenerate fit
  write_text(p("const.csv"), "time_s,pressure_counts,ref_kpa\n0,100,50\n0.1,200,50\n0.2,300,50\n");
  expect_refused(
      p("const.csv") + " --known pressure_kpa=ref_kpa" + out,
      {p("const.csv") + ": column 'ref_kpa'", "every known value is 50 kPa", "degenerate"});
  // a poor fit: a reference that does not follow the counts
  write_text(p("poor.csv"),
             "time_s,load_counts,ref_n\n0,100,1\n0.1,200,3\n0.2,300,1.5\n0.3,400,3.5\n");
  expect_refused(p("poor.csv") + " --known load_n=ref_n" + out,
                 {p("poor.csv") + ": column 'ref_n'", "poor fit: residual RMS", "N",
                  "exceeds 1 % of the known values' span 2.5 N", "--max-residual-pct"});
  // ... which a wider limit accepts
  EXPECT_EQ(
      run("rig calibrate " + p("poor.csv") + " --known load_n=ref_n --max-residual-pct 50" + out)
          .code,
      0);
  fs::remove(p("rig.json"));
  // a regulator fit without two settled steps
  expect_refused(
      p("rec.csv") + " --fit-regulator --settle-s 5" + out,
      {p("rec.csv") + ": column 'setpoint_counts'", "found 0 step(s)", "expected at least 2"});
  EXPECT_FALSE(fs::exists(p("rig.json"))) << "a refused calibration wrote its output";
}

TEST_F(RigCalibrate, BadOptionsAreRefusedBeforeAnyWork) {
  const std::string out = " --out " + p("rig.json");
  expect_refused(p("rec.csv") + out, {"nothing to fit", "--known CHANNEL=COLUMN"});
  expect_refused(p("rec.csv") + " --known pressure=ref_kpa" + out,
                 {"--known: expected", "found 'pressure'", "did you mean 'pressure_kpa'?"});
  expect_refused(p("rec.csv") + " --known ref_kpa" + out, {"--known: expected CHANNEL=COLUMN"});
  expect_refused(p("rec.csv") + " --known load_n=ref_n --known load_n=ref_kpa" + out,
                 {"--known: channel 'load_n' is given twice"});
  expect_refused(p("rec.csv") + " --known load_n=ref_n --max-residual-pct 0" + out,
                 {"--max-residual-pct: expected 0.0001 ... 100 %, found 0"});
  expect_refused(p("rec.csv") + " --known load_n=ref_n --settle-s 1" + out,
                 {"--settle-s: only used with --fit-regulator"});
  expect_refused(p("nope.csv") + " --known load_n=ref_n" + out,
                 {"RECORDING '" + p("nope.csv") + "': no such file"});
  write_text(p("base.json"), "{\"format\": \"pamctl-rig\", \"rate_hz\": \"fast\"}");
  expect_refused(p("rec.csv") + " --known load_n=ref_n --rig-config " + p("base.json") + out,
                 {p("base.json") + ": field 'rate_hz': expected a number"});
  EXPECT_FALSE(fs::exists(p("rig.json")));
}

TEST_F(RigCalibrate, TheOutputNeverReplacesAnInputAnExistingFileOrFollowsASymlinkUnforced) {
  const std::string fit = " --known pressure_kpa=ref_kpa";
  const std::string rec_before = slurp(p("rec.csv"));
  // the output is the recording: refused, even with --force
  expect_refused(p("rec.csv") + fit + " --force --out " + p("rec.csv"),
                 {"--out '" + p("rec.csv") + "' is the same file as the input RECORDING"});
  EXPECT_EQ(slurp(p("rec.csv")), rec_before);
  // ... or the base config
  board::save_rig_config(p("base.json"), board::RigConfig{});
  const std::string base_before = slurp(p("base.json"));
  expect_refused(
      p("rec.csv") + fit + " --rig-config " + p("base.json") + " --force --out " + p("base.json"),
      {"is the same file as the input --rig-config"});
  EXPECT_EQ(slurp(p("base.json")), base_before);
  // an existing good file is kept without --force ...
  write_text(p("rig.json"), "{\"format\": \"pamctl-rig\"}\n");
  expect_refused(p("rec.csv") + fit + " --out " + p("rig.json"),
                 {"--out '" + p("rig.json") + "': the file exists", "without --force"});
  EXPECT_EQ(slurp(p("rig.json")), "{\"format\": \"pamctl-rig\"}\n");
  // ... and a symlink is not followed to the file it names
  fs::create_symlink("rig.json", p("link.json"));
  expect_refused(p("rec.csv") + fit + " --out " + p("link.json"), {"the file exists"});
  EXPECT_EQ(slurp(p("rig.json")), "{\"format\": \"pamctl-rig\"}\n");
  EXPECT_TRUE(fs::is_symlink(p("link.json")));
  // with --force the target is replaced atomically, the link stays a link
  const ToolResult r =
      run("rig calibrate " + p("rec.csv") + fit + " --force --out " + p("link.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(p("link.json")));
  EXPECT_NEAR(board::load_rig_config(p("rig.json")).pressure_kpa.scale, kPressureScale, 1e-12);
  // a device is written in place (never replaced) and '-' is standard output
  const ToolResult dash = run("rig calibrate " + p("rec.csv") + fit + " --out -");
  ASSERT_EQ(dash.code, 0) << dash.err;
  EXPECT_EQ(nlohmann::json::parse(dash.out)["format"], "pamctl-rig");
  EXPECT_NE(dash.err.find("rig calibrate:"), std::string::npos) << "the report goes to stderr";
  // nothing else was left in the folder (no temporary file)
  EXPECT_EQ(entries(), (std::vector<std::string>{"base.json", "link.json", "rec.csv", "rig.json"}));
}

TEST_F(RigCalibrate, RecordRefusesBadOptionsBeforeOpeningTheBoard) {
  const auto refused = [&](const std::string& args, const std::vector<std::string>& parts) {
    const ToolResult r = run("rig record " + args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    for (const auto& part : parts)
      EXPECT_NE(r.err.find(part), std::string::npos) << part << "\n" << r.err;
  };
  const std::string dev = " --driver serial:" + p("no_such_tty");
  refused("--driver sim --out " + p("r.csv"), {"--driver: expected serial:DEVICE", "found 'sim'"});
  refused("--driver serial: --out " + p("r.csv"), {"the device is missing"});
  refused(dev + " --levels-kpa 0,400 --out " + p("r.csv"),
          {"--levels-kpa", "levels_kpa[1]", "400 kPa, expected 0 ... 300 kPa"});
  refused(dev + " --levels-kpa 50 --out " + p("r.csv"), {"--levels-kpa", "expected at least 2"});
  refused(dev + " --hold-s 0 --out " + p("r.csv"), {"--hold-s", "expected 0.1 ... 600 s"});
  write_text(p("r.csv"), "keep\n");
  refused(dev + " --out " + p("r.csv"), {"the file exists", "without --force"});
  EXPECT_EQ(slurp(p("r.csv")), "keep\n");
  refused(dev + " --force --out " + p("r2.csv"),
          {"cannot open the board's serial line '" + p("no_such_tty") + "'"});
  EXPECT_FALSE(fs::exists(p("r2.csv")));
}

}  // namespace
}  // namespace pamctl::test
