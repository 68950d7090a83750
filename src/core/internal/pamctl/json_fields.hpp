#pragma once
/// @file
/// Reading the fields of a JSON file (model files, plant files) with errors that name the file
/// and the field's JSON path: `ModelError(file, "static_map.width_kpa", "expected a number,
/// found string")`. Header-only and built on nlohmann/json. An internal header of the core,
/// shared by the estimators' model files and the controllers' plant files through the
/// pamctl_internal target (src/core/CMakeLists.txt): not installed, not part of the API.

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/error.hpp>

namespace pamctl::json {

/// The JSON document type the readers take (keys in file order).
using Json = nlohmann::ordered_json;

/// Reads fields of one file; every error is a ModelError naming the file and the field (its
/// path joined by '.', array elements as [i]).
class FieldReader {
 public:
  /// `file`: the name the errors give.
  explicit FieldReader(std::string file) : file_(std::move(file)) {}
  /// The file name of the errors.
  const std::string& file() const { return file_; }

  /// Throws ModelError(file, field, detail).
  [[noreturn]] void fail(const std::string& field, const std::string& detail) const {
    throw ModelError(file_, field, detail);
  }
  /// "path.key" ("key" at the top level).
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  /// The member `key` of the object `j` at `path`; throws if `j` is no object or lacks it.
  const Json& at(const Json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object()) fail(path, std::string("expected an object, found ") + j.type_name());
    const auto it = j.find(key);
    if (it == j.end()) fail(join(path, key), "missing field");
    return *it;
  }
  /// A string member.
  std::string string_at(const Json& j, const std::string& key, const std::string& path) const {
    const Json& v = at(j, key, path);
    if (!v.is_string())
      fail(join(path, key), std::string("expected a string, found ") + v.type_name());
    return v.get<std::string>();
  }
  /// A finite number member.
  double number_at(const Json& j, const std::string& key, const std::string& path) const {
    const Json& v = at(j, key, path);
    if (!v.is_number())
      fail(join(path, key), std::string("expected a number, found ") + v.type_name());
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(join(path, key), "expected a finite number");
    return d;
  }
  /// An integer member in [min, max].
  long long integer_at(const Json& j, const std::string& key, const std::string& path,
                       long long min, long long max) const {
    const Json& v = at(j, key, path);
    if (!v.is_number_integer())
      fail(join(path, key), std::string("expected an integer, found ") + v.dump());
    const long long i = v.get<long long>();
    if (i < min || i > max)
      fail(join(path, key), "expected " + std::to_string(min) + ".." + std::to_string(max) +
                                ", found " + std::to_string(i));
    return i;
  }
  /// A boolean member.
  bool bool_at(const Json& j, const std::string& key, const std::string& path) const {
    const Json& v = at(j, key, path);
    if (!v.is_boolean())
      fail(join(path, key), std::string("expected true or false, found ") + v.dump());
    return v.get<bool>();
  }
  /// An array of finite numbers.
  std::vector<double> numbers_at(const Json& j, const std::string& key,
                                 const std::string& path) const {
    const Json& v = at(j, key, path);
    const std::string field = join(path, key);
    if (!v.is_array()) fail(field, std::string("expected an array, found ") + v.type_name());
    std::vector<double> out;
    out.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        fail(field + "[" + std::to_string(i) + "]",
             "expected a finite number, found " + v[i].dump());
      out.push_back(v[i].get<double>());
    }
    return out;
  }

 private:
  std::string file_;
};

}  // namespace pamctl::json
