#include <pamctl/command_timing.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <pamctl/error.hpp>

namespace pamctl {
namespace {

// The first word of the `command` provenance after "pamctl" ("track", "node control").
bool written_by(const Dataset& data, const std::string& subcommand) {
  const std::string command = data.meta("command");
  const std::string prefix = "pamctl " + subcommand;
  return command.compare(0, prefix.size(), prefix) == 0 &&
         (command.size() == prefix.size() || command[prefix.size()] == ' ');
}

}  // namespace

CommandTiming command_timing(const Dataset& data, const std::string& file) {
  const std::string* value = nullptr;
  for (const auto& [k, v] : data.metadata) {
    if (k != kCommandTimingKey) continue;
    if (value != nullptr && *value != v)
      throw DataError(file, 0, col::kCommand,
                      std::string("metadata '") + kCommandTimingKey + "' is given twice, as '" +
                          *value + "' and '" + v + "'; expected one value");
    value = &v;
  }
  if (value != nullptr) {
    if (*value == kCommandTimingEnding) return {0, std::string(kCommandTimingKey) + "=" + *value};
    if (*value == kCommandTimingFollowing)
      return {1, std::string(kCommandTimingKey) + "=" + *value};
    throw DataError(file, 0, col::kCommand,
                    std::string("metadata '") + kCommandTimingKey + "' is '" + *value +
                        "'; expected '" + kCommandTimingEnding +
                        "' (a row's command_kpa is the "
                        "command in force during the interval ending at the row) or '" +
                        kCommandTimingFollowing + "' (the one applied during the next interval)");
  }
  // Logs of the closed loop written before the key: the tick's own command, applied after it.
  if (written_by(data, "track"))
    return {1,
            "a pamctl track log without command_timing: its rows hold "
            "the command applied during the following interval"};
  // The node's log also says `source=pamctl node control`, which predict carries through.
  if (written_by(data, "node control") || data.meta("source") == "pamctl node control")
    return {1,
            "a pamctl node control log without command_timing: its rows "
            "hold the command applied during the following interval"};
  if (!data.meta("controller").empty() && !data.meta("estimator").empty())
    return {1,
            "a ClosedLoop log without command_timing: its rows hold the "
            "command applied during the following interval"};
  return {0,
          "no command_timing: taken as the convention (the command in force during the "
          "interval ending at the row)",
          true};
}

void shift_commands(Dataset& data, int rows) {
  if (rows == 0 || !data.has_numeric(col::kCommand)) return;
  std::vector<double>& u = data.numeric(col::kCommand);
  const std::vector<double> old = u;
  for (const RunRange& r : data.runs())
    for (std::size_t i = r.begin; i < r.end; ++i) {
      const long from = static_cast<long>(i) - rows;
      const bool inside = from >= static_cast<long>(r.begin) && from < static_cast<long>(r.end);
      u[i] = inside ? old[static_cast<std::size_t>(from)] : kNotMeasured;
    }
}

void mark_command_timing(std::vector<std::pair<std::string, std::string>>& metadata) {
  metadata.erase(std::remove_if(metadata.begin(), metadata.end(),
                                [](const auto& kv) { return kv.first == kCommandTimingKey; }),
                 metadata.end());
  metadata.emplace_back(kCommandTimingKey, kCommandTimingEnding);
}

CommandTiming align_commands(Dataset& data, const std::string& file, int extra_rows) {
  CommandTiming t = command_timing(data, file);
  t.shift_rows += extra_rows;
  if (t.shift_rows != 0 && data.has_numeric(col::kCommand)) {
    shift_commands(data, t.shift_rows);
    // The rows the shift left without a command (a run's first rows, or its last for a
    // negative shift) are not dropouts of the rig: they go.
    const auto k = static_cast<std::size_t>(std::abs(t.shift_rows));
    Dataset kept = data.slice(0, 0);
    for (const RunRange& r : data.runs()) {
      if (r.size() <= k) continue;
      kept.append(t.shift_rows > 0 ? data.slice(r.begin + k, r.end)
                                   : data.slice(r.begin, r.end - k));
    }
    kept.metadata = std::move(data.metadata);
    data = std::move(kept);
  }
  mark_command_timing(data.metadata);
  return t;
}

std::size_t row_before_alignment(const Dataset& aligned, std::size_t row, int shift_rows) {
  const auto k = static_cast<std::size_t>(std::abs(shift_rows));
  std::size_t runs_before = 0;  // runs of the aligned data that start at or before `row`
  for (const RunRange& r : aligned.runs()) {
    if (r.begin > row) break;
    ++runs_before;
  }
  if (runs_before == 0 || k == 0) return row;
  // Each run lost k rows: at its start (positive shift) or at its end (negative).
  return row + k * (shift_rows > 0 ? runs_before : runs_before - 1);
}

}  // namespace pamctl
