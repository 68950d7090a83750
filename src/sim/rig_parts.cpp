#include <pamctl/sim/detail/rig_parts.hpp>

#include <cstdio>

#include <pamctl/error.hpp>

#include "sim_checks.hpp"

namespace pamctl::sim_detail {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void check_elements(const std::array<double, kHysteresisElements>& values,
                    const std::string& field) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]) || values[i] < 0.0)
      throw ConfigError(field + "[" + std::to_string(i) + "]",
                        "expected a finite value >= 0, found " + num(values[i]));
}

Regulator::Regulator(const RegulatorParams& p, double internal_rate_hz) : p_(p) {
  const auto delay = static_cast<std::size_t>(std::lround(p.dead_time_s * internal_rate_hz));
  delay_line_.assign(delay + 1, 0.0);
}

void Regulator::reset() noexcept {
  std::fill(delay_line_.begin(), delay_line_.end(), 0.0);
  pos_ = 0;
  pressure_kpa_ = 0.0;
}

double Regulator::step(double command_kpa, double h_s) noexcept {
  delay_line_[pos_] = command_kpa;
  pos_ = (pos_ + 1) % delay_line_.size();
  const double delayed = delay_line_[pos_];
  const double tau = delayed > pressure_kpa_ ? p_.fill_time_constant_s : p_.exhaust_time_constant_s;
  double dp = (delayed - pressure_kpa_) * (1.0 - std::exp(-h_s / tau));
  const double max_dp = p_.rate_limit_kpa_per_s * h_s;
  dp = std::clamp(dp, -max_dp, max_dp);
  pressure_kpa_ = std::clamp(pressure_kpa_ + dp, 0.0, p_.max_pressure_kpa);
  return pressure_kpa_;
}

void Fiber::reset(double tension_n, double drift) noexcept {
  micro_y_.fill(0.0);
  micro_pressure_kpa_ = 0.0;
  peak_kpa_ = 0.0;
  micro_slow_db_ = micro_equilibrium_db(tension_n);
  drift_ = drift;
}

void Fiber::step(double pressure_kpa, double tension_n, double h_s, double drift_normal) noexcept {
  // The fiber's own hysteresis on pressure, the Mullins-like peak memory, creep.
  double ph =
      (1.0 - p_.micro_weights[0] - p_.micro_weights[1] - p_.micro_weights[2]) * pressure_kpa;
  for (std::size_t i = 0; i < kHysteresisElements; ++i) {
    micro_y_[i] = play(micro_y_[i], pressure_kpa, p_.micro_play_kpa[i]);
    ph += p_.micro_weights[i] * micro_y_[i];
  }
  micro_pressure_kpa_ = std::max(ph, 0.0);
  if (micro_pressure_kpa_ > peak_kpa_)
    peak_kpa_ = micro_pressure_kpa_;
  else
    peak_kpa_ += (micro_pressure_kpa_ - peak_kpa_) * (h_s / p_.memory_recovery_s);
  micro_slow_db_ += (micro_equilibrium_db(tension_n) - micro_slow_db_) *
                    (1.0 - std::exp(-h_s / p_.creep_time_constant_s));

  // LED drift: Ornstein-Uhlenbeck process with the given stationary std and correlation time.
  const double a = h_s / p_.led_drift_time_s;
  drift_ += -a * drift_ + p_.led_drift_fraction * std::sqrt(2.0 * a) * drift_normal;
}

double Fiber::micro_equilibrium_db(double tension_n) const noexcept {
  const double t = tension_n;
  const double ph = std::max(micro_pressure_kpa_, 0.0);
  const double rel = ph / p_.reference_pressure_kpa;
  const double load_db = p_.load_gain_db_per_n * t / (1.0 + t / p_.load_saturation_n) *
                         (1.0 + p_.load_pressure_coupling * rel);
  const double pressure_db = p_.pressure_gain_db * std::pow(rel, p_.pressure_exponent);
  // Mullins-like memory: below the largest pressure seen, the fiber sits less tightly in the
  // braid crossings than on the virgin (first) loading.
  const double below = peak_kpa_ > 1e-9 ? 1.0 - std::min(ph / peak_kpa_, 1.0) : 0.0;
  return (load_db + pressure_db) * (1.0 - p_.memory_softening * below);
}

double Fiber::bend_radius_mm(double length_mm) const noexcept {
  // Eq. 1: radius of curvature of the helical fiber of a braid of constant fiber length.
  const double th = p_.theta0_deg * kPi / 180.0;
  const double c = (length_mm / p_.l0_mm) * std::cos(th);
  const double s2 = std::max(1.0 - c * c, 1e-6);
  return p_.r0_mm / (std::sin(th) * std::sqrt(s2));
}

double Fiber::true_v(double length_mm, double tension_n) const noexcept {
  const double macro_db =
      p_.macro_gain_db * std::exp(-bend_radius_mm(length_mm) / p_.macro_radius_mm);
  const double micro_eq = micro_equilibrium_db(tension_n);
  const double micro_db = (1.0 - p_.creep_fraction) * micro_eq + p_.creep_fraction * micro_slow_db_;
  return p_.led_volts * (1.0 + drift_) * std::pow(10.0, -(macro_db + micro_db) / 10.0);
}

double Fiber::read(double true_v, double noise_normal) const noexcept {
  double v = true_v + p_.detector_noise_v * noise_normal;
  if (p_.adc_bits > 0) {
    const double levels = std::ldexp(1.0, p_.adc_bits) - 1.0;
    const double code = std::clamp(std::round(v / p_.adc_full_scale_v * levels), 0.0, levels);
    v = code * p_.adc_full_scale_v / levels;
  }
  return v;
}

}  // namespace pamctl::sim_detail
