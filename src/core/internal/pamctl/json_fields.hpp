#pragma once
/// @file
/// Reading the fields of a JSON file (model files, plant files) with errors that name the file
/// and the field's JSON path: `ModelError(file, "static_map.width_kpa", "expected a number,
/// found string")`; and the one writer and one reader of the fields a struct's field list
/// gives a JSON key (pamctl/fields.hpp, `Field::json()`): write_fields(), read_fields().
/// Header-only and built on nlohmann/json. An internal header of the core, shared by the
/// estimators' model files and the controllers' plant files through the pamctl_internal target
/// (src/core/CMakeLists.txt): not installed, not part of the API.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/fields.hpp>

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
  /// Throws unless the member `key` of the object `j` at `path` is the string `value` (a
  /// format's fixed key: "static_map.form": "logistic-basis").
  void expect_string(const Json& j, const std::string& key, const std::string& path,
                     const std::string& value) const {
    const Json& v = at(j, key, path);
    if (!v.is_string() || v.get<std::string>() != value)
      fail(join(path, key), "expected \"" + value + "\", got " + v.dump());
  }
  /// An array every element of which passes `ok` (else "expected <what>, found <element>" at
  /// its path, "weights[2]"), as T.
  template <class T, class Ok>
  std::vector<T> array_at(const Json& j, const std::string& key, const std::string& path, Ok ok,
                          const char* what) const {
    const Json& v = at(j, key, path);
    const std::string field = join(path, key);
    if (!v.is_array()) fail(field, std::string("expected an array, found ") + v.type_name());
    std::vector<T> out;
    out.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!ok(v[i]))
        fail(field + "[" + std::to_string(i) + "]",
             std::string("expected ") + what + ", found " + v[i].dump());
      out.push_back(v[i].template get<T>());
    }
    return out;
  }
  /// An array of finite numbers.
  std::vector<double> numbers_at(const Json& j, const std::string& key,
                                 const std::string& path) const {
    const auto finite = [](const Json& e) {
      return e.is_number() && std::isfinite(e.get<double>());
    };
    return array_at<double>(j, key, path, finite, "a finite number");
  }
  /// An array of integers (each an int).
  std::vector<int> integers_at(const Json& j, const std::string& key,
                               const std::string& path) const {
    const auto integer = [](const Json& e) {
      return e.is_number_integer() && e.get<long long>() >= std::numeric_limits<int>::min() &&
             e.get<long long>() <= std::numeric_limits<int>::max();
    };
    return array_at<int>(j, key, path, integer, "an integer");
  }

 private:
  std::string file_;
};

/// A key every file of a format holds with one string value ("static_map.form":
/// "logistic-basis"). write_fields() writes it, and read_fields() checks it, when it enters the
/// key's block for the first listed field there (not in an optional block the file lacks). A
/// note (`"architecture.output": "last step of the window"`) is text for the reader of the
/// file: written after the block's fields, never checked.
struct FixedKey {
  const char* path;   ///< key path, as Field::json_key
  const char* value;  ///< the value
  bool note = false;  ///< written last in its block and not checked on reading
};

namespace fields_json_detail {

/// {"a.b", "c"} for "a.b.c"; {"", "c"} for "c".
inline std::pair<std::string, std::string> split_key(const std::string& path) {
  const auto dot = path.rfind('.');
  if (dot == std::string::npos) return {"", path};
  return {path.substr(0, dot), path.substr(dot + 1)};
}

/// The types a field with a JSON key may have.
template <class T>
inline constexpr bool kJsonType =
    std::is_arithmetic_v<T> || std::is_same_v<T, std::string> ||
    std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<int>>;

/// False for a non-finite number, a zero count, an empty string or list (see JsonUse).
template <class T>
bool holds_value(const T& v) {
  if constexpr (std::is_floating_point_v<T>)
    return std::isfinite(v);
  else if constexpr (std::is_same_v<T, bool>)
    return true;
  else if constexpr (std::is_integral_v<T>)
    return v != 0;
  else
    return !v.empty();
}

/// The object at the path `block` of `doc` ("": `doc`), made on the way (null until a key is
/// written into it).
template <class J>
J& block_of(J& doc, const std::string& block) {
  J* node = &doc;
  for (std::size_t start = 0; start < block.size();) {
    const std::size_t end = std::min(block.find('.', start), block.size());
    node = &(*node)[block.substr(start, end - start)];
    start = end + 1;
  }
  return *node;
}

/// The object at the path `block` of `doc`. A missing part: an error if `need`, else null. A
/// part that is no object: an error unless `lenient` (then null).
inline const Json* find_block(const FieldReader& r, const Json& doc, const std::string& block,
                              bool need, bool lenient) {
  const Json* node = &doc;
  std::string at;
  auto object_or_fail = [&](const Json& n) {
    if (n.is_object()) return true;
    if (!lenient) r.fail(at, std::string("expected an object, found ") + n.type_name());
    return false;
  };
  for (std::size_t start = 0; start < block.size();) {
    const std::size_t end = std::min(block.find('.', start), block.size());
    const std::string part = block.substr(start, end - start);
    start = end + 1;
    if (!object_or_fail(*node)) return nullptr;
    const auto it = node->find(part);
    if (it == node->end()) {
      if (need) r.fail(FieldReader::join(at, part), "missing field");
      return nullptr;
    }
    node = &*it;
    at = FieldReader::join(at, part);
  }
  return object_or_fail(*node) ? node : nullptr;
}

/// Reads the member `key` of `obj` (at `path`) into `out`. `lenient`: a value of another type
/// leaves `out` as it is.
template <class T>
void read_value(const FieldReader& r, const Json& obj, const std::string& path,
                const std::string& key, bool lenient, T& out) {
  const Json& v = obj.at(key);
  if constexpr (std::is_same_v<T, bool>) {
    if (!lenient || v.is_boolean()) out = r.bool_at(obj, key, path);
  } else if constexpr (std::is_integral_v<T>) {
    if (lenient) {
      if (std::is_unsigned_v<T> ? v.is_number_unsigned() : v.is_number_integer()) out = v.get<T>();
      return;
    }
    constexpr auto kMax = static_cast<long long>(std::min<unsigned long long>(
        std::numeric_limits<T>::max(), std::numeric_limits<long long>::max()));
    out = static_cast<T>(r.integer_at(obj, key, path, std::numeric_limits<T>::min(), kMax));
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!lenient)
      out = static_cast<T>(r.number_at(obj, key, path));
    else if (v.is_number())
      out = v.get<T>();
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!lenient || v.is_string()) out = r.string_at(obj, key, path);
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    if (!lenient || v.is_array()) out = r.integers_at(obj, key, path);
  } else {
    if (!lenient || v.is_array()) out = r.numbers_at(obj, key, path);
  }
}

/// True the first time `block` is seen (adds it to `seen`).
inline bool first_time(std::vector<std::string>& seen, const std::string& block) {
  if (std::find(seen.begin(), seen.end(), block) != seen.end()) return false;
  seen.push_back(block);
  return true;
}

inline bool listed(const std::vector<std::string>& blocks, const std::string& block) {
  return std::find(blocks.begin(), blocks.end(), block) != blocks.end();
}

/// Writes the fixed keys of `block` (its notes if `notes`, else the others) into `obj`.
template <class J>
void write_fixed(J& obj, const std::string& block, const std::vector<FixedKey>& fixed, bool notes) {
  for (const FixedKey& k : fixed)
    if (const auto [kb, kk] = split_key(k.path); kb == block && k.note == notes) obj[kk] = k.value;
}

/// Checks the fixed keys (not the notes) of `block` in `obj`.
inline void check_fixed(const FieldReader& r, const Json& obj, const std::string& block,
                        const std::vector<FixedKey>& fixed) {
  for (const FixedKey& k : fixed)
    if (const auto [kb, kk] = split_key(k.path); kb == block && !k.note)
      r.expect_string(obj, kk, block, k.value);
}

}  // namespace fields_json_detail

/// Writes every field of `s` that its list gives a JSON key into `doc` (nlohmann::json or
/// ordered_json), as the field's JsonUse says, with the format's fixed keys. A block is made
/// when a field of it is listed, so a block none of whose fields holds a value is written as
/// null (`"fit": null`; read_fields() treats it as absent for kInformative fields).
template <class S, class J>
void write_fields(const S& s, J& doc, const std::vector<FixedKey>& fixed = {}) {
  namespace d = fields_json_detail;
  std::vector<std::string> entered;
  std::vector<std::string> left_out;  // optional blocks without a value
  S::fields().for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    if (f.json_key == nullptr) return;
    if constexpr (!d::kJsonType<T>) {
      throw std::logic_error(std::string(f.name) + ": this type has no JSON form");
    } else {
      if (!f.json_in(s)) return;
      const auto [block, key] = d::split_key(f.json_key);
      const T& v = s.*(f.member);
      if (f.json_use == JsonUse::kOpensBlock && !d::holds_value(v)) left_out.push_back(block);
      if (d::listed(left_out, block)) return;
      J& obj = d::block_of(doc, block);
      if (d::first_time(entered, block)) d::write_fixed(obj, block, fixed, false);
      const bool always = f.json_use == JsonUse::kRequired || f.json_use == JsonUse::kOpensBlock;
      if (always || d::holds_value(v)) obj[key] = v;
    }
  });
  for (const std::string& block : entered)
    d::write_fixed(d::block_of(doc, block), block, fixed, true);
}

/// Reads into `s` every field its list gives a JSON key, from `doc` of format version
/// `version` (which picks each field's key, Field::json_key_in), as the field's JsonUse says,
/// checking the format's fixed keys. Throws ModelError(file, key path, what was expected) for
/// a missing key or block, a value of the wrong type or a non-finite number; ranges are the
/// struct's validate(), which the caller runs.
template <class S>
void read_fields(const FieldReader& r, const Json& doc, S& s, int version = 0,
                 const std::vector<FixedKey>& fixed = {}) {
  namespace d = fields_json_detail;
  std::vector<std::string> entered;
  std::vector<std::string> absent;  // optional blocks the file lacks
  S::fields().for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    const char* path = f.json_key_in(version);
    if (path == nullptr || f.json_use == JsonUse::kWriteOnly) return;
    if (f.json_present != nullptr && !f.json_present(s)) return;
    if constexpr (!d::kJsonType<T>) {
      throw std::logic_error(std::string(f.name) + ": this type has no JSON form");
    } else {
      const auto [block, key] = d::split_key(path);
      if (d::listed(absent, block)) return;
      const bool lenient = f.json_use == JsonUse::kInformative;
      const bool needed = f.json_use == JsonUse::kRequired;
      const Json* obj = d::find_block(r, doc, block, needed, lenient);
      if (obj == nullptr) {
        if (f.json_use == JsonUse::kOpensBlock) absent.push_back(block);
        return;
      }
      if (d::first_time(entered, block)) d::check_fixed(r, *obj, block, fixed);
      T& member = s.*(f.member);
      if (obj->find(key) != obj->end()) {
        d::read_value(r, *obj, block, key, lenient, member);
      } else if (needed || f.json_use == JsonUse::kOpensBlock) {
        r.fail(FieldReader::join(block, key), "missing field");
      } else if (f.json_absent != nullptr) {
        member = f.json_absent(s);
      }
    }
  });
}

/// Writes the fixed keys alone (a block no field of a list is in: a linear model's
/// "architecture"), notes last.
template <class J>
void write_fixed_keys(J& doc, const std::vector<FixedKey>& fixed) {
  namespace d = fields_json_detail;
  for (const bool notes : {false, true})
    for (const FixedKey& k : fixed)
      if (k.note == notes)
        d::block_of(doc, d::split_key(k.path).first)[d::split_key(k.path).second] = k.value;
}

/// Checks the fixed keys alone (notes are not checked): ModelError(file, "architecture",
/// "missing field") for a missing block, ModelError(file, "architecture.type", "expected
/// \"linear\", got ...") for a wrong value.
inline void check_fixed_keys(const FieldReader& r, const Json& doc,
                             const std::vector<FixedKey>& fixed) {
  namespace d = fields_json_detail;
  for (const FixedKey& k : fixed) {
    if (k.note) continue;
    const auto [block, key] = d::split_key(k.path);
    r.expect_string(*d::find_block(r, doc, block, true, false), key, block, k.value);
  }
}

/// A record of text (a model file's "training": key, value as text) from the members of the
/// object `block` that write_fields() wrote: strings as they are, whole numbers and booleans
/// as JSON writes them, other numbers with 6 significant digits (the record's precision). A
/// key ending in "_<unit>" gets `unit` there ("best_val_rmse_<unit>" -> "best_val_rmse_mm"),
/// or loses the suffix when `unit` is empty.
inline std::vector<std::pair<std::string, std::string>> text_record(const Json& block,
                                                                    const std::string& unit) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!block.is_object()) return out;
  static const std::string kUnit = "_<unit>";
  for (const auto& [k, v] : block.items()) {
    std::string key = k;
    if (key.size() > kUnit.size() &&
        key.compare(key.size() - kUnit.size(), kUnit.size(), kUnit) == 0)
      key = key.substr(0, key.size() - kUnit.size()) + (unit.empty() ? "" : "_" + unit);
    std::string text;
    if (v.is_string()) {
      text = v.get<std::string>();
    } else if (v.is_number_float()) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
      text = buf;
    } else {
      text = v.dump();
    }
    out.emplace_back(std::move(key), std::move(text));
  }
  return out;
}

}  // namespace pamctl::json
