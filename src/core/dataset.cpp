#include <pamctl/dataset.hpp>

#include <algorithm>
#include <cmath>

#include <pamctl/error.hpp>

namespace pamctl {
namespace {

const char* const kStandardNumeric[] = {col::kTime, col::kPressure, col::kFiber,
                                        col::kLoad, col::kLength,   col::kCommand};

}  // namespace

std::vector<std::string> Dataset::column_names() const {
  std::vector<std::string> names;
  names.reserve(cols_.size());
  for (const auto& c : cols_) names.push_back(c.name);
  return names;
}

const Dataset::Column* Dataset::find(std::string_view name) const noexcept {
  for (const auto& c : cols_)
    if (c.name == name) return &c;
  return nullptr;
}

Dataset::Column* Dataset::find(std::string_view name) noexcept {
  for (auto& c : cols_)
    if (c.name == name) return &c;
  return nullptr;
}

bool Dataset::has_numeric(std::string_view name) const noexcept {
  const Column* c = find(name);
  return c != nullptr && !c->is_text;
}

bool Dataset::has_text(std::string_view name) const noexcept {
  const Column* c = find(name);
  return c != nullptr && c->is_text;
}

const std::vector<double>& Dataset::numeric(std::string_view name) const {
  const Column* c = find(name);
  if (c == nullptr || c->is_text)
    throw DataError(
        "", 0, std::string(name),
        c == nullptr ? "column is missing from the data" : "column is text, expected numbers");
  return c->num;
}

std::vector<double>& Dataset::numeric(std::string_view name) {
  return const_cast<std::vector<double>&>(static_cast<const Dataset&>(*this).numeric(name));
}

const std::vector<std::string>& Dataset::text(std::string_view name) const {
  const Column* c = find(name);
  if (c == nullptr || !c->is_text)
    throw DataError(
        "", 0, std::string(name),
        c == nullptr ? "column is missing from the data" : "column is numeric, expected text");
  return c->txt;
}

void Dataset::check_size(const std::string& name, std::size_t n) const {
  const bool only_this = cols_.size() == 1 && cols_.front().name == name;
  if (!cols_.empty() && !only_this && n != rows_)
    throw DataError(
        "", 0, name,
        "column has " + std::to_string(n) + " rows, the dataset has " + std::to_string(rows_));
}

void Dataset::set_numeric(const std::string& name, std::vector<double> values) {
  check_size(name, values.size());
  rows_ = values.size();
  if (Column* c = find(name)) {
    c->is_text = false;
    c->txt.clear();
    c->num = std::move(values);
    return;
  }
  cols_.push_back(Column{name, false, std::move(values), {}});
}

void Dataset::set_text(const std::string& name, std::vector<std::string> values) {
  check_size(name, values.size());
  rows_ = values.size();
  if (Column* c = find(name)) {
    c->is_text = true;
    c->num.clear();
    c->txt = std::move(values);
    return;
  }
  cols_.push_back(Column{name, true, {}, std::move(values)});
}

double Dataset::sample_period_s() const {
  if (!has_numeric(col::kTime)) return std::nan("");
  const std::vector<double>& t = numeric(col::kTime);
  std::vector<double> steps;
  for (const RunRange& run : runs())
    for (std::size_t r = run.begin + 1; r < run.end; ++r) {
      const double d = t[r] - t[r - 1];
      if (std::isfinite(d) && d > 0.0) steps.push_back(d);
    }
  if (steps.empty()) return std::nan("");
  const auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  return *mid;
}

bool Dataset::remove(std::string_view name) {
  const Column* c = find(name);
  if (c == nullptr) return false;
  cols_.erase(cols_.begin() + (c - cols_.data()));
  if (cols_.empty()) rows_ = 0;
  return true;
}

void Dataset::append(const Sample& s, std::int64_t run, const std::string& pattern) {
  if (cols_.empty()) {
    for (const char* n : kStandardNumeric) cols_.push_back(Column{n, false, {}, {}});
    cols_.push_back(Column{col::kPattern, true, {}, {}});
    cols_.push_back(Column{col::kRun, false, {}, {}});
  }
  const double values[] = {s.time_s, s.pressure_kpa, s.fiber, s.load_n, s.length_mm, s.command_kpa};
  for (std::size_t i = 0; i < 6; ++i) {
    if (!has_numeric(kStandardNumeric[i]))
      throw DataError("", 0, kStandardNumeric[i], "append(Sample) needs the standard columns");
  }
  if (!has_text(col::kPattern) || !has_numeric(col::kRun))
    throw DataError("", 0, col::kPattern, "append(Sample) needs the 'pattern' and 'run' columns");
  for (auto& c : cols_) {
    if (c.is_text) {
      c.txt.push_back(c.name == col::kPattern ? pattern : std::string());
      continue;
    }
    double v = kNotMeasured;
    for (std::size_t i = 0; i < 6; ++i)
      if (c.name == kStandardNumeric[i]) v = values[i];
    if (c.name == col::kRun) v = static_cast<double>(run);
    c.num.push_back(v);
  }
  ++rows_;
}

void Dataset::append(const Dataset& other) {
  if (cols_.empty()) {
    *this = other;
    return;
  }
  if (other.cols_.size() != cols_.size())
    throw DataError("", 0, "", "cannot append a dataset with different columns");
  for (std::size_t i = 0; i < cols_.size(); ++i) {
    const Column& o = other.cols_[i];
    Column& c = cols_[i];
    if (o.name != c.name || o.is_text != c.is_text)
      throw DataError("", 0, o.name,
                      "cannot append: expected column '" + c.name + "' of the same kind here");
  }
  for (std::size_t i = 0; i < cols_.size(); ++i) {
    const Column& o = other.cols_[i];
    Column& c = cols_[i];
    c.num.insert(c.num.end(), o.num.begin(), o.num.end());
    c.txt.insert(c.txt.end(), o.txt.begin(), o.txt.end());
  }
  rows_ += other.rows_;
}

Sample Dataset::sample(std::size_t row) const noexcept {
  auto get = [&](const char* name) {
    const Column* c = find(name);
    return (c == nullptr || c->is_text || row >= rows_) ? kNotMeasured : c->num[row];
  };
  Sample s;
  s.time_s = get(col::kTime);
  s.pressure_kpa = get(col::kPressure);
  s.fiber = get(col::kFiber);
  s.load_n = get(col::kLoad);
  s.length_mm = get(col::kLength);
  s.command_kpa = get(col::kCommand);
  return s;
}

std::vector<RunRange> Dataset::runs() const {
  std::vector<RunRange> out;
  if (rows_ == 0) return out;
  const Column* run = find(col::kRun);
  const Column* pattern = find(col::kPattern);
  const bool has_run = run != nullptr && !run->is_text;
  const bool has_pattern = pattern != nullptr && pattern->is_text;
  auto id = [&](std::size_t r) {
    return has_run && std::isfinite(run->num[r]) ? static_cast<std::int64_t>(run->num[r]) : 0;
  };
  std::size_t begin = 0;
  for (std::size_t r = 1; r <= rows_; ++r) {
    if (r == rows_ || id(r) != id(begin)) {
      out.push_back(RunRange{begin, r, id(begin), has_pattern ? pattern->txt[begin] : ""});
      begin = r;
    }
  }
  return out;
}

ColumnView Dataset::view(std::string_view name, const RunRange& run) const {
  const std::vector<double>& v = numeric(name);
  return ColumnView{v.data() + run.begin, run.size()};
}

Eigen::MatrixXd Dataset::matrix(const std::vector<std::string>& names) const {
  return matrix(names, RunRange{0, rows_, 0, ""});
}

Eigen::MatrixXd Dataset::matrix(const std::vector<std::string>& names, const RunRange& run) const {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(run.size()), static_cast<Eigen::Index>(names.size()));
  for (std::size_t j = 0; j < names.size(); ++j)
    m.col(static_cast<Eigen::Index>(j)) = view(names[j], run).eigen();
  return m;
}

Dataset Dataset::slice(std::size_t begin, std::size_t end) const {
  if (begin > end || end > rows_)
    throw DataError("", 0, "",
                    "slice [" + std::to_string(begin) + ", " + std::to_string(end) +
                        ") is outside the " + std::to_string(rows_) + " rows");
  Dataset d;
  d.metadata = metadata;
  for (const auto& c : cols_) {
    Column n{c.name, c.is_text, {}, {}};
    if (c.is_text)
      n.txt.assign(c.txt.begin() + static_cast<std::ptrdiff_t>(begin),
                   c.txt.begin() + static_cast<std::ptrdiff_t>(end));
    else
      n.num.assign(c.num.begin() + static_cast<std::ptrdiff_t>(begin),
                   c.num.begin() + static_cast<std::ptrdiff_t>(end));
    d.cols_.push_back(std::move(n));
  }
  d.rows_ = end - begin;
  return d;
}

std::string Dataset::meta(std::string_view key, std::string_view fallback) const {
  for (const auto& [k, v] : metadata)
    if (k == key) return v;
  return std::string(fallback);
}

}  // namespace pamctl
