#pragma once
/// @file
/// Logs of TickRecords as rig logs (docs/rig-log.md): the one writer of `pamctl track`'s log
/// (ClosedLoop::log_dataset()) and of the control node's log (`pamctl node control --log`).
/// Both write through the rig-log formatter (RigLogFormatter, the one of format_rig_log()),
/// so numbers read back bit-exactly and every log reads back with read_rig_log(). A log
/// chooses its columns from TickColumn; a non-finite number (a faulty sensor's inf) is logged
/// as not measured (an empty field): the format has no infinities, and the tick's status says
/// what happened. The `command_kpa` column is TickRecord::applied_kpa, the command in force
/// up to the row, and every tick log says so in its metadata (`command_timing=ending`,
/// <pamctl/command_timing.hpp>): the rig-log convention that identify and train read.
///
/// None of these calls is real-time safe: a real-time loop copies its TickRecords into memory
/// sized up front and formats them elsewhere (the control node does so in a writer thread).

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/loop/control_step.hpp>
#include <pamctl/rig_log.hpp>

namespace pamctl {

/// A column of a tick log: a field of TickRecord.
enum class TickColumn {
  kTime,       ///< time_s
  kSeq,        ///< seq
  kReference,  ///< reference_mm
  kLength,     ///< length_mm
  kLengthEst,  ///< length_est_mm
  kCommand,    ///< command_kpa: TickRecord::applied_kpa (in force up to the row)
  kPressure,   ///< pressure_kpa
  kFiber,      ///< fiber
  kLoad,       ///< load_n
  kSolveMs,    ///< solve_ms
  kStatus,     ///< status (text)
  /// commanded: 1 when the tick decided a command (finite TickRecord::command_kpa, in force
  /// from the row on), else 0
  kCommanded,
  kEstimateStatus,  ///< estimate_status (text)
  kRun,             ///< run: TickRecord::run, the run of the rig the sample belongs to
};

/// The column's name in a rig log ("time_s", "seq", ...).
const char* column_name(TickColumn c) noexcept;

/// The columns of ClosedLoop::log_dataset() and so of `pamctl track`'s log: time_s,
/// reference_mm, length_mm, length_est_mm, command_kpa, pressure_kpa, fiber, load_n, solve_ms,
/// status, estimate_status.
const std::vector<TickColumn>& closed_loop_log_columns();

/// `records` as a dataset with `columns` (numeric columns, status columns as text) and the
/// metadata command_timing=ending.
Dataset tick_log_dataset(const std::vector<TickRecord>& records,
                         const std::vector<TickColumn>& columns);

/// Writes TickRecords as rig-log rows with a fixed list of columns.
class TickLogWriter {
 public:
  explicit TickLogWriter(std::vector<TickColumn> columns);
  /// Appends the metadata lines (command_timing=ending first, then `metadata` without any
  /// command_timing of its own) and the header line.
  void append_header(std::string& out,
                     const std::vector<std::pair<std::string, std::string>>& metadata) const;
  /// Appends one row (allocates only when `out` has to grow).
  void append_row(std::string& out, const TickRecord& r) const;

 private:
  std::vector<TickColumn> columns_;
  RigLogFormatter format_;
};

}  // namespace pamctl
