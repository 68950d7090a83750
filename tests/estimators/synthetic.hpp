#pragma once
// Synthetic rig data for the estimator tests: a hysteretic muscle (paper columns) and a
// 3-input, 2-output hysteretic system (play operators) for the any-sensor-set tests.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <pamctl/dataset.hpp>

namespace pamctl::test {

/// The play (backlash) operator: the output follows the input only when it is more than
/// `r` away, so the output depends on the input's history (hysteresis).
inline double play(double x, double r, double prev) {
  return std::max(x - r, std::min(x + r, prev));
}

/// A pressure pattern of the paper (0..300 kPa) at 10 Hz: "step", "triangle" or "random".
inline std::vector<double> pressure_pattern(const std::string& pattern, std::size_t rows,
                                            std::mt19937_64& rng) {
  std::vector<double> p(rows);
  std::uniform_real_distribution<double> level(10.0, 300.0);
  double random_level = level(rng);
  const double period = static_cast<double>(rows) * 0.1;
  for (std::size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i) * 0.1;
    if (pattern == "step") {
      p[i] = std::min(300.0, 50.0 * std::floor(t / (period / 7.0)));
    } else if (pattern == "triangle") {
      p[i] = t < period / 2 ? 600.0 * t / period : 600.0 * (period - t) / period;
    } else {
      if (i % 20 == 0) random_level = level(rng);
      p[i] = random_level;
    }
  }
  return p;
}

/// A hysteretic muscle with the paper's columns: length from pressure through a play
/// operator, a fiber signal that depends on length, pressure and load. Runs: patterns x loads.
inline Dataset muscle_data(const std::vector<double>& loads_n, std::size_t rows_per_run,
                           std::uint64_t seed, double noise = 0.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  Dataset d;
  std::int64_t run = 0;
  for (double load : loads_n) {
    for (const char* pattern : {"step", "triangle", "random"}) {
      const auto p = pressure_pattern(pattern, rows_per_run, rng);
      double h = 0.0, lag = 0.0;
      for (std::size_t i = 0; i < rows_per_run; ++i) {
        lag += 0.3 * (p[i] - lag);  // first-order pressure dynamics
        h = play(lag / 300.0, 0.08, h);
        Sample s;
        s.time_s = 0.1 * static_cast<double>(i);
        s.pressure_kpa = lag;
        s.load_n = load;
        s.command_kpa = p[i];
        s.length_mm = 100.0 - 17.0 * h * (1.0 - 0.08 * load) + 0.3 * load;
        s.fiber = 1.0 - 0.004 * (100.0 - s.length_mm) - 0.01 * h * load +
                  0.002 * (lag / 300.0) * load + noise * n01(rng);
        d.append(s, run, pattern);
      }
      ++run;
    }
  }
  return d;
}

/// Inputs and targets of the 3-input, 2-output system.
inline const std::vector<std::string> kSynthInputs = {"a_v", "b_v", "c_kpa"};
inline const std::vector<std::string> kSynthTargets = {"y1_mm", "y2_deg"};

/// Three inputs (random levels every 6 rows, first-order lag), two outputs made by play operators
/// of sums of the inputs: y1 = play(a + b, 0.4), y2 = play(b - c, 0.5) + 0.3 a.
inline Dataset play_system_data(std::size_t runs, std::size_t rows_per_run, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> t, a, b, c, y1, y2, run_col;
  for (std::size_t r = 0; r < runs; ++r) {
    double ta = u(rng), tb = u(rng), tc = u(rng), xa = ta, xb = tb, xc = tc, h1 = 0.0, h2 = 0.0;
    for (std::size_t i = 0; i < rows_per_run; ++i) {
      if (i % 6 == 0) {
        ta = u(rng);
        tb = u(rng);
        tc = u(rng);
      }
      xa += 0.5 * (ta - xa);
      xb += 0.5 * (tb - xb);
      xc += 0.5 * (tc - xc);
      h1 = play(xa + xb, 0.4, h1);
      h2 = play(xb - xc, 0.5, h2);
      t.push_back(0.1 * static_cast<double>(i));
      a.push_back(xa);
      b.push_back(xb);
      c.push_back(xc);
      y1.push_back(h1);
      y2.push_back(h2 + 0.3 * xa);
      run_col.push_back(static_cast<double>(r));
    }
  }
  Dataset d;
  d.set_numeric("time_s", t);
  d.set_numeric("a_v", a);
  d.set_numeric("b_v", b);
  d.set_numeric("c_kpa", c);
  d.set_numeric("y1_mm", y1);
  d.set_numeric("y2_deg", y2);
  d.set_numeric("run", run_col);
  return d;
}

}  // namespace pamctl::test
