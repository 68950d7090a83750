// The checks every command makes before any work (docs/errors.md, "Options"): one wording for
// a missing input file, unknown names with the valid ones and the nearest, settings refused
// under the option that set them, unknown options with the nearest known one.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <pamctl/names.hpp>

#include "tool.hpp"

namespace pamctl::tool {

const CLI::Validator& whole_number() {
  static const CLI::Validator v(
      [](std::string& text) {
        const bool digits = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
          return std::isdigit(static_cast<unsigned char>(c)) != 0;
        });
        return digits ? std::string() : "expected a whole number >= 0, found '" + text + "'";
      },
      "");
  return v;
}

std::pair<std::string, int> parse_serial_driver(const std::string& spec) {
  const std::size_t comma = spec.find(',');
  const std::string device = spec.substr(0, comma);
  if (device.empty())
    throw UsageError(
        "--driver serial:DEVICE[,baud=N]: the device is missing (e.g. serial:/dev/ttyACM0)");
  if (comma == std::string::npos) return {device, 0};
  const std::string option = spec.substr(comma + 1);
  if (option.rfind("baud=", 0) != 0)
    throw UsageError("--driver serial:" + spec + ": expected ',baud=N' after the device, found '" +
                     option + "'");
  char* end = nullptr;
  const long baud = std::strtol(option.c_str() + 5, &end, 10);
  if (end == option.c_str() + 5 || *end != '\0' || baud <= 0 || baud > 4000000)
    throw UsageError("--driver serial:" + spec + ": baud must be a whole number of bit/s, found '" +
                     option.substr(5) + "'");
  return {device, static_cast<int>(baud)};
}

void check_input_file(const char* option, const std::string& path) {
  const std::string what = std::string(option) + " '" + path + "'";
  struct stat st {};
  if (path.empty()) throw UsageError(std::string(option) + ": the path is empty; expected a file");
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw UsageError(what + ": no such file");
    throw UsageError(what + ": cannot be read: " + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw UsageError(what + ": is a folder; expected a file");
  if (::access(path.c_str(), R_OK) != 0)
    throw UsageError(what + ": cannot be read: " + std::strerror(errno));
}

std::string found_columns(const std::string& message, bool with_expectation) {
  const auto at = message.find("found the column");
  if (at == std::string::npos) return {};
  const auto end = with_expectation ? std::string::npos : message.find("; expected", at);
  return "; " + message.substr(at, end == std::string::npos ? end : end - at);
}

std::string nearest_found_column(const std::string& message) {
  const std::string open = "(found '";
  const auto at = message.find(open);
  const auto end = at == std::string::npos ? at : message.find("': did you mean", at);
  if (end == std::string::npos) return {};
  return message.substr(at + open.size(), end - at - open.size());
}

void check_reference_option(const char* option, const std::string& spec) {
  const std::vector<std::string> names = {"step", "triangle", "sine", "random", "smooth-random"};
  if (std::find(names.begin(), names.end(), spec) != names.end()) return;
  if (spec.empty()) return check_input_file(option, spec);
  struct stat st {};
  if (::stat(spec.c_str(), &st) == 0) return check_input_file(option, spec);
  if (!nearest_name(spec, names).empty()) {
    std::vector<std::string> valid = names;
    valid.push_back("a CSV file (time_s,reference_mm)");
    refuse_name(option, spec, valid);
  }
  throw UsageError(std::string(option) + " '" + spec + "': no such file; expected " +
                   join_names(names, ", ") + " or a CSV file (time_s,reference_mm)");
}

void refuse_name(const char* option, const std::string& value,
                 const std::vector<std::string>& valid) {
  throw UsageError(std::string(option) + ": expected " + join_names(valid) + ", found '" + value +
                   "'" + did_you_mean(value, valid));
}

void validate_options(const std::function<void()>& validate,
                      std::initializer_list<std::pair<const char*, const char*>> options) {
  try {
    validate();
  } catch (const ConfigError& e) {
    for (const auto& [field, option] : options)
      if (e.field() == field) throw UsageError(std::string(option) + ": " + e.what());
    throw;
  }
}

namespace {

std::string number_text(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void check_option_range(const char* option, double value, double lo, double hi, const char* unit) {
  if (std::isfinite(value) && value >= lo && value <= hi) return;
  throw UsageError(std::string(option) + ": expected " + number_text(lo) + " ... " +
                   number_text(hi) + (*unit ? " " : "") + unit + ", found " + number_text(value));
}

namespace {

// The long and short names of the options of `app` and of its option groups.
void option_names(const CLI::App& app, std::vector<std::string>& out) {
  for (const CLI::Option* o : app.get_options()) {
    for (const auto& n : o->get_lnames()) out.push_back("--" + n);
    for (const auto& n : o->get_snames()) out.push_back("-" + n);
  }
  for (const CLI::App* g :
       app.get_subcommands([](const CLI::App* a) { return a->get_name().empty(); }))
    option_names(*g, out);
}

// The subcommand the user was in (the deepest one parsed) and its words ("train", "node rig").
const CLI::App* current_command(const CLI::App& app, std::string& words) {
  const CLI::App* at = &app;
  for (;;) {
    const auto parsed = at->get_subcommands();
    const auto named = std::find_if(parsed.begin(), parsed.end(),
                                    [](const CLI::App* a) { return !a->get_name().empty(); });
    if (named == parsed.end()) return at;
    at = *named;
    words += (words.empty() ? "" : " ") + at->get_name();
  }
}

std::string see_help(const std::string& words) {
  return " (see pamctl" + (words.empty() ? std::string() : " " + words) + " --help)";
}

}  // namespace

std::string explain_unexpected_arguments(const CLI::App& app, const std::string& message) {
  std::string words;
  const CLI::App* at = current_command(app, words);
  std::vector<std::string> options, commands;
  option_names(*at, options);
  for (const CLI::App* s :
       at->get_subcommands([](const CLI::App* a) { return !a->get_name().empty(); }))
    commands.push_back(s->get_name());
  std::string unknown_options, hints;
  for (const std::string& arg : app.remaining(true)) {
    // "--lrr=0.1": the name is the part before '='.
    const std::string name = arg.substr(0, arg.find('='));
    const bool is_option = name.size() > 1 && name[0] == '-' &&
                           !(std::isdigit(static_cast<unsigned char>(name[1])) || name[1] == '.');
    if (is_option) unknown_options += (unknown_options.empty() ? "" : ", ") + name;
    const std::string best = nearest_name(name, is_option ? options : commands);
    if (!best.empty()) hints += "; " + name + ": did you mean " + best + "?";
  }
  const std::string where = words.empty() ? std::string() : words + ": ";
  if (unknown_options.empty()) return where + message + hints + see_help(words);
  return where + "unknown option" + (unknown_options.find(',') != std::string::npos ? "s " : " ") +
         unknown_options + hints + see_help(words);
}

std::string explain_conversion_error(const CLI::App& app, const std::string& message) {
  // CLI11: "Could not convert: --epochs = abc"
  const std::string prefix = "Could not convert: ";
  const auto eq = message.find(" = ");
  std::string words;
  const CLI::App* at = current_command(app, words);
  if (message.rfind(prefix, 0) != 0 || eq == std::string::npos) return message + see_help(words);
  const std::string name = message.substr(prefix.size(), eq - prefix.size());
  const std::string value = message.substr(eq + 3);
  std::string expected = "a value of the option's type";
  std::vector<const CLI::App*> apps = {at};
  for (const CLI::App* g :
       at->get_subcommands([](const CLI::App* a) { return a->get_name().empty(); }))
    apps.push_back(g);
  for (const CLI::App* a : apps)
    for (const CLI::Option* o : a->get_options()) {
      if (!o->check_name(name)) continue;
      const std::string type = o->get_type_name();
      if (type.find("UINT") != std::string::npos)
        expected = "a whole number >= 0";
      else if (type.find("INT") != std::string::npos)
        expected = "a whole number";
      else if (type.find("FLOAT") != std::string::npos)
        expected = "a number";
    }
  return name + ": expected " + expected + ", found '" + value + "'" + see_help(words);
}

}  // namespace pamctl::tool
