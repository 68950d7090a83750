#pragma once
/// @file
/// Reading and writing the rig-log CSV format (a stable contract: docs/rig-log.md).
///
/// None of these calls is real-time safe: they allocate, do file I/O and throw.

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/file_io.hpp>  // write_output(), used by write_rig_log()

namespace pamctl {

/// What read_rig_log() requires of a file.
struct RigLogReadOptions {
  /// Columns that must be present and finite in every row (besides `time_s`, always required).
  /// The default is the paper's sensor set; a command that also needs the ground truth adds
  /// `length_mm`, one that uses other sensors names them instead. A required `pattern` column
  /// must be non-empty in every row; every other required column is numeric.
  std::vector<std::string> required = {"pressure_kpa", "fiber"};
  /// Longest accepted line in bytes (line ending excluded). Longer lines are refused with a
  /// DataError: a rig log has short lines, so a huge one means the file is something else.
  std::size_t max_line_bytes = std::size_t{1} << 20;

  /// Options that require `time_s` plus exactly `columns`, e.g.
  /// `RigLogReadOptions::requiring({"fiber", "length_mm"})`; `requiring({})` requires only
  /// `time_s`. This is the natural way for a command to require only what it uses.
  static RigLogReadOptions requiring(std::vector<std::string> columns) {
    RigLogReadOptions o;
    o.required = std::move(columns);
    return o;
  }

  /// Throws ConfigError naming the field if a required name is empty or listed twice, or if
  /// max_line_bytes is 0.
  void validate() const;
};

/// Reads a rig log (the whole file is read into memory, then parsed by parse_rig_log()).
/// Throws DataError naming file, line, column and the offending text for a missing header or
/// required column, a duplicate column, an unparsable or non-finite required value, a wrong
/// number of fields, a non-integer `run`, an empty file, an over-long line, invalid UTF-8 in
/// text, or `time_s` not strictly increasing within a run. Accepts CRLF line endings, a UTF-8
/// byte-order mark and RFC-4180 quoted fields (without line breaks inside quotes). A file that
/// cannot be opened or read is a DataError with line 0.
[[nodiscard]] Dataset read_rig_log(const std::string& path, const RigLogReadOptions& options = {});

/// Parses rig-log text already in memory; `name` is used in error messages in place of a path.
/// Same rules and errors as read_rig_log(). Reads 1 million rows in well under a second (one
/// pass, no per-field allocation for numeric columns; tests/bench/core).
[[nodiscard]] Dataset parse_rig_log(const std::string& text, const std::string& name,
                                    const RigLogReadOptions& options = {});

/// Formats a dataset as rig-log text (metadata as `# key=value` lines, then header and rows).
/// Numbers are written in the shortest form that reads back bit-exactly; NaN is an empty field;
/// text (and column names) are quoted where needed so that they read back unchanged and as
/// text. What is formatted parses back, with only `time_s` required, to an equal dataset.
/// Throws DataError (file = `name`) for data the format cannot hold: an empty column name, a
/// metadata key that is not one word, a line break, carriage return, NUL or invalid UTF-8 in
/// text, a standard numeric column or `run` stored as text, no or a NaN `time_s`, `time_s` not
/// increasing within a run, an infinite standard value, a non-integer or split `run`.
std::string format_rig_log(const Dataset& data, const std::string& name = {});

/// A column of rig-log text written by RigLogFormatter.
struct RigLogColumn {
  std::string name;   ///< the column's name
  bool text = false;  ///< a text column (else numeric)
};

/// Rig-log text written a field at a time: the formatter of format_rig_log(), for logs whose
/// rows come while a program runs (the control node's log, through pamctl::TickLogWriter).
/// Fields are written exactly as format_rig_log() writes them: a number in the shortest form
/// that reads back bit-exactly (a `run` id as an integer), NaN as an empty field, text quoted
/// where needed (always in a text column other than `pattern`, so that it reads back as text).
/// Unlike format_rig_log() it checks nothing (the caller writes only what the format holds:
/// see format_rig_log(); the values of rows are not compared with each other). Appending
/// allocates only when `out` has to grow.
class RigLogFormatter {
 public:
  /// The columns of the text, in order.
  explicit RigLogFormatter(std::vector<RigLogColumn> columns);
  /// Appends the metadata as `# key=value` lines, then the header line.
  void append_header(std::string& out,
                     const std::vector<std::pair<std::string, std::string>>& metadata) const;
  /// Appends the value of numeric column `column` (a comma first unless it is column 0).
  void append_number(std::string& out, std::size_t column, double v) const;
  /// Appends the value of text column `column` (a comma first unless it is column 0).
  void append_text(std::string& out, std::size_t column, std::string_view v) const;
  /// Ends a row.
  static void end_row(std::string& out) { out += '\n'; }
  /// The columns, in order.
  const std::vector<RigLogColumn>& columns() const noexcept { return columns_; }

 private:
  std::vector<RigLogColumn> columns_;
  std::vector<bool> always_quote_;  // per column: text other than `pattern`
  std::vector<bool> integer_;       // per column: `run`, written as an integer
};

/// Writes format_rig_log(data, path) through write_output() (pamctl/file_io.hpp: a file is
/// replaced atomically, a symlink followed, a device or FIFO written in place, `-` is standard
/// output): a DataError is thrown before the disk is touched, and an IoError leaves any
/// existing file untouched and no partial or temporary file behind.
void write_rig_log(const std::string& path, const Dataset& data);

}  // namespace pamctl
