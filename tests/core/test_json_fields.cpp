// The one writer and reader of a field list's JSON keys (src/core/internal/pamctl/
// json_fields.hpp) on a toy struct holding every kind of key: each JsonUse, a key of an older
// version, a computed default, a fixed key, a two-level block and each supported type. The
// plant file's own checks are tests/controllers/test_plant_file.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <pamctl/error.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/json_fields.hpp>

namespace pamctl {
namespace {

using json::FieldReader;
using json::Json;

struct Toy {
  double gain = 1.0;
  int count = 3;
  bool flag = false;
  std::string label = "toy";
  std::vector<double> weights;
  double limit = std::numeric_limits<double>::infinity();
  double span = 0.0;
  std::size_t rows = 0;
  std::string origin;
  double secret = 0.0;  // no key: not in the file
  [[nodiscard]] static auto fields() {
    using J = JsonUse;
    return field_list<Toy>(
        "Toy", RangeNotation::kInequality,
        field("gain", &Toy::gain, "", "").json("control.gain").json_before(2, "control.k"),
        field("count", &Toy::count, "", "").json("control.inner.count"),
        field("flag", &Toy::flag, "", "").json("flag"),
        field("label", &Toy::label, "", "").json("label"),
        field("weights", &Toy::weights, "", "").json("extra.weights", J::kOpensBlock),
        field("limit", &Toy::limit, "", "").json("control.limit", J::kOptional),
        field("span", &Toy::span, "", "")
            .json("control.span", J::kOptional)
            .json_default([](const Toy& t) { return 2.0 * t.gain; }),
        field("rows", &Toy::rows, "", "").json("notes.rows", J::kInformative),
        field("origin", &Toy::origin, "", "").json("notes.origin", J::kWriteOnly),
        field("secret", &Toy::secret, "", ""));
  }
};

const std::vector<json::FixedKey> kFixed = {{"control.form", "pid"}, {"extra.form", "list"}};

Json written(const Toy& t) {
  Json j;
  json::write_fields(t, j, kFixed);
  return j;
}

Toy read(const std::string& text, int version = 2) {
  Toy t;
  json::read_fields(FieldReader("toy.json"), Json::parse(text), t, version, kFixed);
  return t;
}

// The key path and message of the ModelError reading `text` gives.
std::string refusal(const std::string& text, int version = 2) {
  try {
    (void)read(text, version);
  } catch (const ModelError& e) {
    EXPECT_EQ(e.file(), "toy.json");
    return e.field() + ": " + e.what();
  }
  return "loaded";
}

TEST(JsonFields, WritesEachKeyAsItsUseSaysInListOrder) {
  Toy t;
  t.secret = 5.0;
  // Optional keys without a value are left out, an optional block without its key's value
  // too; the informative block none of whose fields has a value is null.
  EXPECT_EQ(written(t).dump(),
            R"({"control":{"form":"pid","gain":1.0,"inner":{"count":3},"span":0.0},)"
            R"("flag":false,"label":"toy","notes":null})");
  t.weights = {0.5, 0.25};
  t.limit = 9.0;
  t.rows = 4;
  t.origin = "data.csv";
  EXPECT_EQ(written(t).dump(),
            R"({"control":{"form":"pid","gain":1.0,"inner":{"count":3},"limit":9.0,"span":0.0},)"
            R"("flag":false,"label":"toy","extra":{"form":"list","weights":[0.5,0.25]},)"
            R"("notes":{"rows":4,"origin":"data.csv"}})");
}

TEST(JsonFields, ReadsBackEveryKeyedFieldAndNotTheOthers) {
  Toy t;
  t.gain = 0.1 + 0.2;
  t.count = -7;
  t.flag = true;
  t.label = "x\"y";
  t.weights = {1e-300, 3.0};
  t.limit = 2.5;
  t.span = -1.0;
  t.rows = 12;
  t.origin = "kept out";
  t.secret = 8.0;
  const Toy b = read(written(t).dump());
  EXPECT_EQ(b.gain, t.gain);
  EXPECT_EQ(b.count, -7);
  EXPECT_TRUE(b.flag);
  EXPECT_EQ(b.label, t.label);
  EXPECT_EQ(b.weights, t.weights);
  EXPECT_EQ(b.limit, 2.5);
  EXPECT_EQ(b.span, -1.0);
  EXPECT_EQ(b.rows, 12U);
  EXPECT_EQ(b.origin, "");   // write-only
  EXPECT_EQ(b.secret, 0.0);  // no key
}

TEST(JsonFields, OlderVersionsOptionalKeysAndInformativeFigures) {
  const std::string v1 = R"({"control": {"form": "pid", "k": 4, "inner": {"count": 1}},
                             "flag": true, "label": "old", "notes": {"rows": "many"}})";
  const Toy t = read(v1, 1);
  EXPECT_EQ(t.gain, 4.0);  // at control.k before version 2
  EXPECT_EQ(t.span, 8.0);  // absent: 2 gain, from the gain read before
  EXPECT_TRUE(std::isinf(t.limit));
  EXPECT_TRUE(t.weights.empty());
  EXPECT_EQ(t.rows, 0U);  // informative of another type: ignored
  EXPECT_EQ(refusal(v1, 2), "control.gain: toy.json: field 'control.gain': missing field");
}

TEST(JsonFields, RefusesNamingTheKeyPathAndWhatWasExpected) {
  const std::string good = written(Toy{}).dump();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  auto where = [](const std::string& r) { return r.substr(0, r.find(':')); };
  EXPECT_EQ(where(refusal(with("\"count\":3", "\"count\":3.5"))), "control.inner.count");
  EXPECT_NE(refusal(with("\"count\":3", "\"count\":30000000000")).find("found 30000000000"),
            std::string::npos);
  EXPECT_EQ(where(refusal(with("\"flag\":false", "\"flag\":0"))), "flag");
  EXPECT_NE(refusal(with("\"label\":\"toy\"", "\"label\":1")).find("expected a string"),
            std::string::npos);
  EXPECT_EQ(where(refusal(with("\"inner\":{\"count\":3}", "\"inner\":[]"))), "control.inner");
  EXPECT_EQ(where(refusal(with("\"form\":\"pid\"", "\"form\":\"mpc\""))), "control.form");
  EXPECT_EQ(where(refusal(with("\"span\":0.0", "\"span\":\"wide\""))), "control.span");
  EXPECT_EQ(where(refusal(with("\"notes\":null", "\"extra\":{\"form\":\"list\"}"))),
            "extra.weights");
  EXPECT_EQ(where(refusal(with("\"notes\":null", "\"extra\":{\"weights\":[1]}"))), "extra.form");
  EXPECT_EQ(refusal(with("\"notes\":null", "\"notes\":7")), "loaded");  // informative block
}

// A block whose keys depend on a kind (json_if), a list of integers, a note, and a record.
struct Net {
  bool recurrent = true;
  std::vector<int> layers = {8, 4};
  std::string gate = "sigmoid";  // only a recurrent net has it
  int epochs = 0;
  double lr = 1e-4;
  [[nodiscard]] static auto fields() {
    const auto recurrent = [](const Net& n) { return n.recurrent; };
    return field_list<Net>(
        "Net", RangeNotation::kInterval, field("recurrent", &Net::recurrent, "", ""),
        field("layers", &Net::layers, "", "").json("arch.layers"),
        field("gate", &Net::gate, "", "").json("arch.gate").json_if(recurrent),
        field("epochs", &Net::epochs, "", "").json("record.epochs"),
        field("lr", &Net::lr, "", "").json("record.lr_<unit>", JsonUse::kWriteOnly));
  }
};

const std::vector<json::FixedKey> kNetKeys = {{"arch.type", "net"},
                                              {"arch.output", "last step", true}};

TEST(JsonFields, KindDependentKeysIntegerListsAndNotes) {
  Net n;
  Json j;
  json::write_fields(n, j, kNetKeys);
  // The fixed key first, the note last in its block; the gate because the net is recurrent.
  EXPECT_EQ(j.dump(),
            R"({"arch":{"type":"net","layers":[8,4],"gate":"sigmoid","output":"last step"},)"
            R"("record":{"epochs":0,"lr_<unit>":0.0001}})");
  n.recurrent = false;
  Json k;
  json::write_fields(n, k, kNetKeys);
  EXPECT_FALSE(k["arch"].contains("gate"));  // not this kind's key

  // Reading: the gate only for a recurrent net (the kind is set before), the note unchecked.
  const FieldReader r("net.json");
  Net back;
  back.layers.clear();
  back.gate = "none";
  j["arch"]["output"] = "anything";
  json::read_fields(r, j, back, 0, kNetKeys);
  EXPECT_EQ(back.layers, (std::vector<int>{8, 4}));
  EXPECT_EQ(back.gate, "sigmoid");
  Net flat;
  flat.recurrent = false;
  json::read_fields(r, j, flat, 0, kNetKeys);
  EXPECT_EQ(flat.gate, "sigmoid");  // not read: its own value
  Json no_gate = j;
  no_gate["arch"].erase("gate");
  EXPECT_NO_THROW(json::read_fields(r, no_gate, flat, 0, kNetKeys));
  auto refused = [&](const Json& doc) {
    Net x;
    try {
      json::read_fields(r, doc, x, 0, kNetKeys);
    } catch (const ModelError& e) {
      EXPECT_EQ(e.file(), "net.json");
      return e.field() + ": " + e.what();
    }
    return std::string("loaded");
  };
  EXPECT_EQ(refused(no_gate), "arch.gate: net.json: field 'arch.gate': missing field");
  Json bad = j;
  bad["arch"]["layers"] = {8, 2.5};
  EXPECT_EQ(refused(bad),
            "arch.layers[1]: net.json: field 'arch.layers[1]': expected an integer, found 2.5");
  bad["arch"]["layers"] = "8";
  EXPECT_EQ(refused(bad),
            "arch.layers: net.json: field 'arch.layers': expected an array, found string");
  bad = j;
  bad["arch"]["type"] = "mlp";
  EXPECT_EQ(refused(bad), "arch.type: net.json: field 'arch.type': expected \"net\", got \"mlp\"");
}

TEST(JsonFields, FixedKeysAloneAndTextRecords) {
  Json j;
  json::write_fixed_keys(j, {{"arch.note", "y = a x", true}, {"arch.type", "linear"}});
  EXPECT_EQ(j.dump(), R"({"arch":{"type":"linear","note":"y = a x"}})");
  const FieldReader r("lin.json");
  const std::vector<json::FixedKey> linear = {{"arch.type", "linear"}, {"arch.note", "?", true}};
  EXPECT_NO_THROW(json::check_fixed_keys(r, j, linear));
  try {
    json::check_fixed_keys(r, Json::parse(R"({"weights": []})"), linear);
    ADD_FAILURE() << "no architecture accepted";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.field(), "arch");
  }
  // The record: text, 6 significant digits for fractions, the unit in place of "<unit>".
  Net n;
  n.epochs = 0;
  n.lr = 2.0 / 3.0;
  Json doc;
  json::write_fields(n, doc);
  doc["record"]["done"] = true;
  doc["record"]["source"] = "keras";
  const auto rec = json::text_record(doc["record"], "mm");
  const std::vector<std::pair<std::string, std::string>> want = {
      {"epochs", "0"}, {"lr_mm", "0.666667"}, {"done", "true"}, {"source", "keras"}};
  EXPECT_EQ(rec, want);
  EXPECT_EQ(json::text_record(doc["record"], "")[1].first, "lr");
  EXPECT_TRUE(json::text_record(Json(), "mm").empty());
}

}  // namespace
}  // namespace pamctl
