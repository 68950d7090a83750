#pragma once
/// @file
/// Reading and writing the rig-log CSV format (a stable contract: docs/rig-log.md).
///
/// None of these calls is real-time safe: they allocate, do file I/O and throw.

#include <cstddef>
#include <string>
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

/// Writes format_rig_log(data, path) through write_output() (pamctl/file_io.hpp: a file is
/// replaced atomically, a symlink followed, a device or FIFO written in place, `-` is standard
/// output): a DataError is thrown before the disk is touched, and an IoError leaves any
/// existing file untouched and no partial or temporary file behind.
void write_rig_log(const std::string& path, const Dataset& data);

}  // namespace pamctl
