#pragma once
/// @file
/// An in-memory table of rig data: named numeric and text columns, split into runs.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <pamctl/sample.hpp>

namespace pamctl {

/// Standard column names of the rig-log format (docs/rig-log.md).
namespace col {
inline constexpr const char* kTime = "time_s";
inline constexpr const char* kPressure = "pressure_kpa";
inline constexpr const char* kFiber = "fiber";
inline constexpr const char* kLoad = "load_n";
inline constexpr const char* kLength = "length_mm";
inline constexpr const char* kCommand = "command_kpa";
inline constexpr const char* kPattern = "pattern";
inline constexpr const char* kRun = "run";
}  // namespace col

/// A read-only view of a contiguous piece of a numeric column.
struct ColumnView {
  const double* data = nullptr;
  std::size_t size = 0;
  double operator[](std::size_t i) const noexcept { return data[i]; }
  const double* begin() const noexcept { return data; }
  const double* end() const noexcept { return data + size; }
  /// The view as an Eigen vector map (no copy).
  Eigen::Map<const Eigen::VectorXd> eigen() const noexcept {
    return {data, static_cast<Eigen::Index>(size)};
  }
};

class Dataset;

/// One run: the rows [begin, end) of a dataset that share a `run` id. Nothing that has memory
/// (filters, lookback windows, derivatives) crosses the boundary between two runs.
struct RunRange {
  std::size_t begin = 0;  ///< first row
  std::size_t end = 0;    ///< one past the last row
  std::int64_t run = 0;   ///< the run id (0 when the data has no `run` column)
  std::string pattern;    ///< the `pattern` label of the run's first row, empty if none
  std::size_t size() const noexcept { return end - begin; }
};

/// A table of rig data. Columns are either numeric (double, NaN = not measured) or text; they
/// keep the order in which they were read or added, and unknown columns are carried through.
/// Rows are grouped in runs by the numeric `run` column (all rows form run 0 without it).
class Dataset {
 public:
  Dataset() = default;

  /// Number of rows.
  std::size_t rows() const noexcept { return rows_; }
  /// Column names in order.
  std::vector<std::string> column_names() const;
  bool has(std::string_view name) const noexcept { return find(name) != nullptr; }
  bool has_numeric(std::string_view name) const noexcept;
  bool has_text(std::string_view name) const noexcept;

  /// The numeric column `name`. Throws DataError naming the column if it is absent or text.
  const std::vector<double>& numeric(std::string_view name) const;
  std::vector<double>& numeric(std::string_view name);
  /// The text column `name`. Throws DataError naming the column if it is absent or numeric.
  const std::vector<std::string>& text(std::string_view name) const;

  /// Adds or replaces a numeric column. Its size must equal rows() unless the dataset has no
  /// columns yet. Throws DataError otherwise.
  void set_numeric(const std::string& name, std::vector<double> values);
  /// Adds or replaces a text column (same size rule as set_numeric).
  void set_text(const std::string& name, std::vector<std::string> values);
  /// Removes column `name` (the others keep their order); false if there was none. Removing
  /// the last column leaves an empty dataset (0 rows).
  bool remove(std::string_view name);

  /// Appends one row from a Sample, with a run id and pattern label; creates the standard
  /// columns (time_s, pressure_kpa, fiber, load_n, length_mm, command_kpa, pattern, run) on the
  /// first call. Other columns get NaN / empty text. Throws DataError if the dataset has columns
  /// but not the standard ones.
  void append(const Sample& s, std::int64_t run, const std::string& pattern);
  /// Appends all rows of `other`, which must have the same column names and kinds.
  void append(const Dataset& other);

  /// The standard fields of one row (NaN where the column is absent).
  Sample sample(std::size_t row) const noexcept;

  /// The runs, in row order: maximal blocks of consecutive rows with equal `run` value.
  std::vector<RunRange> runs() const;
  /// A view of column `name` restricted to one run (throws DataError if absent or text).
  ColumnView view(std::string_view name, const RunRange& run) const;
  /// The listed numeric columns as a rows x cols matrix, for all rows or for one run.
  Eigen::MatrixXd matrix(const std::vector<std::string>& names) const;
  Eigen::MatrixXd matrix(const std::vector<std::string>& names, const RunRange& run) const;
  /// The median time_s step within the runs (steps > 0 only) [s]: the sample period. NaN
  /// without a time_s column or without two timed rows in a run.
  double sample_period_s() const;
  /// A new dataset with the rows [begin, end).
  Dataset slice(std::size_t begin, std::size_t end) const;

  /// Metadata (`# key=value` comment lines of a rig log), in order.
  std::vector<std::pair<std::string, std::string>> metadata;
  /// The value of metadata `key`, or `fallback` if absent.
  std::string meta(std::string_view key, std::string_view fallback = {}) const;

 private:
  struct Column {
    std::string name;
    bool is_text = false;
    std::vector<double> num;
    std::vector<std::string> txt;
  };
  const Column* find(std::string_view name) const noexcept;
  Column* find(std::string_view name) noexcept;
  void check_size(const std::string& name, std::size_t n) const;

  std::vector<Column> cols_;
  std::size_t rows_ = 0;
};

}  // namespace pamctl
