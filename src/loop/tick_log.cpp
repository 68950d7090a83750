#include <pamctl/loop/tick_log.hpp>

#include <cmath>

#include <pamctl/command_timing.hpp>

namespace pamctl {
namespace {

bool is_text(TickColumn c) noexcept {
  return c == TickColumn::kStatus || c == TickColumn::kEstimateStatus;
}

// A numeric column's value, non-finite as not measured.
double number(const TickRecord& r, TickColumn c) noexcept {
  double v = kNotMeasured;
  switch (c) {
    case TickColumn::kTime:
      v = r.time_s;
      break;
    case TickColumn::kSeq:
      v = static_cast<double>(r.seq);
      break;
    case TickColumn::kReference:
      v = r.reference_mm;
      break;
    case TickColumn::kLength:
      v = r.length_mm;
      break;
    case TickColumn::kLengthEst:
      v = r.length_est_mm;
      break;
    case TickColumn::kCommand:
      v = r.applied_kpa;  // the rig-log convention: the command the row's sample was reached under
      break;
    case TickColumn::kPressure:
      v = r.pressure_kpa;
      break;
    case TickColumn::kFiber:
      v = r.fiber;
      break;
    case TickColumn::kLoad:
      v = r.load_n;
      break;
    case TickColumn::kSolveMs:
      v = r.solve_ms;
      break;
    case TickColumn::kCommanded:
      v = std::isfinite(r.command_kpa) ? 1.0 : 0.0;
      break;
    case TickColumn::kRun:
      v = static_cast<double>(r.run);
      break;
    case TickColumn::kStatus:
    case TickColumn::kEstimateStatus:
      break;
  }
  return std::isfinite(v) ? v : kNotMeasured;
}

const char* text(const TickRecord& r, TickColumn c) noexcept {
  return to_string(c == TickColumn::kStatus ? r.status : r.estimate_status);
}

std::vector<RigLogColumn> rig_log_columns(const std::vector<TickColumn>& columns) {
  std::vector<RigLogColumn> out;
  for (const TickColumn c : columns) out.push_back({column_name(c), is_text(c)});
  return out;
}

}  // namespace

const char* column_name(TickColumn c) noexcept {
  switch (c) {
    case TickColumn::kTime:
      return "time_s";
    case TickColumn::kSeq:
      return "seq";
    case TickColumn::kReference:
      return "reference_mm";
    case TickColumn::kLength:
      return "length_mm";
    case TickColumn::kLengthEst:
      return "length_est_mm";
    case TickColumn::kCommand:
      return "command_kpa";
    case TickColumn::kPressure:
      return "pressure_kpa";
    case TickColumn::kFiber:
      return "fiber";
    case TickColumn::kLoad:
      return "load_n";
    case TickColumn::kSolveMs:
      return "solve_ms";
    case TickColumn::kStatus:
      return "status";
    case TickColumn::kCommanded:
      return "commanded";
    case TickColumn::kEstimateStatus:
      return "estimate_status";
    case TickColumn::kRun:
      return "run";
  }
  return "";
}

const std::vector<TickColumn>& closed_loop_log_columns() {
  static const std::vector<TickColumn> columns = {
      TickColumn::kTime,      TickColumn::kReference,     TickColumn::kLength,
      TickColumn::kLengthEst, TickColumn::kCommand,       TickColumn::kPressure,
      TickColumn::kFiber,     TickColumn::kLoad,          TickColumn::kSolveMs,
      TickColumn::kStatus,    TickColumn::kEstimateStatus};
  return columns;
}

Dataset tick_log_dataset(const std::vector<TickRecord>& records,
                         const std::vector<TickColumn>& columns) {
  Dataset d;
  mark_command_timing(d.metadata);
  for (const TickColumn c : columns) {
    if (is_text(c)) {
      std::vector<std::string> v;
      v.reserve(records.size());
      for (const TickRecord& r : records) v.emplace_back(text(r, c));
      d.set_text(column_name(c), std::move(v));
    } else {
      std::vector<double> v;
      v.reserve(records.size());
      for (const TickRecord& r : records) v.push_back(number(r, c));
      d.set_numeric(column_name(c), std::move(v));
    }
  }
  return d;
}

TickLogWriter::TickLogWriter(std::vector<TickColumn> columns)
    : columns_(std::move(columns)), format_(rig_log_columns(columns_)) {}

void TickLogWriter::append_header(
    std::string& out, const std::vector<std::pair<std::string, std::string>>& metadata) const {
  std::vector<std::pair<std::string, std::string>> marked;
  mark_command_timing(marked);
  for (const auto& kv : metadata)
    if (kv.first != kCommandTimingKey) marked.push_back(kv);
  format_.append_header(out, marked);
}

void TickLogWriter::append_row(std::string& out, const TickRecord& r) const {
  for (std::size_t j = 0; j < columns_.size(); ++j) {
    if (is_text(columns_[j]))
      format_.append_text(out, j, text(r, columns_[j]));
    else
      format_.append_number(out, j, number(r, columns_[j]));
  }
  RigLogFormatter::end_row(out);
}

}  // namespace pamctl
