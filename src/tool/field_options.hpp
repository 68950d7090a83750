#pragma once
/// @file
/// Options of the tool that set a field of a settings struct, made from the struct's field list
/// (pamctl/fields.hpp): the help text, unit, allowed range and default come from the list, and
/// each option is recorded beside its field, so that validate()'s ConfigError("Struct.field")
/// is reported naming the option ("--horizon: setting 'MpcSettings.horizon': got 1, expected
/// 2 ... 200 ticks") without a hand-written table of field and option names.
///
/// @code
/// FieldOptions opts;
/// opts.add(cmd, "--horizon", ms, &MpcSettings::horizon);   // ms: the settings the run uses
/// ...                                                      // after the parse:
/// opts.validate(ms);                                       // UsageError "--horizon: ..."
/// @endcode

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <typeinfo>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <pamctl/error.hpp>
#include <pamctl/fields.hpp>

#include "tool.hpp"

namespace pamctl::tool {

/// The field of `S` whose member is `member`; std::logic_error if the list has none (a
/// programming error: the option names a member the list forgot).
template <class S, class T>
Field<S, T> find_field(T S::*member) {
  const Field<S, T>* found = nullptr;
  const auto list = S::fields();
  list.for_each([&](const auto& f) {
    if constexpr (std::is_same_v<typename std::decay_t<decltype(f)>::Type, T>)
      if (f.member == member) found = &f;
  });
  if (found == nullptr)
    throw std::logic_error(std::string(list.struct_name) + ": member not in its field list");
  return *found;  // a copy: `list` ends here
}

/// "Struct.field", the name ConfigError::field() gives the field `member` of `S`.
template <class S, class T>
std::string field_key(T S::*member) {
  return std::string(S::fields().struct_name) + "." + find_field(member).name;
}

/// The help of an option setting `f`: its help, its unit in brackets and, for a checked
/// number, the allowed range ("N: prediction and control horizon [ticks], 2 ... 200 ticks"),
/// then `note` (what the option adds: "default: none; a step becomes a ramp").
template <class S, class T>
std::string field_option_help(const Field<S, T>& f, const std::string& note = "") {
  std::string h = f.help;
  if (!h.empty() && h.back() == '.') h.pop_back();  // a docstring's sentence, a clause here
  if (f.unit[0] != '\0') h += std::string(" [") + f.unit + "]";
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    using Kind = typename Bound<S>::Kind;
    const bool bounded = f.lo.kind != Kind::kNone || f.hi.kind != Kind::kNone;
    if (f.expect != nullptr)
      h += std::string(", ") + f.expect;
    else if (bounded)
      h += ", " + fields_detail::range_text(f, S{}, S::fields().notation);
  }
  if (!note.empty()) h += "; " + note;
  return h;
}

/// The options of one command that set settings fields, with the field each sets.
class FieldOptions {
 public:
  /// Adds `option` to `app`, read into `settings.*member` (so `settings` must outlive the
  /// parse; its value before the parse is the default shown). Help from the field list
  /// (field_option_help), `note` appended. Scalars show their default (not a NaN, which
  /// stands for "not given"); a vector is read as a comma-separated list.
  template <class S, class T>
  CLI::Option* add(CLI::App* app, const std::string& option, S& settings, T S::*member,
                   const std::string& note = "") {
    const Field<S, T> f = find_field(member);
    CLI::Option* o = app->add_option(option, settings.*member, field_option_help(f, note));
    if constexpr (is_vector<T>::value) {
      o->delimiter(',');
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!std::isnan(settings.*member)) o->capture_default_str();  // NaN: "not given"
    } else {
      o->capture_default_str();
    }
    record<S>(member, option, o, &settings);
    return o;
  }

  /// Adds the flag `option`, which sets the boolean field `settings.*member` to `value` (false
  /// for a "--no-..." flag). Help: `help` when given, else the field's.
  template <class S>
  CLI::Option* add_flag(CLI::App* app, const std::string& option, S& settings, bool S::*member,
                        bool value, const std::string& help = "") {
    const Field<S, bool> f = find_field(member);
    CLI::Option* o = app->add_flag_callback(
        option, [&settings, member, value] { settings.*member = value; },
        help.empty() ? std::string(f.help) : help);
    record<S>(member, option, o, &settings);
    return o;
  }

  /// Records that `option` also sets the field `member` of `S` (a second struct the same
  /// value goes to, or a field set from the option through a conversion): its ConfigError is
  /// then reported naming `option`.
  template <class S, class T>
  void also(const std::string& option, T S::*member) {
    record<S>(member, option, nullptr, nullptr);
  }

  /// Records that `option` sets the setting `field` ("TrainSettings.init"): for a member a
  /// field list does not hold (a pointer, a callback), which the struct's validate() names.
  void also(const std::string& option, const std::string& field) {
    entries_.push_back({field, option, nullptr, nullptr, {}});
  }

  /// Copies into `to` the fields whose options were given on the command line, from the
  /// settings they were read into (`from`, the struct given to add()): for settings that start
  /// from a preset chosen by another option.
  template <class S>
  void apply_given(S& to) const {
    for (const Entry& e : entries_)
      if (e.type != nullptr && *e.type == typeid(S) && e.copy && e.option_ptr->count() > 0)
        e.copy(&to);
  }

  /// True if `option` (one added here) was given on the command line.
  bool given(const std::string& option) const {
    for (const Entry& e : entries_)
      if (e.option == option && e.option_ptr != nullptr) return e.option_ptr->count() > 0;
    return false;
  }

  /// The option that sets `field` ("MpcSettings.horizon"); nullptr if none does.
  const std::string* option_of(const std::string& field) const {
    for (const Entry& e : entries_)
      if (e.field == field) return &e.option;
    return nullptr;
  }

  /// Every (field, option) pair, in the order the options were added.
  std::vector<std::pair<std::string, std::string>> pairs() const {
    std::vector<std::pair<std::string, std::string>> out;
    for (const Entry& e : entries_) out.emplace_back(e.field, e.option);
    return out;
  }

  /// Runs `validate`; a ConfigError for a field one of the options sets becomes a UsageError
  /// that starts with the option ("--lr: setting 'TrainSettings.lr': ..."). Other errors pass
  /// unchanged.
  void validate_with(const std::function<void()>& validate) const {
    try {
      validate();
    } catch (const ConfigError& e) {
      if (const std::string* option = option_of(e.field()))
        throw UsageError(*option + ": " + e.what());
      throw;
    }
  }
  /// validate() of `s`, its errors named by option.
  template <class S>
  void validate(const S& s) const {
    validate_with([&s] { s.validate(); });
  }

 private:
  template <class T>
  struct is_vector : std::false_type {};
  template <class T, class A>
  struct is_vector<std::vector<T, A>> : std::true_type {};

  struct Entry {
    std::string field;                ///< "Struct.field"
    std::string option;               ///< "--horizon"
    CLI::Option* option_ptr;          ///< null for also()
    const std::type_info* type;       ///< the struct S
    std::function<void(void*)> copy;  ///< writes the parsed value into another S; empty: also()
  };

  template <class S, class T>
  void record(T S::*member, const std::string& option, CLI::Option* o, const S* from) {
    std::function<void(void*)> copy;
    if (from != nullptr)
      copy = [from, member](void* to) { static_cast<S*>(to)->*member = from->*member; };
    entries_.push_back({field_key(member), option, o, &typeid(S), std::move(copy)});
  }

  std::vector<Entry> entries_;
};

}  // namespace pamctl::tool
