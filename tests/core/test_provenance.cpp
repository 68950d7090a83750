// The provenance record (<pamctl/provenance.hpp>): shell quoting of the command line, the
// rig-log metadata keys and the JSON object of model and plant files.
#include <gtest/gtest.h>

#include <pamctl/error.hpp>
#include <pamctl/provenance.hpp>
#include <pamctl/rig_log.hpp>
#include <string>
#include <vector>

namespace pamctl {
namespace {

TEST(Provenance, ShellQuotingReadsBackEveryWord) {
  const std::vector<std::string> words = {"pamctl",      "train", "--data",  "my data.csv",
                                          "it's",        "",      "a\nb\tc", "\xff\xfe bytes",
                                          "caf\xc3\xa9", " lead", "$HOME",   "back\\slash"};
  const std::string line = quote_command_line(words);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(line.find('\r'), std::string::npos);
  EXPECT_EQ(split_shell_words(line), words) << line;
  EXPECT_EQ(quote_shell_word("--out"), "--out");
  EXPECT_EQ(quote_shell_word("my data.csv"), "'my data.csv'");
  EXPECT_EQ(quote_shell_word("it's"), "'it'\\''s'");
  EXPECT_EQ(quote_shell_word("a\nb"), "$'a\\nb'");
  EXPECT_EQ(quote_shell_word(""), "''");
}

TEST(Provenance, AVeryLongCommandLineIsCut) {
  const std::vector<std::string> words(20000, std::string(10, 'x'));
  const std::string line = quote_command_line(words);
  EXPECT_LE(line.size(), kMaxCommandBytes + 4);
  EXPECT_EQ(line.substr(line.size() - 4), " ...");
}

TEST(Provenance, MetadataRoundTripsThroughARigLog) {
  Provenance p;
  p.pamctl_version = "0.1.0";
  p.command = quote_command_line({"pamctl", "predict", "--data", "a b.csv", "--out", "x\ny"});
  p.inputs = {
      {"a b.csv", "data", 1234, 56}, {"m.json", "model", 99, -1}, {"odd\npath", "", -1, -1}};
  p.created_utc = "2026-12-21T10:50:00Z";
  Dataset d;
  d.set_numeric("time_s", {0.0, 0.1});
  d.metadata = {{"set", "train"}, {"command", "an old one"}, {"input", "old.csv"}};
  set_provenance_metadata(d.metadata, p);
  // The inherited provenance keys are replaced; the command's own metadata stays first.
  ASSERT_GE(d.metadata.size(), 1u);
  EXPECT_EQ(d.metadata.front().first, "set");
  const Dataset back =
      parse_rig_log(format_rig_log(d), "log.csv", RigLogReadOptions::requiring({}));
  const Provenance q = provenance_from_metadata(back.metadata);
  EXPECT_EQ(q.pamctl_version, p.pamctl_version);
  EXPECT_EQ(q.command, p.command);
  EXPECT_EQ(split_shell_words(q.command).back(), "x\ny");
  EXPECT_EQ(q.created_utc, p.created_utc);
  ASSERT_EQ(q.inputs.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(q.inputs[i].path, p.inputs[i].path);
    EXPECT_EQ(q.inputs[i].role, p.inputs[i].role);
    EXPECT_EQ(q.inputs[i].bytes, p.inputs[i].bytes);
    EXPECT_EQ(q.inputs[i].rows, p.inputs[i].rows);
  }
  EXPECT_EQ(back.meta("set"), "train");
}

TEST(Provenance, JsonRoundTripsAndNamesTheMalformedField) {
  Provenance p;
  p.pamctl_version = "0.1.0";
  p.command = "pamctl train --model lstm";
  p.inputs = {{"train.csv", "data", 10, 4}};
  p.created_utc = "2026-12-21T10:50:00Z";
  const Provenance q = provenance_from_json(provenance_to_json(p), "m.json");
  EXPECT_EQ(q.command, p.command);
  ASSERT_EQ(q.inputs.size(), 1u);
  EXPECT_EQ(q.inputs[0].rows, 4);
  EXPECT_TRUE(provenance_from_json("{}", "m.json").empty());
  const std::pair<const char*, const char*> bad[] = {
      {"[]", "provenance"},
      {R"({"command": 3})", "provenance.command"},
      {R"({"inputs": {}})", "provenance.inputs"},
      {R"({"inputs": [3]})", "provenance.inputs[0]"},
      {R"({"inputs": [{"bytes": 3}]})", "provenance.inputs[0].path"},
      {R"({"inputs": [{"path": "a", "bytes": -3}]})", "provenance.inputs[0].bytes"},
      {R"({"inputs": [{"path": "a", "rows": 1.5}]})", "provenance.inputs[0].rows"}};
  for (const auto& [text, field] : bad) {
    try {
      provenance_from_json(text, "m.json");
      ADD_FAILURE() << text << " was accepted";
    } catch (const ModelError& e) {
      EXPECT_EQ(e.field(), field) << text;
      EXPECT_NE(std::string(e.what()).find("m.json"), std::string::npos) << e.what();
    }
  }
  // A path that is not UTF-8 is stored quoted (JSON holds only UTF-8).
  Provenance odd;
  odd.inputs = {{"\xff.csv", "data", -1, -1}};
  EXPECT_EQ(provenance_from_json(provenance_to_json(odd), "m.json").inputs[0].path, "$'\\xff.csv'");
}

}  // namespace
}  // namespace pamctl
