#pragma once
// Reading and writing model files (docs/model-format.md). Private to the estimators library:
// nlohmann/json stays out of the public headers.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/nn.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/json_fields.hpp>

namespace pamctl::model_file {

using Json = json::Json;

/// A named tensor of a model file, row-major.
struct TensorData {
  std::string name;
  std::vector<int> shape;
  std::vector<float> values;
};

/// Reads fields with errors naming the file and the JSON path of the field (shared with the
/// plant files).
using Reader = json::FieldReader;

/// Parses the text, checks format name and version and returns the document.
Json parse_document(const std::string& text, const Reader& reader);

/// The header fields every trained model has (kind, inputs, targets, preprocessing, lookback,
/// training).
Json info_to_json(const ModelInfo& info);
ModelInfo info_from_json(const Json& doc, const Reader& reader);

/// The training record of a model file (ModelInfo::training): the keys of `summary`'s field
/// list, then those of `options` (null: none, a linear fit); `unit` is the first target's.
std::vector<std::pair<std::string, std::string>> training_record(const TrainSummary& summary,
                                                                 const nn::TrainOptions* options,
                                                                 const std::string& unit);

/// A linear model's "architecture" block: its type and a note giving the equation (Eq. 2).
inline std::vector<json::FixedKey> linear_architecture() {
  return {{"architecture.type", "linear"},
          {"architecture.equation", "y = weight * x_filtered + bias", true}};
}

/// The "weights" array.
std::vector<TensorData> tensors_from_json(const Json& doc, const Reader& reader);

/// Serialises the document with the tensors appended as "weights" (values printed with the 9
/// significant digits that round-trip a float) and writes it atomically.
void write_model(const std::string& path, const Json& header,
                 const std::vector<TensorData>& tensors);

}  // namespace pamctl::model_file
