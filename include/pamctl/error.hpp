#pragma once
/// @file
/// Exceptions thrown by pamctl's loading, parsing and configuring calls. Per-tick calls never
/// throw: they return a pamctl::Status instead.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace pamctl {

/// Base of every exception pamctl throws. `what()` is one line meant for a user: it names the
/// file, line, field and value where they are known, and what was expected.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad data: a rig log (or another table) that cannot be parsed or violates the format.
class DataError : public Error {
 public:
  /// @param file  path of the offending file (may be empty for in-memory data)
  /// @param line  1-based line number, 0 when not tied to one line
  /// @param column column name, empty when not tied to a column
  /// @param detail what is wrong and what was expected
  DataError(std::string file, std::size_t line, std::string column, const std::string& detail);
  DataError(const std::string& detail) : Error(detail) {}

  const std::string& file() const noexcept { return file_; }
  std::size_t line() const noexcept { return line_; }
  const std::string& column() const noexcept { return column_; }

 private:
  std::string file_;
  std::size_t line_ = 0;
  std::string column_;
};

/// A model file (estimator) or plant file (identified prediction model) that cannot be used.
class ModelError : public Error {
 public:
  /// @param file  path of the model file (may be empty)
  /// @param field JSON path of the offending field, e.g. "layers[1].weights"
  /// @param detail what is wrong and what was expected
  ModelError(std::string file, std::string field, const std::string& detail);

  const std::string& file() const noexcept { return file_; }
  const std::string& field() const noexcept { return field_; }

 private:
  std::string file_;
  std::string field_;
};

/// An invalid setting: thrown by the `validate()` of settings structs and by option parsing.
class ConfigError : public Error {
 public:
  /// @param field  the setting's name, e.g. "Gains.kp"
  /// @param detail the offending value and the allowed range
  ConfigError(std::string field, const std::string& detail);

  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// An output file could not be written (unwritable folder, full disk). Nothing already in
/// place was changed.
class IoError : public Error {
 public:
  using Error::Error;
};

}  // namespace pamctl
