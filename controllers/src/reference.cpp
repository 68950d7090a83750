#include <pamctl/controllers/reference.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include <pamctl/error.hpp>
#include <pamctl/names.hpp>

namespace pamctl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::string format_mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// splitmix64: a counter-based generator, so level k needs no state.
std::uint64_t mix(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::int64_t segment(double time_s, double hold_s) noexcept {
  return static_cast<std::int64_t>(std::floor(time_s / hold_s));
}

}  // namespace

void ReferenceSource::preview(double t0_s, double dt_s, std::size_t n, double* out) const noexcept {
  for (std::size_t k = 0; k < n; ++k) out[k] = at(t0_s + static_cast<double>(k + 1) * dt_s);
}

void ReferenceSettings::validate() const { validate_fields(*this); }

StepReference::StepReference(const ReferenceSettings& s) : s_(s) { s_.validate(); }

double StepReference::at(double time_s) const noexcept {
  // Fractions of the range: large and small steps, both directions.
  static constexpr double kLevels[] = {1.0, 0.35, 0.75, 0.0, 0.5, 0.9, 0.2, 0.6};
  constexpr std::int64_t kCount = sizeof kLevels / sizeof kLevels[0];
  const std::int64_t k = std::max<std::int64_t>(0, segment(time_s, s_.hold_s)) % kCount;
  return s_.min_mm + (s_.max_mm - s_.min_mm) * kLevels[k];
}

bool StepReference::jumps_between(double t0_s, double t1_s) const noexcept {
  return segment(t1_s, s_.hold_s) != segment(t0_s, s_.hold_s) && t1_s > 0.0;
}

TriangleReference::TriangleReference(const ReferenceSettings& s) : s_(s) { s_.validate(); }

double TriangleReference::at(double time_s) const noexcept {
  double phase = std::fmod(std::max(0.0, time_s) * s_.frequency_hz, 1.0);  // 0..1
  const double tri = phase < 0.5 ? 1.0 - 2.0 * phase : 2.0 * phase - 1.0;  // 1 -> 0 -> 1
  return s_.min_mm + (s_.max_mm - s_.min_mm) * tri;
}

SineReference::SineReference(const ReferenceSettings& s) : s_(s) { s_.validate(); }

double SineReference::at(double time_s) const noexcept {
  const double c = std::cos(2.0 * kPi * s_.frequency_hz * std::max(0.0, time_s));
  return s_.min_mm + (s_.max_mm - s_.min_mm) * 0.5 * (1.0 + c);
}

RandomReference::RandomReference(const ReferenceSettings& s, bool smooth) : s_(s), smooth_(smooth) {
  s_.validate();
}

double RandomReference::level(std::int64_t k) const noexcept {
  const std::uint64_t h = mix(mix(s_.seed) ^ static_cast<std::uint64_t>(k));
  const double u = static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
  return s_.min_mm + (s_.max_mm - s_.min_mm) * u;
}

double RandomReference::at(double time_s) const noexcept {
  const double t = std::max(0.0, time_s);
  const std::int64_t k = segment(t, s_.hold_s);
  if (!smooth_) return level(k);
  const double frac = t / s_.hold_s - static_cast<double>(k);
  const double w = 0.5 * (1.0 - std::cos(kPi * frac));  // raised cosine: zero slope at knots
  return level(k) + (level(k + 1) - level(k)) * w;
}

bool RandomReference::jumps_between(double t0_s, double t1_s) const noexcept {
  return !smooth_ && t1_s > 0.0 && segment(t1_s, s_.hold_s) != segment(t0_s, s_.hold_s);
}

namespace {
// Where the steps of a piecewise-linear reference start: a jump (two rows with one time), or
// the first of a run of segments that all move one way, each at least `slope` steep. A
// reversal at the same instant (a spike) is one step.
std::vector<double> csv_step_times(const std::vector<std::pair<double, double>>& p, double slope) {
  std::vector<double> starts;
  int run = 0;  // direction of the steep run the previous segment belongs to (0: none)
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double dt = p[i].first - p[i - 1].first;
    const double dr = p[i].second - p[i - 1].second;
    const int dir = dr > 0.0 ? 1 : (dr < 0.0 ? -1 : 0);
    const bool steep = dir != 0 && (dt <= 0.0 || std::abs(dr) >= slope * dt);
    if (!steep) {
      run = 0;
      continue;
    }
    if (dir != run && (starts.empty() || starts.back() != p[i - 1].first))
      starts.push_back(p[i - 1].first);
    run = dir;
  }
  return starts;
}
}  // namespace

CsvReference::CsvReference(std::vector<std::pair<double, double>> points, const std::string& name,
                           double step_slope_mm_per_s)
    : points_(std::move(points)) {
  if (points_.empty()) throw DataError(name, 0, "time_s", "the reference has no rows");
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (!std::isfinite(points_[i].first) || !std::isfinite(points_[i].second))
      throw DataError(name, i + 1, "reference_mm", "non-finite value");
    if (i > 0 && points_[i].first < points_[i - 1].first)
      throw DataError(name, i + 1, "time_s",
                      "time " + std::to_string(points_[i].first) + " is before the previous row");
  }
  ReferenceSettings check;
  check.step_slope_mm_per_s = step_slope_mm_per_s;
  check.validate();
  step_times_s_ = csv_step_times(points_, step_slope_mm_per_s);
}

namespace {
// `min_mm`/`max_mm`: the range every reference_mm must lie in (NaN: no check).
std::vector<std::pair<double, double>> read_reference_csv(const std::string& path, double min_mm,
                                                          double max_mm) {
  std::ifstream in(path);
  if (!in) throw DataError(path, 0, "", "cannot open the reference file");
  std::string line;
  std::size_t line_no = 0;
  int t_col = -1;
  int r_col = -1;
  int n_cols = 0;
  std::vector<std::pair<double, double>> pts;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0)
      line.erase(0, 3);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      const auto b = cell.find_first_not_of(" \t");
      const auto e = cell.find_last_not_of(" \t");
      cells.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
    }
    if (t_col < 0) {
      for (std::size_t i = 0; i < cells.size(); ++i) {
        if (cells[i] == "time_s") t_col = static_cast<int>(i);
        if (cells[i] == "reference_mm") r_col = static_cast<int>(i);
      }
      // The columns found, the nearest to a missing one, a hint for another separator.
      std::vector<std::string> names;
      std::string found;
      for (const auto& c : cells) {
        names.push_back(c);
        found += (found.empty() ? "'" : ", '") + c + "'";
      }
      const auto lacks = [&](const char* column) {
        const std::string near = nearest_name(column, names);
        return DataError(
            path, line_no, column,
            std::string("header lacks column ") + column + ", found " + found +
                (near.empty() ? "" : " (found '" + near + "': did you mean '" + column + "'?)") +
                csv_separator_hint(line));
      };
      if (t_col < 0) throw lacks("time_s");
      if (r_col < 0) throw lacks("reference_mm");
      n_cols = static_cast<int>(cells.size());
      continue;
    }
    if (static_cast<int>(cells.size()) != n_cols)
      throw DataError(path, line_no, "",
                      "expected " + std::to_string(n_cols) + " cells, got " +
                          std::to_string(cells.size()) + " (decimals use '.')" +
                          csv_separator_hint(line));
    double v[2];
    const int cols[2] = {t_col, r_col};
    const char* names[2] = {"time_s", "reference_mm"};
    for (int j = 0; j < 2; ++j) {
      const std::string& c = cells[static_cast<std::size_t>(cols[j])];
      char* end = nullptr;
      v[j] = std::strtod(c.c_str(), &end);
      if (c.empty() || end != c.c_str() + c.size() || !std::isfinite(v[j]))
        throw DataError(path, line_no, names[j],
                        "expected a finite number, got '" + c + "'" + csv_separator_hint(c));
    }
    if (!pts.empty() && v[0] < pts.back().first)
      throw DataError(path, line_no, "time_s",
                      "time " + std::to_string(v[0]) + " is before the previous row");
    if (v[1] < min_mm || v[1] > max_mm)
      throw DataError(path, line_no, "reference_mm",
                      "found " + format_mm(v[1]) + " mm at time " + format_mm(v[0]) +
                          " s; expected " + format_mm(min_mm) + " ... " + format_mm(max_mm) +
                          " mm, the lengths the loop can reach");
    pts.emplace_back(v[0], v[1]);
  }
  if (t_col < 0) throw DataError(path, 0, "time_s", "empty file: no header");
  if (pts.empty()) throw DataError(path, 0, "time_s", "the reference has no rows");
  return pts;
}
}  // namespace

CsvReference::CsvReference(const std::string& path, double step_slope_mm_per_s)
    : CsvReference(read_reference_csv(path, -kInfinity, kInfinity), path, step_slope_mm_per_s) {}

CsvReference::CsvReference(const std::string& path, double min_mm, double max_mm,
                           double step_slope_mm_per_s)
    : CsvReference(read_reference_csv(path, min_mm, max_mm), path, step_slope_mm_per_s) {}

double CsvReference::at(double time_s) const noexcept {
  if (time_s < points_.front().first) return points_.front().second;
  if (time_s >= points_.back().first) return points_.back().second;
  // Last point with time <= time_s; upper_bound keeps jumps (equal times) right-continuous.
  const auto it = std::upper_bound(points_.begin(), points_.end(), time_s,
                                   [](double t, const auto& p) { return t < p.first; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  if (b.first <= a.first) return b.second;
  return a.second + (b.second - a.second) * (time_s - a.first) / (b.first - a.first);
}

bool CsvReference::jumps_between(double t0_s, double t1_s) const noexcept {
  const auto it = std::upper_bound(step_times_s_.begin(), step_times_s_.end(), t0_s);
  return it != step_times_s_.end() && *it <= t1_s;
}

std::unique_ptr<ReferenceSource> make_reference(const std::string& spec,
                                                const ReferenceSettings& settings) {
  if (spec == "step") return std::make_unique<StepReference>(settings);
  if (spec == "triangle") return std::make_unique<TriangleReference>(settings);
  if (spec == "sine") return std::make_unique<SineReference>(settings);
  if (spec == "random") return std::make_unique<RandomReference>(settings, false);
  if (spec == "smooth-random") return std::make_unique<RandomReference>(settings, true);
  const std::vector<std::string> names = {"step", "triangle", "sine", "random", "smooth-random"};
  // A near miss of a name ("stepp") that is not a file is a typo, not a missing file.
  const std::string near = nearest_name(spec, names);
  if (!near.empty() && !std::ifstream(spec))
    throw ConfigError("reference", "unknown reference '" + spec + "', expected " +
                                       join_names(names, ", ") + " or a CSV file" +
                                       did_you_mean(spec, names));
  settings.validate();
  return std::make_unique<CsvReference>(spec, settings.min_mm, settings.max_mm,
                                        settings.step_slope_mm_per_s);
}

}  // namespace pamctl
