#include <pamctl/rig_log.hpp>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <pamctl/error.hpp>

namespace pamctl {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

bool parse_double(std::string_view s, double& v) {
  if (s.empty()) return false;
  const char* first = s.data();
  if (*first == '+') ++first;
  const auto r = std::from_chars(first, s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string shown(std::string_view s) {
  constexpr std::size_t kMax = 40;
  return "'" + std::string(s.substr(0, kMax)) + (s.size() > kMax ? "...'" : "'");
}

}  // namespace

Dataset parse_rig_log(const std::string& text, const std::string& name,
                      const RigLogReadOptions& options) {
  std::string_view all(text);
  if (all.size() >= 3 && std::memcmp(all.data(), "\xEF\xBB\xBF", 3) == 0) all.remove_prefix(3);

  Dataset data;
  std::vector<std::string> header;
  std::vector<std::vector<double>> num;
  std::vector<std::vector<std::string>> txt;
  std::vector<bool> numeric;  // unknown columns start numeric and may turn to text
  std::vector<std::string_view> fields;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < all.size()) {
    std::size_t nl = all.find('\n', pos);
    if (nl == std::string_view::npos) nl = all.size();
    std::string_view line = all.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (header.empty()) {
      if (trim(line).empty()) continue;
      if (line.front() == '#') {
        std::string_view body = trim(line.substr(1));
        const std::size_t eq = body.find('=');
        if (eq != std::string_view::npos)
          data.metadata.emplace_back(std::string(trim(body.substr(0, eq))),
                                     std::string(trim(body.substr(eq + 1))));
        continue;
      }
      split(line, fields);
      for (auto f : fields) {
        if (f.empty()) throw DataError(name, line_no, "", "empty column name in the header");
        if (std::find(header.begin(), header.end(), f) != header.end())
          throw DataError(name, line_no, std::string(f), "duplicate column in the header");
        header.emplace_back(f);
      }
      std::vector<std::string> needed = {col::kTime};
      needed.insert(needed.end(), options.required.begin(), options.required.end());
      for (const auto& r : needed)
        if (std::find(header.begin(), header.end(), r) == header.end())
          throw DataError(name, line_no, r, "required column is missing from the header");
      num.resize(header.size());
      txt.resize(header.size());
      numeric.assign(header.size(), true);
      for (std::size_t j = 0; j < header.size(); ++j)
        if (header[j] == col::kPattern) numeric[j] = false;
      continue;
    }
    if (trim(line).empty()) continue;
    split(line, fields);
    if (fields.size() != header.size())
      throw DataError(name, line_no, "",
                      "expected " + std::to_string(header.size()) + " fields, found " +
                          std::to_string(fields.size()));
    for (std::size_t j = 0; j < header.size(); ++j) {
      const std::string_view f = fields[j];
      txt[j].emplace_back(f);
      if (!numeric[j]) continue;
      double v = kNotMeasured;
      if (!f.empty() && !parse_double(f, v)) {
        const bool known = header[j] == col::kTime || header[j] == col::kPressure ||
                           header[j] == col::kFiber || header[j] == col::kLoad ||
                           header[j] == col::kLength || header[j] == col::kCommand ||
                           header[j] == col::kRun ||
                           std::find(options.required.begin(), options.required.end(), header[j]) !=
                               options.required.end();
        if (known)
          throw DataError(name, line_no, header[j], "expected a number, found " + shown(f));
        numeric[j] = false;  // an unknown text column, carried through as text
        continue;
      }
      num[j].push_back(v);
    }
  }
  if (header.empty()) throw DataError(name, line_no, "", "no header line: the file is empty");

  for (std::size_t j = 0; j < header.size(); ++j) {
    if (numeric[j])
      data.set_numeric(header[j], std::move(num[j]));
    else
      data.set_text(header[j], std::move(txt[j]));
  }
  // Validation after parsing: required values finite, time strictly increasing per run.
  std::vector<std::size_t> row_line;
  {
    // Recompute the file line of each data row for messages.
    std::size_t ln = 0, p = 0;
    bool seen_header = false;
    while (p < all.size()) {
      std::size_t nl = all.find('\n', p);
      if (nl == std::string_view::npos) nl = all.size();
      std::string_view line = all.substr(p, nl - p);
      p = nl + 1;
      ++ln;
      if (trim(line).empty()) continue;
      if (!seen_header) {
        if (line.front() != '#') seen_header = true;
        continue;
      }
      row_line.push_back(ln);
    }
  }
  std::vector<std::string> needed = {col::kTime};
  needed.insert(needed.end(), options.required.begin(), options.required.end());
  for (const auto& r : needed) {
    const auto& v = data.numeric(r);
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        throw DataError(name, row_line[i], r,
                        std::isnan(v[i])
                            ? std::string("expected a finite number, found an empty field")
                            : "expected a finite number, found " + std::to_string(v[i]));
  }
  const auto& t = data.numeric(col::kTime);
  for (const auto& run : data.runs())
    for (std::size_t i = run.begin + 1; i < run.end; ++i)
      if (!(t[i] > t[i - 1]))
        throw DataError(name, row_line[i], col::kTime,
                        "time must increase strictly within a run, found " + std::to_string(t[i]) +
                            " after " + std::to_string(t[i - 1]));
  return data;
}

Dataset read_rig_log(const std::string& path, const RigLogReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, 0, "", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_rig_log(ss.str(), path, options);
}

void write_file_atomically(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw IoError("cannot write '" + path + "': " + std::strerror(errno));
  const bool ok = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw IoError("cannot write '" + path + "': " + std::strerror(ok ? errno : err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw IoError("cannot write '" + path + "': " + std::strerror(e));
  }
}

void write_rig_log(const std::string& path, const Dataset& data) {
  std::string out;
  out.reserve(data.rows() * 64 + 256);
  for (const auto& [k, v] : data.metadata) out += "# " + k + "=" + v + "\n";
  const auto names = data.column_names();
  for (std::size_t j = 0; j < names.size(); ++j) out += (j ? "," : "") + names[j];
  out += '\n';
  std::vector<const std::vector<double>*> num(names.size(), nullptr);
  std::vector<const std::vector<std::string>*> txt(names.size(), nullptr);
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (data.has_numeric(names[j]))
      num[j] = &data.numeric(names[j]);
    else
      txt[j] = &data.text(names[j]);
  }
  char buf[32];
  for (std::size_t i = 0; i < data.rows(); ++i) {
    for (std::size_t j = 0; j < names.size(); ++j) {
      if (j) out += ',';
      if (txt[j]) {
        out += (*txt[j])[i];
        continue;
      }
      const double v = (*num[j])[i];
      if (std::isnan(v)) continue;  // empty field = not measured
      const auto r = std::to_chars(buf, buf + sizeof buf, v);
      out.append(buf, r.ptr);
    }
    out += '\n';
  }
  write_file_atomically(path, out);
}

}  // namespace pamctl
