#include <pamctl/rig_log.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include <pamctl/error.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/names.hpp>

#include "utf8.hpp"

// The rig-log contract is written down in docs/rig-log.md; keep the two in step.

namespace pamctl {
namespace {

constexpr std::size_t kShowMax = 40;
// Column names in the list of the columns found: whole unless absurdly long.
constexpr std::size_t kShowNameMax = 200;
// Run ids are stored as doubles in the Dataset: beyond 2^53 they would not be exact.
constexpr std::int64_t kMaxRunId = std::int64_t{1} << 53;

bool is_space(char c) noexcept { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// The offending text for a message: quoted, cut at `max` bytes, and with control and
/// non-ASCII bytes escaped so that the message stays one printable line.
std::string shown(std::string_view s, std::size_t max = kShowMax) {
  std::string out = "'";
  for (const char ch : s.substr(0, max)) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7f) {
      out += ch;
    } else {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  out += s.size() > max ? "...'" : "'";
  return out;
}

std::string format_number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// Offset of the first byte that is not part of valid UTF-8, or is NUL or a carriage return
/// (a CR inside a line could not be written back: it would end the line), or npos.
std::size_t invalid_utf8_at(std::string_view s) noexcept {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == 0 || c == '\r') return i;
    const std::size_t len = detail::utf8_sequence_length(s, i);
    if (len == 0) return i;
    i += len;
  }
  return std::string_view::npos;
}

enum class ParseResult { kOk, kNotANumber, kOutOfRange };

ParseResult parse_double(const char* b, const char* e, double& v) noexcept {
  if (b != e && *b == '+') {
    ++b;
    if (b != e && (*b == '+' || *b == '-')) return ParseResult::kNotANumber;
  }
  if (b == e) return ParseResult::kNotANumber;
  const auto r = std::from_chars(b, e, v);
  if (r.ec == std::errc::result_out_of_range && r.ptr == e) return ParseResult::kOutOfRange;
  return r.ec == std::errc() && r.ptr == e ? ParseResult::kOk : ParseResult::kNotANumber;
}

bool parse_int64(const char* b, const char* e, std::int64_t& v) noexcept {
  if (b != e && *b == '+') {
    ++b;
    if (b != e && *b == '-') return false;
  }
  if (b == e) return false;
  const auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

bool is_standard_numeric(std::string_view name) noexcept {
  return name == col::kTime || name == col::kPressure || name == col::kFiber ||
         name == col::kLoad || name == col::kLength || name == col::kCommand;
}

/// One field of a line: [b, e) is its content (without surrounding blanks or quotes).
struct Field {
  const char* b = nullptr;
  const char* e = nullptr;
  bool quoted = false;
  bool escaped = false;  // contains "" pairs still to be turned into "
  std::string_view view() const noexcept { return {b, static_cast<std::size_t>(e - b)}; }
};

/// Appends the value of `f` to `out`, turning "" pairs into ".
void append_unescaped(std::string& out, const Field& f) {
  if (!f.escaped) {
    out.append(f.b, f.e);
    return;
  }
  for (const char* p = f.b; p < f.e; ++p) {
    out += *p;
    if (*p == '"') ++p;  // the second quote of a "" pair
  }
}

std::string unescape(const Field& f) {
  std::string s;
  append_unescaped(s, f);
  return s;
}

/// The rig-log grammar, fed one line at a time (so that files can be read in blocks and text
/// in memory without a copy). Nothing it keeps points into the lines it was given.
class Parser {
 public:
  /// `size_hint`: about how many bytes will be fed, to size the columns once.
  Parser(const std::string& name, const RigLogReadOptions& options, std::size_t size_hint)
      : name_(name), options_(options), size_hint_(size_hint) {}

  /// One line [p, le), without its '\n' (a trailing '\r' is removed here).
  void line(const char* p, const char* le);
  /// The next line is longer than the limit; [p, p + n) is its start.
  [[noreturn]] void line_too_long(const char* p, std::size_t n) {
    ++line_;
    fail("", "line is longer than " + std::to_string(options_.max_line_bytes) +
                 " bytes (the limit; is this a rig log?), starting with " +
                 shown(std::string_view(p, n)));
  }
  /// After the last line: the checks of the whole file, then the dataset.
  Dataset finish();

 private:
  enum class Kind {
    kNumber,  // a standard or required numeric column: anything else is an error
    kRunId,   // `run`: an integer
    kText,    // `pattern`: text
    kAuto,    // an unknown column: numeric while every value parses, then text
  };
  struct Column {
    std::string name;
    Kind kind = Kind::kAuto;
    bool required = false;
    bool is_text = false;  // kText, or a kAuto column that met a non-number
    std::vector<double> num;
    std::vector<std::string> text;  // kText values
    // kAuto columns keep their raw values too, in case a later value makes them text.
    std::string arena;
    std::vector<std::size_t> ends;  // end of each value in arena
  };

  [[noreturn]] void fail(const std::string& column, const std::string& detail) const {
    throw DataError(name_, line_, column, detail);
  }
  std::string column_name(std::size_t j) const {
    return j < cols_.size() ? cols_[j].name : std::string();
  }
  std::string field_of(std::size_t j) const {
    if (j >= cols_.size()) return std::string();
    return " (field " + std::to_string(j + 1) + " of " + std::to_string(cols_.size()) + ")";
  }

  const char* scan_field(const char* p, const char* le, Field& f, std::size_t j) const;
  void check_text(const Field& f, std::size_t j) const;
  void comment(const char* p, const char* le);
  struct HeaderScan {
    bool all_numbers = true;   // every header field parses as a number
    bool some_number = false;  // some header field does
  };
  void header(const char* p, const char* le);
  HeaderScan header_names(const char* p, const char* le);
  void check_required(const std::string& r, std::string_view header_line, bool some_number) const;
  void classify_columns(const std::vector<std::string>& needed);
  void row(const char* p, const char* le);
  void reserve_columns(std::size_t first_row_bytes);
  void row_fields(const char* p, const char* le);
  void check_row_order();
  void store(std::size_t j, const Field& f);
  void store_number(Column& c, std::size_t j, const Field& f) const;
  void store_run_id(Column& c, std::size_t j, const Field& f);
  void store_text(Column& c, std::size_t j, const Field& f) const;
  void store_auto(Column& c, std::size_t j, const Field& f) const;

  const std::string& name_;
  const RigLogReadOptions& options_;
  std::size_t size_hint_ = 0;
  std::size_t bytes_seen_ = 0;
  std::size_t line_ = 0;
  bool have_header_ = false;
  std::vector<std::pair<std::string, std::string>> metadata_;
  std::vector<Column> cols_;
  std::size_t time_col_ = 0;
  std::size_t run_col_ = std::string_view::npos;
  std::size_t rows_ = 0;
  bool reserved_ = false;
  // State of the previous row, for the per-run checks.
  std::int64_t run_id_ = 0;
  std::int64_t prev_run_id_ = 0;
  double prev_time_s_ = 0.0;
  std::size_t prev_line_ = 0;
  std::unordered_set<std::int64_t> runs_seen_;
};

/// Reads one field starting at `p`; returns the position of the ',' after it or `le`.
const char* Parser::scan_field(const char* p, const char* le, Field& f, std::size_t j) const {
  while (p < le && is_space(*p)) ++p;
  if (p < le && *p == '"') {
    const char* open = p++;
    f.quoted = true;
    f.escaped = false;
    f.b = p;
    for (;;) {
      const auto* q =
          static_cast<const char*>(std::memchr(p, '"', static_cast<std::size_t>(le - p)));
      if (q == nullptr)
        fail(column_name(j),
             "a quoted field is not closed on this line, found " +
                 shown(std::string_view(open, static_cast<std::size_t>(le - open))) +
                 "; expected a closing '\"' (line breaks inside quotes are not supported)" +
                 field_of(j));
      if (q + 1 < le && q[1] == '"') {
        f.escaped = true;
        p = q + 2;
        continue;
      }
      f.e = q;
      p = q + 1;
      break;
    }
    while (p < le && is_space(*p)) ++p;
    if (p < le && *p != ',')
      fail(column_name(j), "unexpected text after a closing quote, found " +
                               shown(std::string_view(p, static_cast<std::size_t>(le - p))) +
                               "; expected ',' or the end of the line" + field_of(j));
    return p;
  }
  f.quoted = false;
  f.escaped = false;
  f.b = p;
  // p <= le here; the explicit bound also keeps GCC's -Wstringop-overread quiet under -O2 with
  // -fsanitize=thread, where it cannot prove it.
  const std::size_t rest = p < le ? static_cast<std::size_t>(le - p) : 0;
  const auto* q = static_cast<const char*>(std::memchr(p, ',', rest));
  if (q == nullptr) q = le;
  const char* e = q;
  while (e > p && is_space(e[-1])) --e;
  f.e = e;
  return q;
}

void Parser::check_text(const Field& f, std::size_t j) const {
  const std::size_t bad = invalid_utf8_at(f.view());
  if (bad != std::string_view::npos)
    fail(column_name(j), "invalid UTF-8 (or a NUL or carriage-return byte) at byte " +
                             std::to_string(bad + 1) + " of " + shown(f.view()) +
                             "; expected UTF-8 text" + field_of(j));
}

void Parser::comment(const char* p, const char* le) {
  // `# key=value` is metadata when the key is one word; any other `#` line is a comment.
  const std::string_view body = trim(std::string_view(p, static_cast<std::size_t>(le - p)));
  const std::size_t eq = body.find('=');
  if (eq == std::string_view::npos) return;
  const std::string_view key = trim(body.substr(0, eq));
  if (key.empty() || std::any_of(key.begin(), key.end(), is_space)) return;
  const std::string_view value = trim(body.substr(eq + 1));
  for (const std::string_view s : {key, value}) {
    const std::size_t bad = invalid_utf8_at(s);
    if (bad != std::string_view::npos)
      fail("", "invalid UTF-8 (or a NUL or carriage-return byte) in the metadata line at " +
                   shown(s.substr(bad)) + "; expected UTF-8 text");
  }
  metadata_.emplace_back(std::string(key), std::string(value));
}

void Parser::header(const char* p, const char* le) {
  const std::string_view header_line(p, static_cast<std::size_t>(le - p));
  const HeaderScan scan = header_names(p, le);
  if (scan.all_numbers)
    fail("", "missing header: the first line that is not a comment holds only numbers, found " +
                 shown(header_line) +
                 "; expected a header line naming the columns, e.g. "
                 "'time_s,pressure_kpa,fiber'");
  std::vector<std::string> needed = {col::kTime};
  needed.insert(needed.end(), options_.required.begin(), options_.required.end());
  for (const auto& r : needed) check_required(r, header_line, scan.some_number);
  classify_columns(needed);
}

/// The header's column names into cols_, each checked (non-empty, UTF-8, not repeated).
Parser::HeaderScan Parser::header_names(const char* p, const char* le) {
  HeaderScan scan;
  std::unordered_map<std::string, std::size_t> seen;  // name -> field index
  for (std::size_t j = 0;; ++j) {
    Field f;
    p = scan_field(p, le, f, cols_.size());
    Column c;
    c.name = unescape(f);
    const std::string where = " (field " + std::to_string(j + 1) + " of the header)";
    if (c.name.empty())
      fail("", "empty column name" + where + "; expected a name such as 'time_s'");
    const std::size_t bad = invalid_utf8_at(c.name);
    if (bad != std::string_view::npos)
      fail("", "invalid UTF-8 (or a NUL or carriage-return byte) in the column name " +
                   shown(c.name) + where);
    const auto [it, added] = seen.emplace(c.name, j);
    if (!added)
      fail(c.name, "duplicate column: field " + std::to_string(j + 1) +
                       " of the header repeats field " + std::to_string(it->second + 1) +
                       "; expected each column name once");
    double v;
    const bool number = !f.quoted && parse_double(f.b, f.e, v) != ParseResult::kNotANumber;
    scan.all_numbers = scan.all_numbers && number;
    scan.some_number = scan.some_number || number;
    cols_.push_back(std::move(c));
    if (p == le) break;
    ++p;
  }
  return scan;
}

/// Fails unless the header has the column `r`, listing every column found, each name whole,
/// so the list is complete.
void Parser::check_required(const std::string& r, std::string_view header_line,
                            bool some_number) const {
  if (std::any_of(cols_.begin(), cols_.end(), [&](const Column& c) { return c.name == r; })) return;
  std::string found;
  std::vector<std::string> names;
  for (const auto& c : cols_) {
    found += (found.empty() ? "" : ", ") + shown(c.name, kShowNameMax);
    names.push_back(c.name);
  }
  // A near name in the file ("fibre") is most likely the one meant; a line split by another
  // separator has one long name, which the separator hint explains instead.
  const std::string hint = csv_separator_hint(header_line);
  const std::string near = hint.empty() ? nearest_name(r, names) : std::string();
  fail(r, "required column is missing from the header, found the column" +
              std::string(cols_.size() == 1 ? " " : "s ") + found + "; expected a column named '" +
              r + "'" + (near.empty() ? "" : " (found '" + near + "': did you mean '" + r + "'?)") +
              hint +
              (some_number ? " (a name that is a number: is the header line missing?)" : ""));
}

/// What each column holds: required or standard numbers, the run id, pattern labels or auto.
void Parser::classify_columns(const std::vector<std::string>& needed) {
  for (std::size_t j = 0; j < cols_.size(); ++j) {
    Column& c = cols_[j];
    c.required = std::find(needed.begin(), needed.end(), c.name) != needed.end();
    if (c.name == col::kRun) {
      c.kind = Kind::kRunId;
      run_col_ = j;
    } else if (c.name == col::kPattern) {
      c.kind = Kind::kText;
      c.is_text = true;
    } else if (is_standard_numeric(c.name) || c.required) {
      c.kind = Kind::kNumber;
    }
    if (c.name == col::kTime) time_col_ = j;
  }
}

void Parser::store(std::size_t j, const Field& f) {
  Column& c = cols_[j];
  switch (c.kind) {
    case Kind::kNumber:
      return store_number(c, j, f);
    case Kind::kRunId:
      return store_run_id(c, j, f);
    case Kind::kText:
      return store_text(c, j, f);
    case Kind::kAuto:
      return store_auto(c, j, f);
  }
}

void Parser::store_number(Column& c, std::size_t j, const Field& f) const {
  double v = kNotMeasured;
  if (f.b == f.e) {
    if (c.required)
      fail(c.name,
           "expected a finite number (the column is required), found an empty field" + field_of(j));
    c.num.push_back(v);
    return;
  }
  const ParseResult r = parse_double(f.b, f.e, v);
  if (r == ParseResult::kNotANumber)
    fail(c.name, "expected a number, found " + shown(f.view()) + field_of(j) +
                     csv_separator_hint(f.view()));
  if (r == ParseResult::kOutOfRange)
    fail(c.name, "number out of the range of a double, found " + shown(f.view()) + field_of(j));
  if (!std::isfinite(v)) {
    if (c.required)
      fail(c.name, "expected a finite number (the column is required), found " + shown(f.view()) +
                       field_of(j));
    // An optional column may say "nan" for not measured, but never infinity.
    if (std::isinf(v))
      fail(c.name, "expected a finite number or an empty field (not measured), found " +
                       shown(f.view()) + field_of(j));
  }
  c.num.push_back(v);
}

void Parser::store_run_id(Column& c, std::size_t j, const Field& f) {
  std::int64_t id = 0;
  if (!parse_int64(f.b, f.e, id) || id > kMaxRunId || id < -kMaxRunId)
    fail(c.name, "expected an integer run id (at most 2^53 in magnitude), found " +
                     (f.b == f.e ? std::string("an empty field") : shown(f.view())) + field_of(j));
  run_id_ = id;
  c.num.push_back(static_cast<double>(id));
}

void Parser::store_text(Column& c, std::size_t j, const Field& f) const {
  if (c.required && f.b == f.e)
    fail(c.name, "expected a label (the column is required), found an empty field" + field_of(j));
  check_text(f, j);
  c.text.push_back(unescape(f));
}

/// An unknown column: numeric while every value parses, then text.
void Parser::store_auto(Column& c, std::size_t j, const Field& f) const {
  append_unescaped(c.arena, f);
  c.ends.push_back(c.arena.size());
  if (c.is_text) {
    check_text(f, j);
    return;
  }
  if (f.b == f.e) {
    c.num.push_back(kNotMeasured);
    return;
  }
  double v;
  if (!f.quoted && parse_double(f.b, f.e, v) == ParseResult::kOk) {
    c.num.push_back(v);
    return;
  }
  // The first value that is not a number makes the column text (earlier values were
  // numbers, hence ASCII, and are kept as their original text).
  c.is_text = true;
  c.num = std::vector<double>();
  check_text(f, j);
}

void Parser::row(const char* p, const char* le) {
  if (*p == '#')
    fail(column_name(0), "a '#' line after the header, found " +
                             shown(std::string_view(p, static_cast<std::size_t>(le - p))) +
                             "; comments and metadata belong before the header line");
  if (!reserved_) reserve_columns(static_cast<std::size_t>(le - p));
  row_fields(p, le);
  ++rows_;
  check_row_order();
}

/// Sizes the columns once from the first row's length; they still grow if rows get shorter.
/// The cap keeps the reservation within 4x the file size whatever the first row looks like.
void Parser::reserve_columns(std::size_t first_row_bytes) {
  reserved_ = true;
  const std::size_t rest = size_hint_ > bytes_seen_ ? size_hint_ - bytes_seen_ : 0;
  const std::size_t rows = std::min(rest / (first_row_bytes + 1), rest / (2 * cols_.size())) + 16;
  for (auto& c : cols_) {
    if (c.kind == Kind::kText) c.text.reserve(rows);
    if (c.kind == Kind::kAuto) c.ends.reserve(rows);
    if (c.kind != Kind::kText) c.num.reserve(rows);
  }
}

/// Stores the row's fields, one per header column, failing on too few or too many.
void Parser::row_fields(const char* p, const char* le) {
  const std::size_t n = cols_.size();
  const std::string_view whole(p, static_cast<std::size_t>(le - p));
  for (std::size_t j = 0; j < n; ++j) {
    Field f;
    p = scan_field(p, le, f, j);
    store(j, f);
    if (j + 1 < n) {
      if (p == le)
        fail(cols_[j + 1].name,
             "expected " + std::to_string(n) + " fields (one per header column), found " +
                 std::to_string(j + 1) + "; no value for this column" + csv_separator_hint(whole));
      ++p;
    } else if (p != le) {
      std::size_t count = n;
      for (const char* q = p; q < le; ++count) {
        Field extra;
        q = scan_field(q + 1, le, extra, n);
      }
      fail(cols_[j].name,
           "expected " + std::to_string(n) + " fields (one per header column), found " +
               std::to_string(count) + ": " +
               shown(std::string_view(p + 1, static_cast<std::size_t>(le - p - 1))) +
               " follows the last column (quote text that contains commas; decimals use '.')" +
               csv_separator_hint(whole));
    }
  }
}

/// Time increases strictly within a run; the rows of a run are contiguous.
void Parser::check_row_order() {
  const double t = cols_[time_col_].num.back();
  if (rows_ > 1 && run_id_ == prev_run_id_) {
    if (!(t > prev_time_s_))
      fail(col::kTime, "time must increase strictly within a run, found " + format_number(t) +
                           " after " + format_number(prev_time_s_) + " on line " +
                           std::to_string(prev_line_) +
                           (run_col_ == std::string_view::npos
                                ? std::string(" (no 'run' column: the file is one run)")
                                : " (run " + std::to_string(run_id_) + ")"));
  } else if (!runs_seen_.insert(run_id_).second) {
    fail(col::kRun, "run " + std::to_string(run_id_) +
                        " appears again after other runs; expected the rows of a run to be "
                        "contiguous (give each run its own id)");
  }
  prev_time_s_ = t;
  prev_run_id_ = run_id_;
  prev_line_ = line_;
}

void Parser::line(const char* p, const char* le) {
  ++line_;
  bytes_seen_ += static_cast<std::size_t>(le - p) + 1;
  if (le > p && le[-1] == '\r') --le;
  const auto length = static_cast<std::size_t>(le - p);
  if (length > options_.max_line_bytes) {
    --line_;
    line_too_long(p, length);
  }
  const char* q = p;
  while (q < le && is_space(*q)) ++q;
  if (q == le) return;  // blank lines are skipped everywhere
  if (have_header_) {
    row(p, le);
  } else if (*p == '#') {
    comment(p + 1, le);
  } else {
    header(p, le);
    have_header_ = true;
  }
}

Dataset Parser::finish() {
  if (line_ == 0) {
    line_ = 1;
    fail("",
         "the file is empty; expected a header line naming the columns, e.g. "
         "'time_s,pressure_kpa,fiber'");
  }
  if (!have_header_)
    fail("",
         "missing header: the file has only comments and blank lines; expected a header "
         "line naming the columns, e.g. 'time_s,pressure_kpa,fiber'");
  Dataset data;
  data.metadata = std::move(metadata_);
  for (auto& c : cols_) {
    if (!c.is_text) {
      data.set_numeric(c.name, std::move(c.num));
    } else if (c.kind == Kind::kText) {
      data.set_text(c.name, std::move(c.text));
    } else {
      std::vector<std::string> values;
      values.reserve(c.ends.size());
      std::size_t begin = 0;
      for (const std::size_t end : c.ends) {
        values.emplace_back(c.arena, begin, end - begin);
        begin = end;
      }
      c.arena = std::string();
      data.set_text(c.name, std::move(values));
    }
  }
  return data;
}

/// Strips a UTF-8 byte-order mark at the start of a file.
std::string_view without_bom(std::string_view s) noexcept {
  if (s.size() >= 3 && std::memcmp(s.data(), "\xEF\xBB\xBF", 3) == 0) s.remove_prefix(3);
  return s;
}

}  // namespace

void RigLogReadOptions::validate() const {
  for (std::size_t i = 0; i < required.size(); ++i) {
    const std::string field = "RigLogReadOptions.required[" + std::to_string(i) + "]";
    if (required[i].empty()) throw ConfigError(field, "empty column name; expected a name");
    for (std::size_t k = 0; k < i; ++k)
      if (required[k] == required[i])
        throw ConfigError(field, "'" + required[i] + "' is listed twice; expected each once");
  }
  if (max_line_bytes == 0)
    throw ConfigError("RigLogReadOptions.max_line_bytes", "is 0; expected at least 1 byte");
}

Dataset parse_rig_log(const std::string& text, const std::string& name,
                      const RigLogReadOptions& options) {
  options.validate();
  const std::string_view all = without_bom(text);
  Parser parser(name, options, all.size());
  const char* p = all.data();
  const char* const end = p + all.size();
  while (p < end) {
    const auto* nl =
        static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    const char* le = nl != nullptr ? nl : end;
    parser.line(p, le);
    p = le + 1;
  }
  return parser.finish();
}

namespace {

[[noreturn]] void fail_reading(const std::string& path, const std::string& what, int err) {
  throw DataError(path, 0, "", what + ": " + std::strerror(err));
}

/// Owns an open file descriptor.
struct FileDescriptor {
  int fd = -1;
  FileDescriptor() = default;
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

/// Reads the file in blocks and feeds complete lines to the parser as they come: the file is
/// never held whole, and the block stays in cache while it is parsed.
void feed_blocks(const std::string& path, int fd, std::size_t max_line_bytes, Parser& parser) {
  const std::size_t max_block = max_line_bytes + 2;  // a longest line with its CRLF
  std::size_t cap = std::min<std::size_t>(std::size_t{1} << 20, max_block);
  std::unique_ptr<char[]> buf(new char[cap]);
  std::size_t have = 0;
  bool first = true;
  for (bool eof = false; !eof;) {
    while (have < cap) {
      const ssize_t n = ::read(fd, buf.get() + have, cap - have);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail_reading(path, "cannot read the rig log", errno);
      if (n == 0) {
        eof = true;
        break;
      }
      have += static_cast<std::size_t>(n);
      if (have >= 3 || !first) break;  // parse what is there, but see a whole BOM first
    }
    const char* p = buf.get();
    const char* const end = p + have;
    if (first) {
      p = without_bom(std::string_view(p, have)).data();
      first = false;
    }
    for (;;) {
      const auto* nl =
          static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
      if (nl == nullptr) break;
      parser.line(p, nl);
      p = nl + 1;
    }
    const auto rest = static_cast<std::size_t>(end - p);
    if (eof) {
      if (rest > 0) parser.line(p, end);
      break;
    }
    std::memmove(buf.get(), p, rest);
    have = rest;
    if (have == cap) {  // one line fills the block
      if (cap >= max_block) parser.line_too_long(buf.get(), have);
      cap = std::min(cap * 2, max_block);
      std::unique_ptr<char[]> bigger(new char[cap]);
      std::memcpy(bigger.get(), buf.get(), have);
      buf = std::move(bigger);
    }
  }
}

}  // namespace

Dataset read_rig_log(const std::string& path, const RigLogReadOptions& options) {
  options.validate();
  FileDescriptor file;
  file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (file.fd < 0) fail_reading(path, "cannot open the rig log for reading", errno);
  struct stat st {};
  if (::fstat(file.fd, &st) != 0) fail_reading(path, "cannot read the rig log", errno);
  if (S_ISDIR(st.st_mode)) fail_reading(path, "cannot read the rig log", EISDIR);
  Parser parser(path, options, S_ISREG(st.st_mode) ? static_cast<std::size_t>(st.st_size) : 0);
  feed_blocks(path, file.fd, options.max_line_bytes, parser);
  return parser.finish();
}

namespace {

bool needs_quotes(std::string_view s) noexcept {
  if (s.empty()) return false;
  if (is_space(s.front()) || is_space(s.back()) || s.front() == '#') return true;
  // A name that starts with a byte-order mark: unquoted at the start of the file, the reader
  // would take it for the file's BOM and drop it (found by the rig_log fuzzer).
  if (s.size() >= 3 && s.compare(0, 3, "\xEF\xBB\xBF") == 0) return true;
  return s.find_first_of(",\"") != std::string_view::npos;
}

void append_quoted(std::string& out, std::string_view s) {
  out += '"';
  for (const char c : s) {
    out += c;
    if (c == '"') out += '"';
  }
  out += '"';
}

/// Everything format_rig_log() checks before it writes: what is written reads back (with only
/// `time_s` required) to the same dataset.
class WriteCheck {
 public:
  WriteCheck(const Dataset& data, const std::string& path) : data_(data), path_(path) {}

  void metadata() const {
    for (const auto& [k, v] : data_.metadata) {
      if (k.empty() || k.find_first_of("= \t\r\n") != std::string::npos ||
          invalid_utf8_at(k) != std::string::npos)
        refuse("", "metadata key " + shown(k) + " must be one word without '='");
      if (v.find('\n') != std::string::npos || trim(v).size() != v.size() ||
          invalid_utf8_at(v) != std::string::npos)
        refuse("", "metadata value " + shown(v) + " of key '" + k +
                       "' has a line break, leading/trailing blanks or is not UTF-8");
    }
  }

  void column_names(const std::vector<std::string>& names) const {
    if (!data_.has_numeric(col::kTime)) refuse(col::kTime, "the numeric column is missing");
    for (const auto& n : names) {
      if (n.empty() || n.find('\n') != std::string::npos || invalid_utf8_at(n) != std::string::npos)
        refuse(n, "column name " + shown(n) + " must be non-empty UTF-8 without line breaks");
      if (data_.has_text(n) && (is_standard_numeric(n) || n == col::kRun))
        refuse(n, "the column is text; the rig-log format holds numbers in it");
      if (data_.has_numeric(n) && n == col::kPattern)
        refuse(n, "the column is numeric; the rig-log format holds text labels in it");
    }
  }

  void values(const std::string& n) const {
    const std::size_t rows = data_.rows();
    if (data_.has_text(n)) {
      const auto& t = data_.text(n);
      for (std::size_t i = 0; i < rows; ++i)
        if (t[i].find('\n') != std::string::npos || invalid_utf8_at(t[i]) != std::string::npos)
          refuse(n, "row " + std::to_string(i) + ": text " + shown(t[i]) +
                        " has a line break or is not UTF-8");
      return;
    }
    if (!is_standard_numeric(n) && n != col::kRun) return;
    const auto& v = data_.numeric(n);
    for (std::size_t i = 0; i < rows; ++i) {
      if (std::isinf(v[i]) || (n == col::kTime && std::isnan(v[i])))
        refuse(n,
               "row " + std::to_string(i) + ": " + format_number(v[i]) + " is not a finite number");
      if (n == col::kRun && !(std::trunc(v[i]) == v[i] && std::fabs(v[i]) <= kMaxRunId))
        refuse(n, "row " + std::to_string(i) + ": run id " + format_number(v[i]) +
                      " is not an integer of at most 2^53 in magnitude");
    }
  }

  void runs() const {
    const auto& time_s = data_.numeric(col::kTime);
    std::unordered_set<std::int64_t> seen;
    for (const auto& r : data_.runs()) {
      if (!seen.insert(r.run).second)
        refuse(col::kRun, "run " + std::to_string(r.run) + " is split (rows " +
                              std::to_string(r.begin) +
                              "...); the rows of a run must be contiguous");
      for (std::size_t i = r.begin + 1; i < r.end; ++i)
        if (!(time_s[i] > time_s[i - 1]))
          refuse(col::kTime, "row " + std::to_string(i) + ": time " + format_number(time_s[i]) +
                                 " does not increase after " + format_number(time_s[i - 1]) +
                                 " within run " + std::to_string(r.run));
    }
  }

 private:
  [[noreturn]] void refuse(const std::string& column, const std::string& detail) const {
    throw DataError(path_, 0, column, "cannot write: " + detail);
  }

  const Dataset& data_;
  const std::string& path_;
};

}  // namespace

std::string format_rig_log(const Dataset& data, const std::string& name) {
  const auto names = data.column_names();
  const WriteCheck check(data, name);
  check.metadata();
  check.column_names(names);
  for (const auto& n : names) check.values(n);
  check.runs();

  std::vector<RigLogColumn> columns;
  std::vector<const std::vector<double>*> num(names.size(), nullptr);
  std::vector<const std::vector<std::string>*> txt(names.size(), nullptr);
  for (std::size_t j = 0; j < names.size(); ++j) {
    columns.push_back({names[j], data.has_text(names[j])});
    if (columns.back().text)
      txt[j] = &data.text(names[j]);
    else
      num[j] = &data.numeric(names[j]);
  }
  const RigLogFormatter format(std::move(columns));
  const std::size_t rows = data.rows();
  std::string out;
  out.reserve(rows * names.size() * 12 + 256);
  format.append_header(out, data.metadata);
  for (std::size_t i = 0; i < rows; ++i) {
    for (std::size_t j = 0; j < names.size(); ++j) {
      if (txt[j])
        format.append_text(out, j, (*txt[j])[i]);
      else
        format.append_number(out, j, (*num[j])[i]);
    }
    RigLogFormatter::end_row(out);
  }
  return out;
}

RigLogFormatter::RigLogFormatter(std::vector<RigLogColumn> columns) : columns_(std::move(columns)) {
  for (const RigLogColumn& c : columns_) {
    // Quoted values keep an unknown text column text on reading, even "007" or "".
    always_quote_.push_back(c.text && c.name != col::kPattern);
    integer_.push_back(!c.text && c.name == col::kRun);
  }
}

void RigLogFormatter::append_header(
    std::string& out, const std::vector<std::pair<std::string, std::string>>& metadata) const {
  for (const auto& [k, v] : metadata) out += "# " + k + "=" + v + "\n";
  for (std::size_t j = 0; j < columns_.size(); ++j) {
    if (j) out += ',';
    if (needs_quotes(columns_[j].name))
      append_quoted(out, columns_[j].name);
    else
      out += columns_[j].name;
  }
  out += '\n';
}

void RigLogFormatter::append_number(std::string& out, std::size_t column, double v) const {
  if (column) out += ',';
  if (std::isnan(v)) return;  // empty field = not measured
  char buf[32];
  const auto r = integer_[column]
                     ? std::to_chars(buf, buf + sizeof buf, static_cast<std::int64_t>(v))
                     : std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void RigLogFormatter::append_text(std::string& out, std::size_t column, std::string_view v) const {
  if (column) out += ',';
  if (always_quote_[column] || needs_quotes(v))
    append_quoted(out, v);
  else
    out += v;
}

void write_rig_log(const std::string& path, const Dataset& data) {
  write_output(path, format_rig_log(data, path));
}

}  // namespace pamctl
