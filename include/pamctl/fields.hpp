#pragma once
/// @file
/// One list of fields per settings struct. A struct declares each field once, in
/// `[[nodiscard]] static auto fields()`: its name, member pointer, unit, help text and allowed
/// range (closed or open ends, constant or taken from other fields, infinity allowed or not, or
/// a predicate for the odd cases). That list drives the struct's validate() (validate_fields();
/// validate_file_fields() for a struct kept in a file, errors naming the file and key path),
/// the Python bindings (bindings/python/src/common.hpp, def_fields()), the tests that check
/// every range at both ends (tests/core/test_fields.cpp) and, for a struct kept in a file, its
/// JSON: key paths (`.json("regulator.fill_lag_s")`, `.json_if(pred)`: one kind's key), walked by
/// one writer and one reader (pamctl/json_fields.hpp; plant and model files). Standard library.
///
/// @code
/// struct Gains {
///   double kp = 1.0;
///   [[nodiscard]] static auto fields() {
///     return field_list<Gains>("Gains", RangeNotation::kEllipsis,
///                              field("kp", &Gains::kp, "kPa/mm", "proportional gain").min(0));
///   }
///   void validate() const { validate_fields(*this); }  // "setting 'Gains.kp': got -1, ..."
/// };
/// @endcode

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <pamctl/error.hpp>

namespace pamctl {

/// How validate() messages write a field's allowed range. Each struct keeps the notation its
/// users (and their scripts matching messages) already know; the range itself is data.
enum class RangeNotation {
  kInequality,  ///< "got 0, expected 0.1 <= rate_hz <= 1000 Hz"
  kEllipsis,    ///< "got 1, expected 2 ... 200 ticks"; open ends as "0 < dt_s <= 10 s"
  kInterval,    ///< "expected (0, 1], found 0"; whole-number fields as "1..64"
};

/// One end of a field's allowed range: none, closed or open, at a constant or at a value
/// computed from the struct (another field: `max_kpa > min_kpa`).
template <class S>
struct Bound {
  /// Whether the end exists and whether it belongs to the range.
  enum class Kind { kNone, kClosed, kOpen };
  Kind kind = Kind::kNone;           ///< kNone: unbounded on this side
  double value = 0.0;                ///< the bound, unless `of` is set
  double (*of)(const S&) = nullptr;  ///< a bound that depends on other fields
  const char* label = nullptr;       ///< how messages name `of` ("min_kpa"); null: its value

  /// The bound for the settings `s`.
  [[nodiscard]] double at(const S& s) const { return of != nullptr ? of(s) : value; }
};

/// How a field with a JSON key (Field::json()) is written to and read from a file by the
/// generic writer and reader (src/core/internal/pamctl/json_fields.hpp). A field "holds a
/// value" unless it is a non-finite number, a zero count or an empty string or list.
enum class JsonUse {
  kRequired,     ///< always written; a file must have it (in a block the file has)
  kOptional,     ///< written when it holds a value; absent: Field::json_absent, else unchanged
  kInformative,  ///< as kOptional, but a value of another type (or a block that is no
                 ///< object) is ignored on reading: figures a file carries for the reader
  kWriteOnly,    ///< written when it holds a value, never read (the reader sets it)
  kOpensBlock,   ///< required, and its block is optional: the block is written only when this
                 ///< field holds a value and read (every field in it required) when present
};

/// One field of a settings struct `S` of type `T`. Range builders (min, above, max, below, ...)
/// apply to arithmetic fields; every other field (bools, enums, strings, vectors, nested
/// structs) is listed for its name and help only, and a nested struct with a validate() of its
/// own is validated with the parent.
template <class S, class T>
struct Field {
  using Struct = S;                ///< the settings struct
  using Type = T;                  ///< the member's type
  const char* name;                ///< the member's name (also its Python attribute)
  T S::*member;                    ///< pointer to the member
  const char* unit;                ///< unit shown after the range ("Hz"), "" for none
  const char* help;                ///< one line for docstrings
  Bound<S> lo;                     ///< lower end of the allowed range
  Bound<S> hi;                     ///< upper end of the allowed range
  bool infinity_ok = false;        ///< +-inf are allowed where the bounds allow them
  bool (*ok)(const S&) = nullptr;  ///< an odd-case predicate, checked instead of the range
  bool any_value_ok = false;     ///< any_value(): any value, NaN included (a figure; not validated)
  const char* expect = nullptr;  ///< what `ok` expects, in messages instead of the range
  /// The field's key path in the struct's file ("regulator.fill_lag_s": key fill_lag_s of the
  /// object regulator); null: not in the file.
  const char* json_key = nullptr;
  JsonUse json_use = JsonUse::kRequired;  ///< how the file holds it
  /// Files of a version below `json_since` hold the field at `json_old` instead (null: not at
  /// all, the member keeps its value); 0: every version holds it at json_key.
  int json_since = 0;
  const char* json_old = nullptr;
  T (*json_absent)(const S&) = nullptr;  ///< kOptional and absent: this, from fields read before
  /// The key is in the file only when this holds for the struct (on the fields read before
  /// it): a key that depends on the kind, as an LSTM's recurrent activation; null: always.
  bool (*json_present)(const S&) = nullptr;

  /// value >= v.
  [[nodiscard]] Field min(double v) const { return with_lo(Bound<S>::Kind::kClosed, v); }
  /// value > v.
  [[nodiscard]] Field above(double v) const { return with_lo(Bound<S>::Kind::kOpen, v); }
  /// value <= v.
  [[nodiscard]] Field max(double v) const { return with_hi(Bound<S>::Kind::kClosed, v); }
  /// value < v.
  [[nodiscard]] Field below(double v) const { return with_hi(Bound<S>::Kind::kOpen, v); }
  /// value > of(s), named `label` in messages.
  [[nodiscard]] Field above(double (*of)(const S&), const char* label) const {
    Field f = *this;
    f.lo = {Bound<S>::Kind::kOpen, 0.0, of, label};
    return f;
  }
  /// value < of(s), named `label` in messages.
  [[nodiscard]] Field below(double (*of)(const S&), const char* label) const {
    Field f = *this;
    f.hi = {Bound<S>::Kind::kOpen, 0.0, of, label};
    return f;
  }
  /// value >= of(s) (label null: messages show the bound's value).
  [[nodiscard]] Field min(double (*of)(const S&), const char* label) const {
    Field f = *this;
    f.lo = {Bound<S>::Kind::kClosed, 0.0, of, label};
    return f;
  }
  /// value <= of(s) (label null: messages show the bound's value).
  [[nodiscard]] Field max(double (*of)(const S&), const char* label) const {
    Field f = *this;
    f.hi = {Bound<S>::Kind::kClosed, 0.0, of, label};
    return f;
  }
  /// +-inf pass where the bounds allow them (messages add "(inf: no limit)").
  [[nodiscard]] Field infinity_allowed() const {
    Field f = *this;
    f.infinity_ok = true;
    return f;
  }
  /// The odd cases: `pred(s)` must hold (no range check); messages say `what`.
  [[nodiscard]] Field check(bool (*pred)(const S&), const char* what) const {
    Field f = *this;
    f.ok = pred;
    f.expect = what;
    return f;
  }
  /// Any value, NaN included ("not measured"): a figure the struct carries, not a setting;
  /// validation passes it by.
  [[nodiscard]] Field any_value() const {
    Field f = *this;
    f.any_value_ok = true;
    return f;
  }
  /// Written to and read from the struct's file at the key path `key` ("regulator.fill_lag_s").
  [[nodiscard]] Field json(const char* key, JsonUse use = JsonUse::kRequired) const {
    Field f = *this;
    f.json_key = key;
    f.json_use = use;
    return f;
  }
  /// Files of a version below `since` hold the field at `old_key` (null: not at all).
  [[nodiscard]] Field json_before(int since, const char* old_key) const {
    Field f = *this;
    f.json_since = since;
    f.json_old = old_key;
    return f;
  }
  /// A kOptional field a file does not hold is set to `absent(s)` (`s` holding the fields
  /// listed before it).
  [[nodiscard]] Field json_default(T (*absent)(const S&)) const {
    Field f = *this;
    f.json_absent = absent;
    return f;
  }
  /// The key is written and read only when `present(s)` holds (`s` holding the fields listed
  /// before it): `recurrent_activation` of an LSTM, not of an MLP. When it does not, the
  /// member keeps its value.
  [[nodiscard]] Field json_if(bool (*present)(const S&)) const {
    Field f = *this;
    f.json_present = present;
    return f;
  }
  /// Whether the struct `s` has this field in its file (a key, and json_if() holds).
  [[nodiscard]] bool json_in(const S& s) const {
    return json_key != nullptr && (json_present == nullptr || json_present(s));
  }
  /// The key path the field has in a file of format version `version` (null: none).
  [[nodiscard]] const char* json_key_in(int version) const {
    return version < json_since ? json_old : json_key;
  }
  /// True if the field has a range or a predicate to check.
  [[nodiscard]] bool checked() const {
    if (any_value_ok) return false;
    return ok != nullptr || lo.kind != Bound<S>::Kind::kNone || hi.kind != Bound<S>::Kind::kNone ||
           !infinity_ok;
  }

 private:
  Field with_lo(typename Bound<S>::Kind k, double v) const {
    Field f = *this;
    f.lo = {k, v, nullptr, nullptr};
    return f;
  }
  Field with_hi(typename Bound<S>::Kind k, double v) const {
    Field f = *this;
    f.hi = {k, v, nullptr, nullptr};
    return f;
  }
};

/// A field of `S` with no range yet (arithmetic fields must be finite until a builder says
/// otherwise).
template <class S, class T>
[[nodiscard]] Field<S, T> field(const char* name, T S::*member, const char* unit,
                                const char* help) {
  Field<S, T> f{};  // every other member at its default
  f.name = name;
  f.member = member;
  f.unit = unit;
  f.help = help;
  return f;
}

/// The fields of a settings struct, in declaration order, with the name messages give it.
template <class S, class... T>
struct FieldList {
  const char* struct_name;          ///< "ClosedLoopSettings": messages say "Struct.field"
  RangeNotation notation;           ///< how messages write ranges
  std::tuple<Field<S, T>...> list;  ///< the fields

  /// Calls `f(field)` for every field, in order.
  template <class F>
  void for_each(F&& f) const {
    std::apply([&f](const auto&... x) { (f(x), ...); }, list);
  }
  /// The number of fields.
  [[nodiscard]] static constexpr std::size_t size() { return sizeof...(T); }
};

/// Builds the field list of `S` (type deduction spares writing each field's type).
template <class S, class... T>
[[nodiscard]] FieldList<S, T...> field_list(const char* struct_name, RangeNotation notation,
                                            Field<S, T>... fields) {
  return FieldList<S, T...>{struct_name, notation, std::tuple<Field<S, T>...>(fields...)};
}

/// How a message words a range. The defaults are a settings struct's ("0.1 <= rate_hz <= 1000
/// Hz"); a file's messages name the key already, so they say "value", write an infinity as the
/// absent key it is there, and show the value of a bound taken from another key
/// ("length.lag_s (0.05) <= value <= 1000 s").
struct RangeWording {
  const char* value = nullptr;               ///< the range's variable; null: the field's name
  const char* infinity = "(inf: no limit)";  ///< the note of a field that allows infinity
  bool bound_values = false;                 ///< "label (value)" for bounds from other fields
};

namespace fields_detail {

template <class T, class = void>
struct has_validate : std::false_type {};
template <class T>
struct has_validate<T, std::void_t<decltype(std::declval<const T&>().validate())>>
    : std::true_type {};

template <class T>
inline constexpr bool kRanged = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;

/// A number as messages show it: whole numbers without a fraction, "nan", "inf".
inline std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

template <class S>
std::string bound_text(const Bound<S>& b, const S& s, const RangeWording& w) {
  if (b.label == nullptr) return number(b.at(s));
  return w.bound_values ? std::string(b.label) + " (" + number(b.at(s)) + ")" : b.label;
}

template <class S, class T>
std::string range_text(const Field<S, T>& f, const S& s, RangeNotation notation,
                       const RangeWording& w = {}) {
  const char* name = w.value != nullptr ? w.value : f.name;
  using Kind = typename Bound<S>::Kind;
  const bool has_lo = f.lo.kind != Kind::kNone;
  const bool has_hi = f.hi.kind != Kind::kNone;
  const bool lo_open = f.lo.kind == Kind::kOpen;
  const bool hi_open = f.hi.kind == Kind::kOpen;
  std::string r;
  if (!has_lo && !has_hi) {
    r = "a finite value";
  } else if (has_lo && has_hi) {
    const std::string lo = bound_text(f.lo, s, w);
    const std::string hi = bound_text(f.hi, s, w);
    if (notation == RangeNotation::kInterval && std::is_integral_v<T> && !lo_open && !hi_open)
      r = lo + ".." + hi;
    else if (notation == RangeNotation::kInterval)
      r = std::string(lo_open ? "(" : "[") + lo + ", " + hi + (hi_open ? ")" : "]");
    else if (notation == RangeNotation::kEllipsis && !lo_open && !hi_open)
      r = lo + " ... " + hi;
    else
      r = lo + (lo_open ? " < " : " <= ") + name + (hi_open ? " < " : " <= ") + hi;
  } else {
    const std::string lhs = notation == RangeNotation::kInequality ? name + std::string(" ") : "";
    r = lhs + (has_lo ? (lo_open ? "> " : ">= ") + bound_text(f.lo, s, w)
                      : (hi_open ? "< " : "<= ") + bound_text(f.hi, s, w));
  }
  if (f.unit[0] != '\0' && (has_lo || has_hi)) r += std::string(" ") + f.unit;
  if (f.infinity_ok) r += std::string(" ") + w.infinity;
  return r;
}

template <class S, class T>
bool in_range(const Field<S, T>& f, const S& s, double v) {
  using Kind = typename Bound<S>::Kind;
  if (std::isnan(v) || (std::isinf(v) && !f.infinity_ok)) return false;
  const double lo = f.lo.at(s);
  const double hi = f.hi.at(s);
  if (f.lo.kind == Kind::kClosed && !(v >= lo)) return false;
  if (f.lo.kind == Kind::kOpen && !(v > lo)) return false;
  if (f.hi.kind == Kind::kClosed && !(v <= hi)) return false;
  if (f.hi.kind == Kind::kOpen && !(v < hi)) return false;
  return true;
}

}  // namespace fields_detail

/// The message validate() gives for `f` holding `value` (the field's range, or the predicate's
/// expectation), without the "setting 'Struct.field': " that ConfigError adds.
template <class S, class T>
[[nodiscard]] std::string out_of_range_text(const Field<S, T>& f, const S& s, double value,
                                            RangeNotation notation,
                                            const RangeWording& wording = {}) {
  const std::string expected = f.expect != nullptr
                                   ? std::string(f.expect)
                                   : fields_detail::range_text(f, s, notation, wording);
  const std::string shown = std::is_integral_v<T> ? std::to_string(static_cast<long long>(value))
                                                  : fields_detail::number(value);
  if (notation == RangeNotation::kInterval) return "expected " + expected + ", found " + shown;
  return "got " + shown + ", expected " + expected;
}

namespace fields_detail {

/// Checks every listed field of `s` in order: an arithmetic field (unless any_value()) against
/// its range or predicate, calling `bad(field, value)` (which throws) for one out of range; a
/// nested struct with its own validate() too if `nested`.
template <class S, class Bad>
void check_fields(const S& s, bool nested, Bad&& bad) {
  S::fields().for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    const T& v = s.*(f.member);
    if constexpr (kRanged<T>) {
      if (f.any_value_ok) return;
      const double x = static_cast<double>(v);
      if (!(f.ok != nullptr ? f.ok(s) : in_range(f, s, x))) bad(f, x);
    } else if constexpr (has_validate<T>::value) {
      if (nested) v.validate();
    }
  });
}

}  // namespace fields_detail

/// Checks every listed field of `s` in order: an arithmetic field (unless any_value()) against its
/// range (and predicate), a nested struct with its own validate(). Throws
/// ConfigError("Struct.field", message naming the value and the allowed range) for the first field
/// out of range.
template <class S>
void validate_fields(const S& s) {
  const auto list = S::fields();
  fields_detail::check_fields(s, true, [&](const auto& f, double x) {
    throw ConfigError(std::string(list.struct_name) + "." + f.name,
                      out_of_range_text(f, s, x, list.notation));
  });
}

/// validate_fields() for a struct kept in a file (the plant file): throws ModelError(`file`,
/// the field's key path there (its name if it has none), "got 0, expected 0 < value <= 100
/// s") for the first field out of range, worded for the file (RangeWording: an optional key
/// that allows infinity says "(absent: no limit)"). Nested structs are the reader's.
template <class S>
void validate_file_fields(const S& s, const std::string& file) {
  const auto list = S::fields();
  fields_detail::check_fields(s, false, [&](const auto& f, double x) {
    RangeWording wording{"value", "(inf: no limit)", true};
    if (f.json_use == JsonUse::kOptional) wording.infinity = "(absent: no limit)";
    throw ModelError(file, f.json_key != nullptr ? f.json_key : f.name,
                     out_of_range_text(f, s, x, list.notation, wording));
  });
}

/// The names of the fields of `S`, in order (Python's `Struct.field_names()`).
template <class S>
[[nodiscard]] std::vector<std::string> field_names() {
  std::vector<std::string> names;
  S::fields().for_each([&names](const auto& f) { names.emplace_back(f.name); });
  return names;
}

/// Copies every field of `from` into the field of `to` with the same name and type (a settings
/// struct into the options of the kernel it configures, e.g. TrainSettings into
/// nn::TrainOptions, written once). Returns the number of fields copied.
template <class From, class To>
std::size_t copy_same_fields(const From& from, To& to) {
  std::size_t copied = 0;
  const auto to_list = To::fields();
  From::fields().for_each([&](const auto& f) {
    to_list.for_each([&](const auto& g) {
      using F = typename std::decay_t<decltype(f)>::Type;
      using G = typename std::decay_t<decltype(g)>::Type;
      if constexpr (std::is_same_v<F, G>) {
        if (std::string_view(f.name) == g.name) {
          to.*(g.member) = from.*(f.member);
          ++copied;
        }
      }
    });
  });
  return copied;
}

/// One line describing a field: its help and, for a checked arithmetic field, its allowed
/// range ("loop rate; 0.1 <= rate_hz <= 1000 Hz"), for docstrings.
template <class S, class T>
[[nodiscard]] std::string field_doc(const Field<S, T>& f, RangeNotation notation) {
  std::string d = f.help;
  if constexpr (fields_detail::kRanged<T>) {
    if (f.checked()) {
      const S defaults{};
      d += std::string(d.empty() ? "" : "; ") + "allowed: " +
           (f.expect != nullptr ? std::string(f.expect)
                                : fields_detail::range_text(f, defaults, notation));
    }
  }
  return d;
}

}  // namespace pamctl
