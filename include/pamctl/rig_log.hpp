#pragma once
/// @file
/// Reading and writing the rig-log CSV format (a stable contract: docs/rig-log.md).

#include <string>
#include <vector>

#include <pamctl/dataset.hpp>

namespace pamctl {

/// What read_rig_log() requires of a file.
struct RigLogReadOptions {
  /// Columns that must be present and finite in every row (besides `time_s`, always required).
  /// The default is the paper's sensor set; a command that also needs the ground truth adds
  /// `length_mm`, one that uses other sensors names them instead.
  std::vector<std::string> required = {"pressure_kpa", "fiber"};
};

/// Reads a rig log. Throws DataError naming file, line, column and the offending text for a
/// missing header or required column, a duplicate column, an unparsable or non-finite required
/// value, an empty file, or `time_s` not strictly increasing within a run. Accepts CRLF line
/// endings and a UTF-8 byte-order mark.
Dataset read_rig_log(const std::string& path, const RigLogReadOptions& options = {});

/// Parses rig-log text already in memory; `name` is used in error messages in place of a path.
Dataset parse_rig_log(const std::string& text, const std::string& name,
                      const RigLogReadOptions& options = {});

/// Writes a dataset as a rig log (metadata as `# key=value` lines, then header and rows).
/// Writes to a temporary file beside `path` and renames it into place, so a failure (IoError)
/// leaves any existing file untouched and no partial file behind.
void write_rig_log(const std::string& path, const Dataset& data);

/// Writes `contents` to `path` atomically (temporary file + rename). Throws IoError naming the
/// path and the system's reason. Shared by every writer of the project.
void write_file_atomically(const std::string& path, const std::string& contents);

}  // namespace pamctl
