// Tests of the rig-log contract (docs/rig-log.md): round trips, every bad input, atomic writes.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/error.hpp>
#include <pamctl/rig_log.hpp>

namespace pamctl {
namespace {

namespace fs = std::filesystem;

/// A scratch folder removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "pamctl_rig_log_XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }
  /// Names of the entries of the folder, sorted.
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path().filename());
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  fs::path path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Checks that parsing `text` throws a DataError naming file, line and column (the accessors
/// and the message both), with `fragment` in the message.
::testing::AssertionResult fails_with(const std::string& text, std::size_t line,
                                      const std::string& column, const std::string& fragment,
                                      const RigLogReadOptions& options = {}) {
  try {
    (void)parse_rig_log(text, "bad.csv", options);
  } catch (const DataError& e) {
    const std::string msg = e.what();
    auto failure = [&](const std::string& why) {
      return ::testing::AssertionFailure() << why << "; message: " << msg;
    };
    if (e.file() != "bad.csv") return failure("file() is '" + e.file() + "'");
    if (e.line() != line) return failure("line() is " + std::to_string(e.line()));
    if (e.column() != column) return failure("column() is '" + e.column() + "'");
    if (msg.find("bad.csv:" + std::to_string(line) + ":") != 0)
      return failure("message does not start with file:line");
    if (!column.empty() && msg.find("column '" + column + "'") == std::string::npos)
      return failure("message does not name the column");
    if (msg.find(fragment) == std::string::npos) return failure("no '" + fragment + "'");
    if (msg.find('\n') != std::string::npos) return failure("message is not one line");
    return ::testing::AssertionSuccess();
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "wrong exception type: " << e.what();
  }
  return ::testing::AssertionFailure() << "no exception";
}

const RigLogReadOptions kOnlyTime = RigLogReadOptions::requiring({});

/// A dataset with everything the format carries: metadata, two runs, NaN fields, a numeric and
/// a text unknown column, awkward text.
Dataset rich_dataset() {
  Dataset d;
  const char* patterns[] = {"step", "random, slow"};
  for (int r = 0; r < 2; ++r)
    for (int i = 0; i < 6; ++i) {
      Sample s;
      s.time_s = 0.1 * i;
      s.pressure_kpa = 300.0 / 7.0 * i + r;
      s.fiber = 1.0 / (3.0 + i);
      s.load_n = i == 2 ? kNotMeasured : 1.2 + r;
      s.length_mm = 100.0 - std::sqrt(2.0) * i;
      s.command_kpa = i == 4 ? kNotMeasured : 50.0 * i;
      d.append(s, 10 + r, patterns[r]);
    }
  std::vector<double> temp(d.rows());
  std::vector<std::string> note(d.rows());
  const char* notes[] = {"", "007", "say \"hi\"", "a,b", "  padded ", "#hash", "ünïcode", "plain"};
  for (std::size_t i = 0; i < d.rows(); ++i) {
    temp[i] = i == 3 ? kNotMeasured : 20.0 + 1e-17 * static_cast<double>(i) + 0.1;
    note[i] = notes[i % 8];
  }
  d.set_numeric("temperature_c", temp);
  d.set_text("note", note);
  d.metadata = {{"protocol", "train"}, {"seed", "42"}, {"source", "sim v1 (digital twin)"}};
  return d;
}

void expect_same(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.column_names(), b.column_names());
  ASSERT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.metadata, b.metadata);
  for (const auto& n : a.column_names()) {
    ASSERT_EQ(a.has_text(n), b.has_text(n)) << n;
    if (a.has_text(n)) {
      EXPECT_EQ(a.text(n), b.text(n)) << n;
      continue;
    }
    const auto& x = a.numeric(n);
    const auto& y = b.numeric(n);
    for (std::size_t i = 0; i < a.rows(); ++i)
      EXPECT_TRUE((std::isnan(x[i]) && std::isnan(y[i])) || same_bits(x[i], y[i]))
          << n << "[" << i << "]: " << x[i] << " vs " << y[i];
  }
}

// ---------------------------------------------------------------- round trips and acceptance

TEST(RigLog, RoundTripKeepsEverything) {
  TempDir dir;
  const Dataset d = rich_dataset();
  write_rig_log(dir.file("log.csv"), d);
  const Dataset back = read_rig_log(dir.file("log.csv"));
  expect_same(d, back);
  EXPECT_TRUE(back.has_text("note"));  // even though "007" and "" look numeric or empty
  EXPECT_TRUE(back.has_numeric("temperature_c"));
  const auto runs = back.runs();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[1].run, 11);
  EXPECT_EQ(runs[1].pattern, "random, slow");
  EXPECT_TRUE(std::isnan(back.numeric("load_n")[2]));
  EXPECT_EQ(back.meta("seed"), "42");
  // Writing what was read gives the same bytes.
  write_rig_log(dir.file("again.csv"), back);
  EXPECT_EQ(slurp(dir.file("log.csv")), slurp(dir.file("again.csv")));
}

TEST(RigLog, NumbersReadBackBitExactly) {
  const double values[] = {0.1,
                           1.0 / 3.0,
                           -0.0,
                           3.141592653589793,
                           std::numeric_limits<double>::denorm_min(),
                           std::numeric_limits<double>::min(),
                           std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::lowest(),
                           std::numeric_limits<double>::epsilon(),
                           1e-300,
                           123456789012345678.0,
                           299.99999999999994};
  Dataset d;
  std::vector<double> t, x;
  for (std::size_t i = 0; i < std::size(values); ++i) {
    t.push_back(static_cast<double>(i) * 0.1 + 1e-9);
    x.push_back(values[i]);
  }
  d.set_numeric("time_s", t);
  d.set_numeric("pressure_kpa", x);
  d.set_numeric("fiber", x);
  d.set_numeric("other", x);
  TempDir dir;
  write_rig_log(dir.file("n.csv"), d);
  const Dataset back = read_rig_log(dir.file("n.csv"));
  for (const char* c : {"time_s", "pressure_kpa", "fiber", "other"})
    for (std::size_t i = 0; i < d.rows(); ++i)
      EXPECT_TRUE(same_bits(d.numeric(c)[i], back.numeric(c)[i])) << c << "[" << i << "]";
}

TEST(RigLog, AwkwardColumnNamesAreQuotedAndRoundTrip) {
  Dataset d;
  d.set_numeric("#first", {1.0, 2.0});  // would read as a comment line if not quoted
  d.set_numeric("time_s", {0.0, 1.0});
  d.set_numeric("force, N", {3.0, 4.0});
  d.set_text(" say \"x\" ", {"a", "b"});
  const std::string text = format_rig_log(d, "names.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')), "\"#first\",time_s,\"force, N\",\" say \"\"x\"\" \"");
  expect_same(d, parse_rig_log(text, "names.csv", kOnlyTime));
}

// A first column whose name starts with U+FEFF, without metadata above the header: written
// bare it would open the file with what a reader strips as the byte-order mark (the rig_log
// fuzzer's finding: "\t<BOM>\ttime_s,\ttime_s,\tp" parsed, formatted, parsed lost 3 bytes).
TEST(RigLog, AColumnNameStartingWithAByteOrderMarkRoundTrips) {
  Dataset d;
  d.set_numeric("\xEF\xBB\xBF\t\xEF\xBB\xBFtime_s", {1.0});
  d.set_numeric("time_s", {0.0});
  d.set_numeric("p", {2.0});
  const std::string text = format_rig_log(d, "bom.csv");
  EXPECT_EQ(text.front(), '"');
  expect_same(d, parse_rig_log(text, "bom.csv", kOnlyTime));
  expect_same(d, parse_rig_log("\xEF\xBB\xBF" + text, "bom.csv", kOnlyTime));  // with a BOM
}

TEST(RigLog, ColumnOrderIsFreeAndUnknownColumnsAreCarried) {
  const Dataset d = parse_rig_log(
      "fiber,strain,time_s,operator,pressure_kpa\n"
      "1.5,0.01,0,ann,10\n"
      "1.6,,0.1,bob,20\n",
      "x.csv");
  EXPECT_EQ(d.column_names(),
            (std::vector<std::string>{"fiber", "strain", "time_s", "operator", "pressure_kpa"}));
  EXPECT_TRUE(d.has_numeric("strain"));
  EXPECT_TRUE(std::isnan(d.numeric("strain")[1]));
  EXPECT_EQ(d.text("operator"), (std::vector<std::string>{"ann", "bob"}));
  EXPECT_DOUBLE_EQ(d.numeric("pressure_kpa")[1], 20.0);
  EXPECT_EQ(d.runs().size(), 1u);  // no run column: one run
}

TEST(RigLog, UnknownColumnTurnsTextAtFirstNonNumberAndKeepsEarlierText) {
  const Dataset d =
      parse_rig_log("time_s,pressure_kpa,fiber,tag\n0,1,2,1.50\n1,1,2,\n2,1,2,x7\n", "x.csv");
  EXPECT_EQ(d.text("tag"), (std::vector<std::string>{"1.50", "", "x7"}));
}

TEST(RigLog, CommentsMetadataAndBlankLines) {
  const Dataset d = parse_rig_log(
      "# a free comment, with = inside a sentence\n"
      "#rig=bench-2\n"
      "#   seed = 7  \n"
      "\n"
      "time_s,pressure_kpa,fiber\n"
      "\n"
      "0,1,2\n"
      "   \n"
      "1,1,2\n",
      "x.csv");
  EXPECT_EQ(d.rows(), 2u);
  EXPECT_EQ(d.metadata,
            (std::vector<std::pair<std::string, std::string>>{{"rig", "bench-2"}, {"seed", "7"}}));
}

TEST(RigLog, CrlfAndByteOrderMarkAreAccepted) {
  const std::string unix_text = "# k=v\ntime_s,pressure_kpa,fiber,pattern\n0,1,2,a\n1,3,4,b\n";
  std::string dos_text = "\xEF\xBB\xBF";
  for (const char c : unix_text) dos_text += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const Dataset a = parse_rig_log(unix_text, "unix.csv");
  const Dataset b = parse_rig_log(dos_text, "dos.csv");
  expect_same(a, b);
  EXPECT_EQ(b.text("pattern")[1], "b");  // no stray '\r'
  // Line numbers stay right with CRLF.
  EXPECT_TRUE(fails_with("\xEF\xBB\xBFtime_s,pressure_kpa,fiber\r\n0,1,2\r\n1,x,2\r\n", 3,
                         "pressure_kpa", "found 'x'"));
}

TEST(RigLog, QuotedFieldsFollowRfc4180OnOneLine) {
  const Dataset d = parse_rig_log(
      "time_s,pressure_kpa,fiber,pattern,note\n"
      "0,\"1.5\",2,\"step, slow\",\"say \"\"hi\"\"\"\n"
      "1, 2 ,2, \"  kept  \" ,plain\n",
      "q.csv");
  EXPECT_DOUBLE_EQ(d.numeric("pressure_kpa")[0], 1.5);
  EXPECT_EQ(d.text("pattern"), (std::vector<std::string>{"step, slow", "  kept  "}));
  EXPECT_EQ(d.text("note"), (std::vector<std::string>{"say \"hi\"", "plain"}));
}

TEST(RigLog, RunsSplitTheDataAndTimeRestartsPerRun) {
  const Dataset d = parse_rig_log(
      "time_s,pressure_kpa,fiber,run\n0,1,1,1\n0.1,1,1,1\n0,1,1,2\n0.1,1,1,2\n0.2,1,1,2\n",
      "r.csv");
  const auto runs = d.runs();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].size(), 2u);
  EXPECT_EQ(runs[1].run, 2);
  EXPECT_EQ(runs[1].size(), 3u);
}

TEST(RigLog, OptionalColumnsMayBeEmptyOrNan) {
  const Dataset d = parse_rig_log(
      "time_s,pressure_kpa,fiber,load_n,length_mm,command_kpa\n0,1,2,,nan,\n1,1,2,1.5,90,+100\n",
      "o.csv");
  EXPECT_TRUE(std::isnan(d.numeric("load_n")[0]));
  EXPECT_TRUE(std::isnan(d.numeric("length_mm")[0]));
  EXPECT_DOUBLE_EQ(d.numeric("command_kpa")[1], 100.0);
}

TEST(RigLog, RequiredColumnsAreChosenByTheCaller) {
  const std::string only_time = "time_s,length_mm\n0,100\n1,99\n";
  EXPECT_TRUE(fails_with(only_time, 1, "pressure_kpa", "required column is missing"));
  EXPECT_EQ(parse_rig_log(only_time, "t.csv", kOnlyTime).rows(), 2u);
  EXPECT_EQ(parse_rig_log(only_time, "t.csv", RigLogReadOptions::requiring({"length_mm"})).rows(),
            2u);
  RigLogReadOptions train;  // the default sensors plus the ground truth
  train.required.push_back("length_mm");
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber\n0,1,2\n", 1, "length_mm",
                         "expected a column named 'length_mm'", train));
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber,length_mm\n0,1,2,\n", 2, "length_mm",
                         "found an empty field", train));
  // A required unknown column is numeric and finite; a required pattern is non-empty.
  EXPECT_TRUE(fails_with("time_s,strain\n0,abc\n", 2, "strain", "expected a number, found 'abc'",
                         RigLogReadOptions::requiring({"strain"})));
  EXPECT_TRUE(fails_with("time_s,pattern\n0,\n", 2, "pattern", "expected a label",
                         RigLogReadOptions::requiring({"pattern"})));
}

TEST(RigLog, ExampleInTheDocumentationReads) {
  const std::string doc = slurp(PAMCTL_DOCS_DIR "/rig-log.md");
  const std::size_t begin = doc.find("```csv\n");
  ASSERT_NE(begin, std::string::npos) << "docs/rig-log.md has no ```csv example";
  const std::size_t end = doc.find("```", begin + 7);
  const Dataset d =
      parse_rig_log(doc.substr(begin + 7, end - begin - 7), "rig-log.md",
                    RigLogReadOptions::requiring({"pressure_kpa", "fiber", "length_mm"}));
  EXPECT_GE(d.rows(), 4u);
  EXPECT_GE(d.runs().size(), 2u);
  EXPECT_FALSE(d.metadata.empty());
}

// ---------------------------------------------------------------- bad input, one by one

TEST(RigLogBadInput, EmptyFile) {
  EXPECT_TRUE(fails_with("", 1, "", "the file is empty"));
  EXPECT_TRUE(fails_with("\xEF\xBB\xBF", 1, "", "the file is empty"));
}

TEST(RigLogBadInput, MissingHeader) {
  EXPECT_TRUE(fails_with("# only=comments\n\n# here\n", 3, "", "missing header"));
  EXPECT_TRUE(fails_with("# c\n0,1.5,2\n0.1,1.6,2\n", 2, "", "missing header"));
  // A header line that is data in disguise still says what is missing.
  EXPECT_TRUE(fails_with("0,12,step\n", 1, "time_s", "is the header line missing?"));
}

TEST(RigLogBadInput, MissingRequiredColumn) {
  EXPECT_TRUE(fails_with("pressure_kpa,fiber\n1,2\n", 1, "time_s", "required column is missing"));
  EXPECT_TRUE(fails_with("# c\ntime_s,pressure_kpa\n0,1\n", 2, "fiber", "expected a column"));
}

// The message lists every column found (each name on its own, so none is cut off) and names
// a near one as the likely typo; another separator gets a hint instead.
TEST(RigLogBadInput, MissingColumnSuggestsTheNearestAndHintsAtSeparators) {
  RigLogReadOptions need_fiber;
  need_fiber.required = {"fiber"};
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fibre,a_column_with_a_name_longer_than_forty_chars\n",
                         1, "fiber",
                         "found the columns 'time_s', 'pressure_kpa', 'fibre', "
                         "'a_column_with_a_name_longer_than_forty_chars'; expected a column named "
                         "'fiber' (found 'fibre': did you mean 'fiber'?)",
                         need_fiber));
  EXPECT_TRUE(fails_with("time_s;pressure_kpa;fiber\n0;1,5;2\n", 1, "time_s",
                         "(the file looks ';'-separated: rig logs are comma-separated with '.' "
                         "decimals)",
                         need_fiber));
  EXPECT_TRUE(fails_with("time_s,fiber\n0;1,5\n", 2, "time_s",
                         "expected a number, found '0;1' (field 1 of 2) (the file looks "
                         "';'-separated",
                         need_fiber));
  EXPECT_TRUE(fails_with("time_s\tfiber\n", 1, "time_s", "the file looks tab-separated"));
}

TEST(RigLogBadInput, DuplicateOrEmptyColumnName) {
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber,time_s\n", 1, "time_s",
                         "field 4 of the header repeats field 1"));
  EXPECT_TRUE(fails_with("time_s,,fiber\n", 1, "", "empty column name (field 2"));
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber,\n", 1, "", "empty column name (field 4"));
}

TEST(RigLogBadInput, NonNumericValue) {
  const std::string h = "time_s,pressure_kpa,fiber,load_n\n0,1,2,3\n";
  EXPECT_TRUE(fails_with(h + "1,1,abc,3\n", 3, "fiber", "expected a number, found 'abc'"));
  EXPECT_TRUE(fails_with(h + "1,1,2,3 N\n", 3, "load_n", "found '3 N' (field 4 of 4)"));
  EXPECT_TRUE(fails_with(h + "1,1,+-2,3\n", 3, "fiber", "found '+-2'"));
  EXPECT_TRUE(fails_with(h + "1,1,0x10,3\n", 3, "fiber", "found '0x10'"));
  EXPECT_TRUE(fails_with(h + "0x1,1,2,3\n", 3, "time_s", "found '0x1'"));
  EXPECT_TRUE(fails_with(h + "1,1e999,2,3\n", 3, "pressure_kpa", "out of the range"));
  // The offending text is escaped and cut so that the message stays one short line.
  EXPECT_TRUE(fails_with(h + "1,1,\x01\x02" + std::string(100, 'z') + ",3\n", 3, "fiber",
                         "found '\\x01\\x02zzz"));
}

TEST(RigLogBadInput, NonFiniteRequiredValue) {
  const std::string h = "time_s,pressure_kpa,fiber\n";
  EXPECT_TRUE(fails_with(h + "0,nan,2\n", 2, "pressure_kpa", "found 'nan'"));
  EXPECT_TRUE(fails_with(h + "0,1,inf\n", 2, "fiber", "expected a finite number"));
  EXPECT_TRUE(fails_with(h + "0,1,-Infinity\n", 2, "fiber", "found '-Infinity'"));
  EXPECT_TRUE(fails_with(h + "0,1,\n", 2, "fiber", "found an empty field"));
  EXPECT_TRUE(fails_with(h + "nan,1,2\n", 2, "time_s", "found 'nan'"));
  EXPECT_TRUE(fails_with(h + ",1,2\n", 2, "time_s", "found an empty field"));
  // Optional standard columns may be "not measured" but never infinite.
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber,load_n\n0,1,2,inf\n", 2, "load_n",
                         "expected a finite number or an empty field"));
}

TEST(RigLogBadInput, RunIsNotAnInteger) {
  const std::string h = "time_s,pressure_kpa,fiber,run\n";
  EXPECT_TRUE(fails_with(h + "0,1,2,1.5\n", 2, "run", "expected an integer run id"));
  EXPECT_TRUE(fails_with(h + "0,1,2,1.5\n", 2, "run", "found '1.5'"));
  EXPECT_TRUE(fails_with(h + "0,1,2,one\n", 2, "run", "found 'one'"));
  EXPECT_TRUE(fails_with(h + "0,1,2,\n", 2, "run", "found an empty field"));
  EXPECT_TRUE(fails_with(h + "0,1,2,1e3\n", 2, "run", "found '1e3'"));
  EXPECT_TRUE(fails_with(h + "0,1,2,9007199254740993\n", 2, "run", "at most 2^53"));
}

TEST(RigLogBadInput, WrongFieldCount) {
  const std::string h = "time_s,pressure_kpa,fiber,pattern\n0,1,2,a\n";
  EXPECT_TRUE(fails_with(h + "1,1,2\n", 3, "pattern", "expected 4 fields"));
  EXPECT_TRUE(fails_with(h + "1,1\n", 3, "fiber", "found 2; no value for this column"));
  EXPECT_TRUE(fails_with(h + "1,1,2,a,b,c\n", 3, "pattern", "found 6: 'b,c' follows"));
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber\n0,1,2,5\n", 2, "fiber", "decimals use '.'"));
}

TEST(RigLogBadInput, TimeNotIncreasingWithinARun) {
  const std::string h = "time_s,pressure_kpa,fiber\n0,1,2\n0.1,1,2\n";
  EXPECT_TRUE(fails_with(h + "0.1,1,2\n", 4, "time_s", "found 0.1 after 0.1 on line 3"));
  EXPECT_TRUE(fails_with(h + "0.05,1,2\n", 4, "time_s", "the file is one run"));
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber,run\n0,1,2,4\n1,1,2,4\n\n1,1,2,4\n", 5,
                         "time_s", "(run 4)"));
  // A run that reappears after another would merge two experiments.
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber,run\n0,1,2,1\n0,1,2,2\n1,1,2,1\n", 4, "run",
                         "run 1 appears again"));
}

TEST(RigLogBadInput, VeryLongLine) {
  // The default limit (1 MiB) accepts a long line and refuses a longer one.
  const std::string big(std::size_t{1} << 20, '7');
  const std::string h = "time_s,pressure_kpa,fiber,extra\n";
  EXPECT_NO_THROW((void)parse_rig_log(h + "0,1,2," + big.substr(0, (1 << 20) - 6) + "\n", "ok"));
  EXPECT_TRUE(fails_with(h + "0,1,2,3\n1,1,2," + big + "\n", 3, "", "longer than 1048576 bytes"));
  // The limit is an option; a header line is a line too.
  RigLogReadOptions small;
  small.max_line_bytes = 16;
  EXPECT_TRUE(fails_with(h, 1, "", "longer than 16 bytes", small));
}

TEST(RigLogBadInput, BrokenQuotes) {
  const std::string h = "time_s,pressure_kpa,fiber,pattern\n";
  EXPECT_TRUE(fails_with(h + "0,1,2,\"open\n", 2, "pattern", "not closed on this line"));
  EXPECT_TRUE(fails_with(h + "0,1,2,\"two\nlines\"\n", 2, "pattern", "line breaks inside quotes"));
  EXPECT_TRUE(fails_with(h + "0,\"1\"x,2,a\n", 2, "pressure_kpa", "after a closing quote"));
}

TEST(RigLogBadInput, CommentAfterHeader) {
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber\n0,1,2\n# late=1\n", 3, "time_s",
                         "belong before the header"));
}

TEST(RigLogBadInput, InvalidUtf8InText) {
  const std::string h = "time_s,pressure_kpa,fiber,pattern\n";
  EXPECT_TRUE(fails_with(h + "0,1,2,caf\xE9\n", 2, "pattern", "invalid UTF-8"));
  EXPECT_TRUE(fails_with(h + "0,1,2,a" + std::string(1, '\0') + "b\n", 2, "pattern", "NUL"));
  EXPECT_TRUE(fails_with("time_s,pressure_kpa,fiber,x\xC0\xAF\n", 1, "", "invalid UTF-8"));
  EXPECT_TRUE(fails_with("# k=\xFF\ntime_s\n", 1, "", "invalid UTF-8", kOnlyTime));
  // An unknown column that turns text is checked too.
  EXPECT_TRUE(
      fails_with("time_s,tag\n0,1\n1,\xED\xA0\x80\n", 3, "tag", "invalid UTF-8", kOnlyTime));
}

TEST(RigLogBadInput, UnreadableFile) {
  TempDir dir;
  for (const std::string& path : {dir.file("missing.csv"), dir.path().string()}) {
    try {
      (void)read_rig_log(path);
      ADD_FAILURE() << "no exception for " << path;
    } catch (const DataError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("cannot"), std::string::npos) << e.what();
    }
  }
}

TEST(RigLogBadInput, FileErrorsNameThePath) {
  TempDir dir;
  spit(dir.file("bad.csv"), "time_s,pressure_kpa,fiber\n0,1,2\n1,1,oops\n");
  try {
    (void)read_rig_log(dir.file("bad.csv"));
    FAIL() << "no exception";
  } catch (const DataError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir.file("bad.csv") + ":3: column 'fiber'", 0), 0u)
        << e.what();
  }
}

TEST(RigLog, FileReadInBlocksEqualsTextInMemory) {
  // Lines straddle the reader's 1 MiB blocks; one long line spans a whole block.
  std::string text = "\xEF\xBB\xBF# k=v\r\ntime_s,pressure_kpa,fiber,note\r\n";
  for (int i = 0; i < 60000; ++i) {
    text += std::to_string(i) + ",1.25,2," + (i == 30000 ? std::string(900000, 'n') : "ab");
    text += i % 2 ? "\r\n" : "\n";
  }
  text += "60000,1,2,last";  // no line end at the end of the file
  TempDir dir;
  spit(dir.file("blocks.csv"), text);
  const Dataset from_file = read_rig_log(dir.file("blocks.csv"));
  expect_same(from_file, parse_rig_log(text, "mem"));
  EXPECT_EQ(from_file.rows(), 60001u);
  EXPECT_EQ(from_file.text("note")[30000].size(), 900000u);
  EXPECT_EQ(from_file.text("note")[60000], "last");
}

TEST(RigLog, ReadsFromAPipe) {
  // No size is known in advance (a pipe, e.g. `pamctl train --data /dev/stdin`).
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::string text = "time_s,pressure_kpa,fiber\n";
  for (int i = 0; i < 20000; ++i) text += std::to_string(i) + ",1.5,2\n";
  std::thread writer([&] {
    for (std::size_t done = 0; done < text.size();) {
      const ssize_t n =
          ::write(fds[1], text.data() + done, std::min<std::size_t>(4096, text.size() - done));
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    ::close(fds[1]);
  });
  Dataset d;
  EXPECT_NO_THROW(d = read_rig_log("/proc/self/fd/" + std::to_string(fds[0])));
  writer.join();
  ::close(fds[0]);
  EXPECT_EQ(d.rows(), 20000u);
  EXPECT_DOUBLE_EQ(d.numeric("time_s")[19999], 19999.0);
}

TEST(RigLogBadInput, VeryLongLineInAFile) {
  TempDir dir;
  spit(dir.file("long.csv"),
       "time_s,pressure_kpa,fiber\n0,1,2\n1,1," + std::string(3 << 20, '5') + "\n2,1,2\n");
  try {
    (void)read_rig_log(dir.file("long.csv"));
    FAIL() << "no exception";
  } catch (const DataError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(std::string(e.what()).rfind(dir.file("long.csv") + ":3: line is longer than", 0), 0u)
        << e.what();
  }
}

TEST(RigLogBadInput, InvalidOptions) {
  EXPECT_THROW((void)parse_rig_log("time_s\n", "x", RigLogReadOptions::requiring({""})),
               ConfigError);
  EXPECT_THROW(
      (void)parse_rig_log("time_s\n", "x", RigLogReadOptions::requiring({"fiber", "fiber"})),
      ConfigError);
  RigLogReadOptions zero;
  zero.max_line_bytes = 0;
  try {
    zero.validate();
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "RigLogReadOptions.max_line_bytes");
  }
}

// ---------------------------------------------------------------- writing

TEST(RigLogWrite, RefusesDataTheFormatCannotHoldBeforeTouchingTheDisk) {
  TempDir dir;
  const std::string path = dir.file("out.csv");
  auto refused = [&](const Dataset& d, const std::string& column) {
    try {
      write_rig_log(path, d);
    } catch (const DataError& e) {
      EXPECT_EQ(e.column(), column) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      return !fs::exists(path);
    }
    return false;
  };
  Dataset d = rich_dataset();
  auto note = d.text("note");
  note[1] = "two\nlines";
  d.set_text("note", note);
  EXPECT_TRUE(refused(d, "note"));

  d = rich_dataset();
  d.metadata.emplace_back("a=b", "c");
  EXPECT_TRUE(refused(d, ""));
  d = rich_dataset();
  d.metadata.emplace_back("k", "line\nbreak");
  EXPECT_TRUE(refused(d, ""));

  d = rich_dataset();
  d.numeric("time_s")[3] = kNotMeasured;
  EXPECT_TRUE(refused(d, "time_s"));
  d = rich_dataset();
  d.numeric("time_s")[3] = d.numeric("time_s")[2];
  EXPECT_TRUE(refused(d, "time_s"));
  d = rich_dataset();
  d.numeric("run")[0] = 1.5;
  EXPECT_TRUE(refused(d, "run"));
  d = rich_dataset();
  d.numeric("run")[0] = 11.0;  // run 11 split in two blocks
  EXPECT_TRUE(refused(d, "run"));
  d = rich_dataset();
  d.numeric("load_n")[0] = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(refused(d, "load_n"));
  d = rich_dataset();
  d.set_text("fiber", std::vector<std::string>(d.rows(), "x"));
  EXPECT_TRUE(refused(d, "fiber"));
  d = rich_dataset();
  d.set_numeric("bad\nname", std::vector<double>(d.rows(), 1.0));
  EXPECT_TRUE(refused(d, "bad\nname"));
  d = rich_dataset();
  d.set_text("pattern", std::vector<std::string>(d.rows(), "caf\xE9"));
  EXPECT_TRUE(refused(d, "pattern"));
  d = rich_dataset();
  d.numeric("time_s")[0] = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(refused(d, "time_s"));
  Dataset no_time;
  no_time.set_numeric("fiber", {1.0});
  EXPECT_TRUE(refused(no_time, "time_s"));
}

TEST(RigLogWrite, ReplacesAnExistingFileAndKeepsItsPermissions) {
  TempDir dir;
  const std::string path = dir.file("log.csv");
  spit(path, "old contents\n");
  ::chmod(path.c_str(), 0640);
  write_rig_log(path, rich_dataset());
  EXPECT_NO_THROW((void)read_rig_log(path));
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"log.csv"});  // no temporary file left
}

/// write_file_atomically must throw IoError naming `path`, keep `dir` as it was.
void expect_atomic_failure(const TempDir& dir, const std::string& path) {
  const auto before = dir.entries();
  const std::string old = fs::is_regular_file(path) ? slurp(path) : std::string();
  try {
    write_file_atomically(path, std::string(1 << 20, 'x'));
    ADD_FAILURE() << "no exception for " << path;
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + path + "'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(dir.entries(), before);  // no temporary file left, nothing removed
  if (fs::is_regular_file(path)) {
    EXPECT_EQ(slurp(path), old);
  }
}

TEST(RigLogWrite, PathIsAFolder) {
  TempDir dir;
  fs::create_directory(dir.file("sub"));
  spit(dir.file("sub/keep.csv"), "keep\n");
  expect_atomic_failure(dir, dir.file("sub"));
  EXPECT_EQ(slurp(dir.file("sub/keep.csv")), "keep\n");
  EXPECT_THROW(write_rig_log(dir.file("sub"), rich_dataset()), IoError);
}

TEST(RigLogWrite, MissingFolderOrFileAsFolder) {
  TempDir dir;
  expect_atomic_failure(dir, dir.file("no/such/folder/log.csv"));
  spit(dir.file("plain"), "data\n");
  expect_atomic_failure(dir, dir.file("plain/log.csv"));
}

TEST(RigLogWrite, UnwritableFolder) {
  TempDir dir;
  const std::string path = dir.file("log.csv");
  spit(path, "old\n");
  ::chmod(dir.path().c_str(), 0555);
  if (::geteuid() != 0) {
    expect_atomic_failure(dir, path);
    return;
  }
  // Root writes anywhere: try as an unprivileged user in a child process.
  const auto before = dir.entries();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int code = 3;
    if (::setgid(65534) == 0 && ::setuid(65534) == 0) {
      try {
        write_file_atomically(path, "new\n");
        code = 1;  // wrote: wrong
      } catch (const IoError& e) {
        code = std::string(e.what()).find("'" + path + "'") != std::string::npos ? 0 : 2;
      } catch (...) {
        code = 4;
      }
    }
    ::_exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: wrote, 2: message without the path, 3: setuid failed";
  EXPECT_EQ(dir.entries(), before);
  EXPECT_EQ(slurp(path), "old\n");
}

TEST(RigLogWrite, FullDiskLeavesTheExistingFileUntouched) {
  // A file-size limit makes write() fail part-way (EFBIG), as a full disk does (ENOSPC).
  TempDir dir;
  const std::string path = dir.file("log.csv");
  spit(path, "old contents\n");
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  rlimit small = old_limit;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  expect_atomic_failure(dir, path);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &old_limit), 0);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(slurp(path), "old contents\n");
}

// ---------------------------------------------------------------- size

TEST(RigLog, MillionRowsRead) {
  constexpr std::size_t kRows = 1000000;
  // Columns are filled directly (append() per row would dominate the test's time under ASan).
  std::vector<double> time_s(kRows), pressure(kRows), fiber(kRows), length(kRows), run(kRows);
  std::vector<std::string> pattern(kRows);
  for (std::size_t i = 0; i < kRows; ++i) {
    time_s[i] = 0.01 * static_cast<double>(i % 100000);
    pressure[i] = static_cast<double>(i % 300) + 0.25;
    fiber[i] = 1.0 + 1e-6 * static_cast<double>(i % 1000);
    length[i] = 100.0 - 0.05 * static_cast<double>(i % 300);
    run[i] = static_cast<double>(i / 100000);
    pattern[i] = i % 2 ? "step" : "random";
  }
  Dataset d;
  d.set_numeric("time_s", time_s);
  d.set_numeric("pressure_kpa", pressure);
  d.set_numeric("fiber", fiber);
  d.set_numeric("length_mm", length);
  d.set_text("pattern", pattern);
  d.set_numeric("run", run);
  TempDir dir;
  write_rig_log(dir.file("big.csv"), d);
  const Dataset back = read_rig_log(dir.file("big.csv"));
  ASSERT_EQ(back.rows(), kRows);
  EXPECT_EQ(back.runs().size(), 10u);
  EXPECT_EQ(back.numeric("fiber"), d.numeric("fiber"));
  EXPECT_EQ(back.text("pattern")[kRows - 1], "step");
}

}  // namespace
}  // namespace pamctl
