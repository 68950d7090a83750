#include <pamctl/provenance.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <string_view>

#include "utf8.hpp"

namespace pamctl {
namespace {

using Json = nlohmann::ordered_json;

bool is_control(unsigned char c) { return c < 0x20 || c == 0x7f; }

// Printable UTF-8: valid, without control characters.
bool printable_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = detail::utf8_sequence_length(s, i);
    if (n == 0 || (n == 1 && is_control(static_cast<unsigned char>(s[i])))) return false;
    i += n;
  }
  return true;
}

bool bare_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
         std::string_view("_@%+=:,./-").find(c) != std::string_view::npos;
}

// A path as it can be stored in JSON and metadata: itself when printable UTF-8, else quoted.
std::string recordable_path(const std::string& path) {
  return printable_utf8(path) ? path : quote_shell_word(path);
}

std::string input_meta_value(const ProvenanceInput& in) {
  std::string v = quote_shell_word(in.path);
  if (!in.role.empty()) v += " role=" + quote_shell_word(in.role);
  if (in.bytes >= 0) v += " bytes=" + std::to_string(in.bytes);
  if (in.rows >= 0) v += " rows=" + std::to_string(in.rows);
  return v;
}

long long parse_count(const std::string& s) {
  if (s.empty() || s.size() > 18 ||
      !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoll(s);
}

ProvenanceInput input_from_meta_value(const std::string& value) {
  ProvenanceInput in;
  const std::vector<std::string> words = split_shell_words(value);
  if (words.empty()) {
    in.path = value;
    return in;
  }
  in.path = words.front();
  for (std::size_t i = 1; i < words.size(); ++i) {
    const std::size_t eq = words[i].find('=');
    const std::string key = words[i].substr(0, eq);
    const std::string val = eq == std::string::npos ? std::string() : words[i].substr(eq + 1);
    if (key == "role")
      in.role = val;
    else if (key == "bytes")
      in.bytes = parse_count(val);
    else if (key == "rows")
      in.rows = parse_count(val);
  }
  return in;
}

bool is_provenance_key(const std::string& k) {
  return k == meta_key::kVersion || k == meta_key::kCommand || k == meta_key::kInput ||
         k == meta_key::kCreated;
}

}  // namespace

bool Provenance::empty() const noexcept {
  return pamctl_version.empty() && command.empty() && inputs.empty() && created_utc.empty();
}

std::string quote_shell_word(const std::string& word) {
  if (!word.empty() && std::all_of(word.begin(), word.end(), bare_char)) return word;
  if (printable_utf8(word)) {
    std::string out = "'";
    for (const char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
  }
  // ANSI-C quoting: control characters and bytes of invalid UTF-8 as escapes.
  std::string out = "$'";
  char buf[8];
  for (std::size_t i = 0; i < word.size();) {
    const std::size_t n = detail::utf8_sequence_length(word, i);
    const auto c = static_cast<unsigned char>(word[i]);
    if (n > 1) {
      out.append(word, i, n);
      i += n;
      continue;
    }
    if (c == '\n')
      out += "\\n";
    else if (c == '\t')
      out += "\\t";
    else if (c == '\r')
      out += "\\r";
    else if (c == '\\' || c == '\'')
      out += std::string("\\") + static_cast<char>(c);
    else if (n == 0 || is_control(c)) {
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else
      out += static_cast<char>(c);
    ++i;
  }
  return out + "'";
}

std::string quote_command_line(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) {
    const std::string q = quote_shell_word(w);
    if (out.size() + 1 + q.size() > kMaxCommandBytes) return out + " ...";
    if (!out.empty()) out += ' ';
    out += q;
  }
  return out;
}

std::vector<std::string> split_shell_words(const std::string& text) {
  std::vector<std::string> words;
  std::size_t i = 0;
  const std::size_t n = text.size();
  auto hex = [](char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  while (i < n) {
    while (i < n && (text[i] == ' ' || text[i] == '\t')) ++i;
    if (i >= n) break;
    std::string w;
    while (i < n && text[i] != ' ' && text[i] != '\t') {
      if (text[i] == '\'') {  // '...': everything literal up to the next '
        const std::size_t end = text.find('\'', i + 1);
        if (end == std::string::npos) return {};  // unclosed: not ours
        w.append(text, i + 1, end - i - 1);
        i = end + 1;
      } else if (text[i] == '$' && i + 1 < n && text[i + 1] == '\'') {  // $'...' with escapes
        i += 2;
        for (;;) {
          if (i >= n) return {};
          const char c = text[i];
          if (c == '\'') {
            ++i;
            break;
          }
          if (c != '\\' || i + 1 >= n) {
            w += c;
            ++i;
            continue;
          }
          const char e = text[i + 1];
          i += 2;
          if (e == 'n')
            w += '\n';
          else if (e == 't')
            w += '\t';
          else if (e == 'r')
            w += '\r';
          else if (e == 'x' && i < n && hex(text[i]) >= 0) {
            int v = hex(text[i++]);
            if (i < n && hex(text[i]) >= 0) v = v * 16 + hex(text[i++]);
            w += static_cast<char>(v);
          } else
            w += e;
        }
      } else if (text[i] == '\\' && i + 1 < n) {
        w += text[i + 1];
        i += 2;
      } else {
        w += text[i++];
      }
    }
    words.push_back(std::move(w));
  }
  return words;
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

ProvenanceInput describe_input(const std::string& path, const std::string& role, long long rows) {
  ProvenanceInput in;
  in.path = path;
  in.role = role;
  in.rows = rows;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode))
    in.bytes = static_cast<long long>(st.st_size);
  return in;
}

void set_provenance_metadata(std::vector<std::pair<std::string, std::string>>& metadata,
                             const Provenance& p) {
  metadata.erase(std::remove_if(metadata.begin(), metadata.end(),
                                [](const auto& kv) { return is_provenance_key(kv.first); }),
                 metadata.end());
  if (!p.pamctl_version.empty())
    metadata.emplace_back(meta_key::kVersion, quote_shell_word(p.pamctl_version));
  if (!p.command.empty()) metadata.emplace_back(meta_key::kCommand, p.command);
  for (const auto& in : p.inputs) metadata.emplace_back(meta_key::kInput, input_meta_value(in));
  if (!p.created_utc.empty())
    metadata.emplace_back(meta_key::kCreated, quote_shell_word(p.created_utc));
}

Provenance provenance_from_metadata(
    const std::vector<std::pair<std::string, std::string>>& metadata) {
  Provenance p;
  auto word = [](const std::string& v) {
    const auto words = split_shell_words(v);
    return words.size() == 1 ? words.front() : v;
  };
  for (const auto& [k, v] : metadata) {
    if (k == meta_key::kVersion)
      p.pamctl_version = word(v);
    else if (k == meta_key::kCommand)
      p.command = v;
    else if (k == meta_key::kInput)
      p.inputs.push_back(input_from_meta_value(v));
    else if (k == meta_key::kCreated)
      p.created_utc = word(v);
  }
  return p;
}

std::string provenance_to_json(const Provenance& p) {
  Json j = Json::object();
  // Every string goes through the same filter as paths: nlohmann refuses invalid UTF-8.
  if (!p.pamctl_version.empty()) j["pamctl_version"] = recordable_path(p.pamctl_version);
  if (!p.command.empty()) j["command"] = recordable_path(p.command);
  if (!p.inputs.empty()) {
    Json a = Json::array();
    for (const auto& in : p.inputs) {
      Json o = {{"path", recordable_path(in.path)}};
      if (!in.role.empty()) o["role"] = recordable_path(in.role);
      if (in.bytes >= 0) o["bytes"] = in.bytes;
      if (in.rows >= 0) o["rows"] = in.rows;
      a.push_back(std::move(o));
    }
    j["inputs"] = std::move(a);
  }
  if (!p.created_utc.empty()) j["created_utc"] = recordable_path(p.created_utc);
  return j.dump();
}

Provenance provenance_from_json(const std::string& json_text, const std::string& file) {
  Json j;
  try {
    j = Json::parse(json_text);
  } catch (const Json::exception& e) {
    throw ModelError(file, "provenance", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object())
    throw ModelError(file, "provenance",
                     std::string("expected an object {pamctl_version, command, inputs, "
                                 "created_utc}, found ") +
                         j.type_name());
  auto string_field = [&](const Json& o, const std::string& path, const char* key,
                          std::string& out) {
    const auto it = o.find(key);
    if (it == o.end()) return;
    if (!it->is_string())
      throw ModelError(file, path + key, std::string("expected a string, found ") + it->dump());
    out = it->get<std::string>();
  };
  auto count_field = [&](const Json& o, const std::string& path, const char* key, long long& out) {
    const auto it = o.find(key);
    if (it == o.end()) return;
    if (!it->is_number_integer() || it->get<long long>() < 0)
      throw ModelError(file, path + key, "expected an integer >= 0, found " + it->dump());
    out = it->get<long long>();
  };
  Provenance p;
  string_field(j, "provenance.", "pamctl_version", p.pamctl_version);
  string_field(j, "provenance.", "command", p.command);
  string_field(j, "provenance.", "created_utc", p.created_utc);
  const auto inputs = j.find("inputs");
  if (inputs != j.end()) {
    if (!inputs->is_array())
      throw ModelError(file, "provenance.inputs",
                       std::string("expected an array of {path, role, bytes, rows}, found ") +
                           inputs->type_name());
    for (std::size_t i = 0; i < inputs->size(); ++i) {
      const Json& o = (*inputs)[i];
      const std::string path = "provenance.inputs[" + std::to_string(i) + "]";
      if (!o.is_object())
        throw ModelError(
            file, path,
            std::string("expected an object {path, role, bytes, rows}, found ") + o.type_name());
      ProvenanceInput in;
      if (o.find("path") == o.end()) throw ModelError(file, path + ".path", "missing field");
      string_field(o, path + ".", "path", in.path);
      string_field(o, path + ".", "role", in.role);
      count_field(o, path + ".", "bytes", in.bytes);
      count_field(o, path + ".", "rows", in.rows);
      p.inputs.push_back(std::move(in));
    }
  }
  return p;
}

}  // namespace pamctl
