// The one writer and reader of a field list's JSON keys (src/core/internal/pamctl/
// json_fields.hpp) on a toy struct holding every kind of key: each JsonUse, a key of an older
// version, a computed default, a fixed key, a two-level block and each supported type. The
// plant file's own checks are tests/controllers/test_plant_file.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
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

}  // namespace
}  // namespace pamctl
