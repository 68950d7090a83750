#pragma once
/// @file
/// The timing convention of a rig log's `command_kpa` (docs/rig-log.md, "Command timing"): a
/// row's command is the one **in force during the interval that ends at the row** (from the
/// previous row's time to this row's), i.e. the command under which the row's pressure and
/// length were reached, as `Plant::step()` returns it in `Sample::command_kpa`. Every log the
/// pamctl tool writes says so in its metadata (`# command_timing=ending`); `pamctl identify`
/// and `pamctl train` bring a log to the convention before using its commands.
///
/// Logs written before the key existed are still read correctly: those of `pamctl track`,
/// `pamctl node control` and `ClosedLoop.log()` held the command applied during the
/// *following* interval (decided from the row's sample), and are recognised by their
/// metadata (a `command` provenance of `pamctl track` / `pamctl node control`, or the
/// `controller` key). Any other log without the key is taken to follow the convention; a log
/// of another tool that does not is brought to it with an explicit shift (`--command-shift`).

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/dataset.hpp>

namespace pamctl {

/// The metadata key that states a rig log's command timing.
inline constexpr const char* kCommandTimingKey = "command_timing";
/// Its value for the convention: the command in force during the interval ending at the row.
inline constexpr const char* kCommandTimingEnding = "ending";
/// Its value for the other one (accepted on reading, never written by pamctl): the command
/// applied during the interval that starts at the row.
inline constexpr const char* kCommandTimingFollowing = "following";

/// How a log's commands relate to the convention.
struct CommandTiming {
  /// Rows by which the log's `command_kpa` must be delayed to hold the convention: row i takes
  /// the command of row i - shift_rows (0: already in it; 1: a log of the following interval).
  int shift_rows = 0;
  /// How that was decided, for messages ("command_timing=ending", "a pamctl track log written
  /// before command_timing", ...).
  std::string reason;
  /// True when nothing in the metadata says (no command_timing, no known writer): the log is
  /// taken to follow the convention, and only its data can tell otherwise.
  bool assumed = false;
};

/// The timing of `data`'s commands, from its metadata (see the file comment). Throws DataError
/// naming `file` and the key for a `command_timing` value other than "ending" or "following",
/// or for the key given twice with different values.
CommandTiming command_timing(const Dataset& data, const std::string& file);

/// Moves `command_kpa` by `rows` rows within each run: row i takes the value of row i - rows;
/// the rows that have no such row in their run get no command (NaN). Nothing without a
/// `command_kpa` column, or with rows == 0.
void shift_commands(Dataset& data, int rows);

/// Sets `command_timing=ending` in `metadata` (replacing any earlier value), where the
/// provenance keys come: after the writer's own keys.
void mark_command_timing(std::vector<std::pair<std::string, std::string>>& metadata);

/// Brings `data`'s commands to the convention: shifts them by command_timing(data, file)
/// .shift_rows + `extra_rows` (an explicit shift for a log whose metadata cannot say), removes
/// the rows the shift left without a command (the first |shift| rows of each run, or the last
/// for a negative shift; a run that short goes), and marks the metadata. Returns the timing
/// applied (its shift_rows the total). Without a command_kpa column only the mark is set.
CommandTiming align_commands(Dataset& data, const std::string& file, int extra_rows = 0);

/// The row of the data before align_commands() (with the total `shift_rows` it returned) that
/// became row `row` of `aligned`: for messages that name the file's rows. (Runs removed whole
/// are not counted.)
std::size_t row_before_alignment(const Dataset& aligned, std::size_t row, int shift_rows);

}  // namespace pamctl
