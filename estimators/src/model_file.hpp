#pragma once
// Reading and writing model files (docs/model-format.md). Private to the estimators library:
// nlohmann/json stays out of the public headers.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <pamctl/estimators/model_estimator.hpp>

namespace pamctl::model_file {

using Json = nlohmann::ordered_json;

/// A named tensor of a model file, row-major.
struct TensorData {
  std::string name;
  std::vector<int> shape;
  std::vector<float> values;
};

/// Reads fields with errors naming the file and the JSON path of the field.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  const Json& at(const Json& j, const std::string& key, const std::string& path) const;
  std::string string_at(const Json& j, const std::string& key, const std::string& path) const;
  double number_at(const Json& j, const std::string& key, const std::string& path) const;
  long long integer_at(const Json& j, const std::string& key, const std::string& path,
                       long long min, long long max) const;
  bool bool_at(const Json& j, const std::string& key, const std::string& path) const;
  std::vector<double> numbers_at(const Json& j, const std::string& key,
                                 const std::string& path) const;
  [[noreturn]] void fail(const std::string& field, const std::string& detail) const;

 private:
  std::string file_;
};

/// Parses the text, checks format name and version and returns the document.
Json parse_document(const std::string& text, const Reader& reader);

/// The header fields every trained model has (kind, inputs, targets, preprocessing, lookback,
/// training).
Json info_to_json(const ModelInfo& info);
ModelInfo info_from_json(const Json& doc, const Reader& reader);

/// The "weights" array.
std::vector<TensorData> tensors_from_json(const Json& doc, const Reader& reader);

/// Serialises the document with the tensors appended as "weights" (values printed with the 9
/// significant digits that round-trip a float) and writes it atomically.
void write_model(const std::string& path, const Json& header,
                 const std::vector<TensorData>& tensors);

}  // namespace pamctl::model_file
