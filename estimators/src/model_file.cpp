#include "model_file.hpp"

#include <cmath>
#include <cstdio>
#include <pamctl/error.hpp>
#include <pamctl/file_io.hpp>
#include <utility>

namespace pamctl::model_file {
Json parse_document(const std::string& text, const Reader& reader) {
  Json doc;
  try {
    doc = Json::parse(text);
  } catch (const Json::exception& e) {
    reader.fail("",
                std::string("not a complete JSON document (truncated or corrupt?): ") + e.what());
  }
  if (!doc.is_object()) reader.fail("", "expected a JSON object at the top level");
  const std::string format = reader.string_at(doc, "format", "");
  if (format != kModelFormatName)
    reader.fail("format", "expected \"" + std::string(kModelFormatName) + "\", found \"" + format +
                              "\" (not a pamctl model file)");
  const Json& version = reader.at(doc, "version", "");
  if (!version.is_number_integer() || version.get<long long>() != kModelFormatVersion)
    reader.fail("version", "this pamctl reads model format version " +
                               std::to_string(kModelFormatVersion) + ", found " + version.dump());
  reader.string_at(doc, "kind", "");
  return doc;
}

Json info_to_json(const ModelInfo& info) {
  auto signals = [](const std::vector<Signal>& v) {
    Json a = Json::array();
    for (const auto& s : v) a.push_back({{"name", s.name}, {"unit", s.unit}});
    return a;
  };
  const Preprocessing& p = info.preprocessing;
  Json training = Json::object();
  for (const auto& [k, v] : info.training) training[k] = v;
  Json doc{
      {"format", kModelFormatName},
      {"version", kModelFormatVersion},
      {"kind", info.kind},
      {"inputs", signals(info.inputs)},
      {"targets", signals(info.targets)},
      {"preprocessing",
       {{"filter", {{"type", "moving_average"}, {"window", p.filter_window}}},
        {"input_mean", p.input_mean},
        {"input_std", p.input_std},
        {"target_mean", p.target_mean},
        {"target_std", p.target_std}}},
      {"lookback", info.lookback},
  };
  // Optional (absent in files written before it existed, and in imports without it).
  if (!p.input_min.empty())
    doc["input_range"] = {{"margin", p.range_margin}, {"min", p.input_min}, {"max", p.input_max}};
  if (std::isfinite(info.sample_period_s)) doc["sample_period_s"] = info.sample_period_s;
  doc["training"] = training;
  // Optional (absent in files written before it existed, by library users who set none, and in
  // imports).
  if (!info.provenance.empty())
    doc["provenance"] = Json::parse(provenance_to_json(info.provenance));
  return doc;
}

ModelInfo info_from_json(const Json& doc, const Reader& r) {
  ModelInfo info;
  info.kind = r.string_at(doc, "kind", "");
  auto signals = [&](const std::string& key) {
    const Json& a = r.at(doc, key, "");
    if (!a.is_array() || a.empty()) r.fail(key, "expected a non-empty array of {name, unit}");
    std::vector<Signal> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string path = key + "[" + std::to_string(i) + "]";
      Signal s;
      s.name = r.string_at(a[i], "name", path);
      if (s.name.empty()) r.fail(path + ".name", "empty name");
      s.unit = r.string_at(a[i], "unit", path);
      out.push_back(std::move(s));
    }
    return out;
  };
  info.inputs = signals("inputs");
  info.targets = signals("targets");
  const Json& pre = r.at(doc, "preprocessing", "");
  const Json& filter = r.at(pre, "filter", "preprocessing");
  const std::string type = r.string_at(filter, "type", "preprocessing.filter");
  if (type != "moving_average")
    r.fail("preprocessing.filter.type", "expected \"moving_average\", found \"" + type + "\"");
  info.preprocessing.filter_window =
      static_cast<std::size_t>(r.integer_at(filter, "window", "preprocessing.filter", 1, 10000));
  info.preprocessing.input_mean = r.numbers_at(pre, "input_mean", "preprocessing");
  info.preprocessing.input_std = r.numbers_at(pre, "input_std", "preprocessing");
  info.preprocessing.target_mean = r.numbers_at(pre, "target_mean", "preprocessing");
  info.preprocessing.target_std = r.numbers_at(pre, "target_std", "preprocessing");
  info.lookback = static_cast<std::size_t>(r.integer_at(doc, "lookback", "", 1, 100000));
  if (doc.find("input_range") != doc.end()) {
    const Json& range = doc["input_range"];
    if (!range.is_object()) r.fail("input_range", "expected an object {margin, min, max}");
    info.preprocessing.input_min = r.numbers_at(range, "min", "input_range");
    info.preprocessing.input_max = r.numbers_at(range, "max", "input_range");
    info.preprocessing.range_margin =
        range.find("margin") != range.end() ? r.number_at(range, "margin", "input_range") : 0.0;
  }
  // Optional: NaN (unknown) without it; validate() checks a given value.
  if (doc.find("sample_period_s") != doc.end())
    info.sample_period_s = r.number_at(doc, "sample_period_s", "");
  const auto it = doc.find("training");
  if (it != doc.end() && it->is_object())
    for (const auto& [k, v] : it->items())
      info.training.emplace_back(k, v.is_string() ? v.get<std::string>() : v.dump());
  if (doc.find("provenance") != doc.end())
    info.provenance = provenance_from_json(doc.at("provenance").dump(), r.file());
  info.validate(r.file());
  return info;
}

std::vector<TensorData> tensors_from_json(const Json& doc, const Reader& r) {
  const Json& w = r.at(doc, "weights", "");
  if (!w.is_array()) r.fail("weights", "expected an array of {name, shape, values}");
  std::vector<TensorData> out;
  for (std::size_t i = 0; i < w.size(); ++i) {
    std::string path = "weights[" + std::to_string(i) + "]";
    TensorData t;
    t.name = r.string_at(w[i], "name", path);
    path = "weights[" + std::to_string(i) + "] (" + t.name + ")";
    const Json& shape = r.at(w[i], "shape", path);
    if (!shape.is_array()) r.fail(path + ".shape", "expected an array of sizes");
    std::size_t n = 1;
    for (const auto& d : shape) {
      if (!d.is_number_integer() || d.get<long long>() < 1 || d.get<long long>() > 100000000)
        r.fail(path + ".shape", "expected positive integer sizes, found " + shape.dump());
      t.shape.push_back(d.get<int>());
      n *= static_cast<std::size_t>(d.get<long long>());
    }
    const Json& values = r.at(w[i], "values", path);
    if (!values.is_array()) r.fail(path + ".values", "expected an array of numbers");
    if (values.size() != n)
      r.fail(path + ".values", "shape " + shape.dump() + " needs " + std::to_string(n) +
                                   " values, found " + std::to_string(values.size()));
    t.values.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Json& v = values[k];
      // A float overflow (e.g. 1e39) is as non-finite as an explicit NaN.
      const double d = v.is_number() ? v.get<double>() : std::nan("");
      const float f = static_cast<float>(d);
      if (!std::isfinite(f))
        r.fail(path + ".values[" + std::to_string(k) + "]",
               "expected a finite float, found " + v.dump());
      t.values.push_back(f);
    }
    for (const auto& prev : out)
      if (prev.name == t.name) r.fail(path + ".name", "duplicate tensor name '" + t.name + "'");
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> training_record(const TrainSummary& summary,
                                                                 const nn::TrainOptions* options,
                                                                 const std::string& unit) {
  Json doc = Json::object();
  json::write_fields(summary, doc);
  if (options != nullptr) json::write_fields(*options, doc);
  return json::text_record(doc["training"], unit);
}

void write_model(const std::string& path, const Json& header,
                 const std::vector<TensorData>& tensors) {
  std::string text = header.dump(2);
  // Close the header object by hand so that the weights can follow in a compact form.
  text.erase(text.find_last_of('}'));
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  text += ",\n  \"weights\": [";
  char buf[32];
  for (std::size_t i = 0; i < tensors.size(); ++i) {
    const TensorData& t = tensors[i];
    text += i == 0 ? "\n    " : ",\n    ";
    text += "{\"name\": " + Json(t.name).dump() + ", \"shape\": " + Json(t.shape).dump() +
            ", \"values\": [";
    for (std::size_t k = 0; k < t.values.size(); ++k) {
      std::snprintf(buf, sizeof buf, k == 0 ? "%.9g" : ",%.9g", static_cast<double>(t.values[k]));
      text += buf;
    }
    text += "]}";
  }
  text += tensors.empty() ? "]\n}\n" : "\n  ]\n}\n";
  write_output(path, text);
}

}  // namespace pamctl::model_file
