#include <pamctl/sim/protocols.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <pamctl/command_timing.hpp>
#include <pamctl/error.hpp>
#include <pamctl/names.hpp>

#include "sim_checks.hpp"

namespace pamctl {

using sim_detail::num;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Uniform in [0, 1) from 53 bits: the same on every standard library.
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

double step_at(double t) {
  const double tc = std::fmod(t, kStepPeriodS);
  const int k = static_cast<int>(std::floor(tc / kStepDurationS + 1e-9));      // 0..12
  const int up_levels = static_cast<int>(kPatternMaxKpa / kStepIncrementKpa);  // 6
  const int level = k <= up_levels ? k : 2 * up_levels - k;
  return kStepIncrementKpa * std::clamp(level, 0, up_levels);
}

double triangle_at(double t) {
  const double half = kTrianglePeriodS / 2.0;
  const double tc = std::fmod(t, kTrianglePeriodS);
  return kPatternMaxKpa * (1.0 - std::abs(tc / half - 1.0));
}

/// Smooth (cosine) glides from 0 kPa, one move after the other. When a move ends (at t_end),
/// the next one's start is start_after(t_end) (a pause, or t_end), its end end_after(start) and
/// its target target(last target), drawn in that order; the first move starts at 0 s.
template <class StartAfter, class EndAfter, class Target>
std::vector<double> cosine_glides(std::size_t n, double rate_hz, StartAfter start_after,
                                  EndAfter end_after, Target target) {
  std::vector<double> out(n);
  double p0 = 0.0, start = 0.0;
  double t1 = end_after(0.0);
  double p1 = target(p0);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    while (t >= t1) {
      p0 = p1;
      start = start_after(t1);
      t1 = end_after(start);
      p1 = target(p0);
    }
    if (t < start) {
      out[k] = p0;
    } else {
      const double u = (t - start) / (t1 - start);
      out[k] = p0 + (p1 - p0) * 0.5 * (1.0 - std::cos(kPi * u));
    }
  }
  return out;
}

/// A hand on a regulator lever: the pressure glides between random targets, each reached
/// along a smooth (cosine) path over a random 2-6 s, with short pauses now and then.
std::vector<double> manual_profile(std::size_t n, double rate_hz, std::mt19937_64& rng) {
  return cosine_glides(
      n, rate_hz,
      // Sometimes the hand rests before the next move.
      [&rng](double t0) { return uniform01(rng) < 0.3 ? t0 + 1.0 + 2.0 * uniform01(rng) : t0; },
      [&rng](double t0) { return t0 + 2.0 + 4.0 * uniform01(rng); },
      [&rng](double) { return kPatternMaxKpa * uniform01(rng); });
}

/// The next level of the dwell pattern: half of the time anywhere in
/// [0, kPatternMaxKpa], else a small move of [small_min, small_max] kPa up or down from `from`
/// (reflected at the ends of the range).
double next_target(double from, double small_min, double small_max, std::mt19937_64& rng) {
  if (uniform01(rng) < 0.5) return kPatternMaxKpa * uniform01(rng);
  const double size = small_min + (small_max - small_min) * uniform01(rng);
  double to = uniform01(rng) < 0.5 ? from - size : from + size;
  if (to < 0.0) to = from + size;
  if (to > kPatternMaxKpa) to = from - size;
  return std::clamp(to, 0.0, kPatternMaxKpa);
}

/// Random levels held 2-15 s, reached by a jump (a third of the moves) or a ramp of
/// 5-100 kPa/s (log-uniform), so that holds follow moves of every size and speed.
std::vector<double> dwell_profile(std::size_t n, double rate_hz, std::mt19937_64& rng) {
  std::vector<double> out(n);
  double level = 0.0, t = 0.0;
  std::size_t k = 0;
  const auto time_of = [rate_hz](std::size_t i) { return static_cast<double>(i) / rate_hz; };
  while (k < n) {
    const double target = next_target(level, 5.0, 60.0, rng);
    const bool jump = uniform01(rng) < 1.0 / 3.0;
    const double rate = 5.0 * std::pow(20.0, uniform01(rng));  // 5 .. 100 kPa/s
    const double ramp_s = jump ? 0.0 : std::abs(target - level) / rate;
    const double hold_s = 2.0 + 13.0 * uniform01(rng);
    const double t_end = t + ramp_s + hold_s;
    for (; k < n && time_of(k) < t_end; ++k) {
      const double u = ramp_s > 0.0 ? std::min(1.0, (time_of(k) - t) / ramp_s) : 1.0;
      out[k] = level + (target - level) * u;
    }
    level = target;
    t = t_end;
  }
  return out;
}

/// Smooth (cosine) glides of 0.5-8 s, three quarters of them reversals of 2-60 kPa
/// (log-uniform: half below 11 kPa) against the last move and the others to anywhere in [0,
/// kPatternMaxKpa], with pauses of 0.5-5 s before 30 % of the moves: minor hysteresis loops at
/// every pressure and rate, the paths a loop tracking a smooth reference drives the muscle through.
std::vector<double> glide_profile(std::size_t n, double rate_hz, std::mt19937_64& rng) {
  double up = 1.0;  // the direction of the last move
  return cosine_glides(
      n, rate_hz,
      [&rng](double t0) { return uniform01(rng) < 0.3 ? t0 + 0.5 + 4.5 * uniform01(rng) : t0; },
      [&rng](double t0) { return t0 + 0.5 + 7.5 * uniform01(rng); },
      [&rng, &up](double from) {
        double to = kPatternMaxKpa * uniform01(rng);
        if (uniform01(rng) < 0.75) {  // a reversal: against the last move
          const double size = 2.0 * std::pow(30.0, uniform01(rng));  // 2 .. 60 kPa, log-uniform
          to = from - up * size;
          if (to < 0.0 || to > kPatternMaxKpa) to = from + up * size;
        }
        up = to >= from ? 1.0 : -1.0;
        return std::clamp(to, 0.0, kPatternMaxKpa);
      });
}

constexpr Pattern kPatterns[] = {Pattern::kStep,   Pattern::kTriangle, Pattern::kRandom,
                                 Pattern::kManual, Pattern::kDwell,    Pattern::kGlide};
constexpr ProtocolSet kSets[] = {ProtocolSet::kTrain, ProtocolSet::kTest, ProtocolSet::kManual,
                                 ProtocolSet::kTrainRich};

}  // namespace

const char* to_string(Pattern p) noexcept {
  switch (p) {
    case Pattern::kStep:
      return "step";
    case Pattern::kTriangle:
      return "triangle";
    case Pattern::kRandom:
      return "random";
    case Pattern::kManual:
      return "manual";
    case Pattern::kDwell:
      return "dwell";
    case Pattern::kGlide:
      return "glide";
  }
  return "unknown";
}

Pattern pattern_from_string(std::string_view name) {
  std::vector<std::string> names;
  for (Pattern p : kPatterns) {
    if (name == to_string(p)) return p;
    names.emplace_back(to_string(p));
  }
  throw ConfigError("pattern",
                    "unknown pattern '" + std::string(name) + "', expected " + join_names(names));
}

double run_duration_s(Pattern p) noexcept {
  switch (p) {
    case Pattern::kStep:
      return kStepPeriodS;
    case Pattern::kTriangle:
    case Pattern::kRandom:
      return kRunDurationS;
    case Pattern::kManual:
      return kManualDurationS;
    case Pattern::kDwell:
    case Pattern::kGlide:
      return kExciteDurationS;
  }
  return kRunDurationS;
}

std::vector<double> command_profile(Pattern p, double duration_s, double rate_hz,
                                    std::uint64_t seed) {
  if (!std::isfinite(duration_s) || duration_s <= 0.0)
    throw ConfigError("duration_s", "expected a finite duration > 0 s, got " + num(duration_s));
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0)
    throw ConfigError("rate_hz", "expected a finite rate > 0 Hz, got " + num(rate_hz));
  const double n_real = std::round(duration_s * rate_hz);
  if (n_real > 1e9) throw ConfigError("duration_s", "duration * rate gives more than 1e9 samples");
  const auto n = static_cast<std::size_t>(std::max(1.0, n_real));
  std::mt19937_64 rng(seed);
  std::vector<double> out(n);
  switch (p) {
    case Pattern::kStep:
      for (std::size_t k = 0; k < n; ++k) out[k] = step_at(static_cast<double>(k) / rate_hz);
      break;
    case Pattern::kTriangle:
      for (std::size_t k = 0; k < n; ++k) out[k] = triangle_at(static_cast<double>(k) / rate_hz);
      break;
    case Pattern::kRandom: {
      long segment = -1;
      double level = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        const double t = static_cast<double>(k) / rate_hz;
        const auto s = static_cast<long>(std::floor(t / kRandomHoldS + 1e-9));
        while (segment < s) {
          level = kRandomMinKpa + (kPatternMaxKpa - kRandomMinKpa) * uniform01(rng);
          ++segment;
        }
        out[k] = level;
      }
      break;
    }
    case Pattern::kManual:
      out = manual_profile(n, rate_hz, rng);
      break;
    case Pattern::kDwell:
      out = dwell_profile(n, rate_hz, rng);
      break;
    case Pattern::kGlide:
      out = glide_profile(n, rate_hz, rng);
      break;
  }
  return out;
}

const char* to_string(ProtocolSet s) noexcept {
  switch (s) {
    case ProtocolSet::kTrain:
      return "train";
    case ProtocolSet::kTest:
      return "test";
    case ProtocolSet::kManual:
      return "manual";
    case ProtocolSet::kTrainRich:
      return "train-rich";
  }
  return "unknown";
}

std::vector<std::string> protocol_set_names() {
  std::vector<std::string> names;
  for (ProtocolSet s : kSets) names.emplace_back(to_string(s));
  return names;
}

ProtocolSet protocol_set_from_string(std::string_view name) {
  for (ProtocolSet s : kSets)
    if (name == to_string(s)) return s;
  const std::vector<std::string> names = protocol_set_names();
  throw ConfigError("protocol", "unknown protocol set '" + std::string(name) + "', expected " +
                                    join_names(names) + did_you_mean(name, names));
}

std::vector<RunSpec> protocol_runs(ProtocolSet set) {
  std::vector<double> loads;
  std::vector<Pattern> patterns{Pattern::kStep, Pattern::kTriangle, Pattern::kRandom};
  switch (set) {
    case ProtocolSet::kTrain:
    case ProtocolSet::kTrainRich:
      loads = {1.2, 1.7, 2.1, 2.6};
      break;
    case ProtocolSet::kTest:
      loads = {1.4, 1.9, 2.4};
      break;
    case ProtocolSet::kManual:
      loads = {1.5};
      patterns = {Pattern::kManual};
      break;
  }
  if (set == ProtocolSet::kTrainRich) {
    patterns.push_back(Pattern::kDwell);
    patterns.push_back(Pattern::kGlide);
  }
  std::vector<RunSpec> runs;
  for (Pattern p : patterns)
    for (double f : loads) runs.push_back({p, f});
  return runs;
}

void SimulateOptions::validate() const { validate_fields(*this); }

Dataset simulate_set(ProtocolSet set, const SimulateOptions& options) {
  return simulate_set(set, options, SimulateProgress{});
}

Dataset simulate_set(ProtocolSet set, const SimulateOptions& options,
                     const SimulateProgress& progress) {
  options.validate();
  const std::vector<RunSpec> runs = protocol_runs(set);
  RigSimulator sim(options.params, options.seed);
  const double dt = 1.0 / options.rate_hz;
  Dataset data;
  std::string run_list;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunSpec& spec = runs[i];
    // Each run has its own pattern seed, derived from the set seed and the run index.
    const std::uint64_t pattern_seed =
        options.seed * 0x9E3779B97F4A7C15ull + 0xD1B54A32D192ED03ull * (i + 1);
    const std::vector<double> cmd =
        command_profile(spec.pattern, run_duration_s(spec.pattern), options.rate_hz, pattern_seed);
    sim.set_load(spec.load_n);
    if (options.rest_s > 0.0) (void)sim.step(0.0, options.rest_s);
    const std::string label = to_string(spec.pattern);
    for (std::size_t k = 0; k < cmd.size(); ++k) {
      Sample s = sim.step(cmd[k], k == 0 ? 0.0 : dt);
      s.time_s = static_cast<double>(k) / options.rate_hz;  // run time, restarting at 0
      data.append(s, static_cast<std::int64_t>(i), label);
    }
    if (!run_list.empty()) run_list += ",";
    run_list += label + "@" + num(spec.load_n) + "N";
    if (progress) progress(i + 1, runs.size());
  }
  data.metadata.emplace_back("source", "pamctl RigSimulator");
  data.metadata.emplace_back("set", to_string(set));
  data.metadata.emplace_back("sim_seed", std::to_string(options.seed));
  data.metadata.emplace_back("rate_hz", num(options.rate_hz));
  data.metadata.emplace_back("rest_s", num(options.rest_s));
  data.metadata.emplace_back("runs", run_list);
  mark_command_timing(data.metadata);  // row k: the command the step to row k ran under
  return data;
}

}  // namespace pamctl
