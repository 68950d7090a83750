#include <pamctl/plant.hpp>

#include <cmath>
#include <string>

#include <pamctl/error.hpp>

namespace pamctl {

LoadProfile::LoadProfile(std::vector<std::pair<double, double>> time_load_points)
    : points_(std::move(time_load_points)) {
  if (points_.empty()) throw ConfigError("LoadProfile.points", "needs at least one point");
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const auto [t, f] = points_[i];
    const std::string field = "LoadProfile.points[" + std::to_string(i) + "]";
    if (!std::isfinite(t) || !std::isfinite(f) || f < 0.0)
      throw ConfigError(field, "expected a finite time and a finite load >= 0 N, got (" +
                                   std::to_string(t) + ", " + std::to_string(f) + ")");
    if (i > 0 && !(t > points_[i - 1].first))
      throw ConfigError(field, "times must increase strictly");
  }
}

double LoadProfile::at(double time_s) const noexcept {
  if (time_s <= points_.front().first) return points_.front().second;
  if (time_s >= points_.back().first) return points_.back().second;
  std::size_t i = 1;
  while (points_[i].first < time_s) ++i;
  const auto [t0, f0] = points_[i - 1];
  const auto [t1, f1] = points_[i];
  return f0 + (f1 - f0) * (time_s - t0) / (t1 - t0);
}

}  // namespace pamctl
