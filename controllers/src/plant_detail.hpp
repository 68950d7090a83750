#pragma once
// Small helpers of the plant model's files (maths, plant file, identification). Internal to
// pamctl; not installed.

#include <cmath>
#include <sstream>
#include <string>

namespace pamctl::detail {

/// The logistic function.
inline double sigmoid(double x) noexcept { return 1.0 / (1.0 + std::exp(-x)); }

/// `v` with 10 significant digits, for messages.
inline std::string format_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

}  // namespace pamctl::detail
