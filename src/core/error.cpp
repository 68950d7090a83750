#include <pamctl/error.hpp>

#include <utility>

namespace pamctl {
namespace {

std::string where(const std::string& file, std::size_t line, const std::string& column) {
  std::string w = file.empty() ? std::string("<data>") : file;
  if (line > 0) w += ":" + std::to_string(line);
  if (!column.empty()) w += ": column '" + column + "'";
  return w;
}

}  // namespace

DataError::DataError(std::string file, std::size_t line, std::string column,
                     const std::string& detail)
    : Error(where(file, line, column) + ": " + detail),
      file_(std::move(file)),
      line_(line),
      column_(std::move(column)) {}

ModelError::ModelError(std::string file, std::string field, const std::string& detail)
    : Error((file.empty() ? std::string("<model>") : file) +
            (field.empty() ? std::string() : ": field '" + field + "'") + ": " + detail),
      file_(std::move(file)),
      field_(std::move(field)) {}

ConfigError::ConfigError(std::string field, const std::string& detail)
    : Error("setting '" + field + "': " + detail), field_(std::move(field)) {}

}  // namespace pamctl
