#pragma once
/// @file
/// A fixed, log-spaced histogram of durations: what the rig node records its sensor -> command
/// latency in (RigStats). Recording is real-time safe (no allocation, no throw, no print); the
/// memory is a fixed array, so a run of any length costs the same.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace pamctl::transport {

/// Durations from 1 ns to 2^40 ns (about 18 min) in bins 2^(1/32) wide (2.2 %: a quantile is
/// within 1.1 % of the true one); longer ones fall in the last bin, negative ones count as 0.
/// Quantiles are a bin's geometric centre clamped to the exact minimum and maximum, so a run
/// of one constant duration reports exactly that duration.
class LatencyHistogram {
 public:
  static constexpr int kBinsPerOctave = 32;
  static constexpr int kOctaves = 40;
  static constexpr int kBins = kBinsPerOctave * kOctaves;

  /// Adds one duration [ns]. Real-time safe.
  void record(std::int64_t ns) noexcept {
    ns = std::max<std::int64_t>(ns, 0);
    ++bins_[static_cast<std::size_t>(bin_of(ns))];
    if (count_ == 0 || ns < min_ns_) min_ns_ = ns;
    if (count_ == 0 || ns > max_ns_) max_ns_ = ns;
    ++count_;
  }
  /// Durations recorded.
  std::uint64_t count() const noexcept { return count_; }
  /// The longest duration recorded [ns], exact; 0 when empty.
  std::int64_t max_ns() const noexcept { return max_ns_; }
  /// The shortest duration recorded [ns], exact; 0 when empty.
  std::int64_t min_ns() const noexcept { return min_ns_; }
  /// The `q`-quantile (0 < q <= 1: the smallest duration that at least q of them do not
  /// exceed, to the bin's resolution) [ns]; NaN when empty. Real-time safe (kBins steps).
  double quantile_ns(double q) const noexcept {
    if (count_ == 0) return std::numeric_limits<double>::quiet_NaN();
    const double rank = std::max(1.0, std::ceil(std::clamp(q, 0.0, 1.0) * double(count_)));
    std::uint64_t seen = 0;
    int i = 0;
    for (; i < kBins - 1; ++i) {
      seen += bins_[static_cast<std::size_t>(i)];
      if (double(seen) >= rank) break;
    }
    const double centre = i == 0 ? 0.0 : std::exp2((i + 0.5) / kBinsPerOctave);
    return std::clamp(centre, double(min_ns_), double(max_ns_));
  }
  /// Back to empty.
  void clear() noexcept { *this = LatencyHistogram{}; }

 private:
  static int bin_of(std::int64_t ns) noexcept {
    if (ns <= 1) return 0;
    const int i = static_cast<int>(std::floor(std::log2(double(ns)) * kBinsPerOctave));
    return std::clamp(i, 0, kBins - 1);
  }

  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t min_ns_ = 0;
  std::int64_t max_ns_ = 0;
};

}  // namespace pamctl::transport
