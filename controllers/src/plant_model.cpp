// The plant model's maths: presets, validation, the per-step functions, the step kernel on a
// PlantState, and ModelPlant. The plant file is plant_file.cpp, identification identify/.

#include <pamctl/controllers/plant_model.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <pamctl/error.hpp>

#include "plant_detail.hpp"
#include "regulator_stage.hpp"

namespace pamctl {
namespace {

using detail::sigmoid;

double load_fraction(const PlantModel& m, double load_n) noexcept {
  const double f = std::isfinite(load_n) ? load_n / m.load_ref_n : 0.0;
  return std::clamp(f, 0.0, 1.0);
}

std::string num(double v) { return detail::format_number(v); }

}  // namespace

PlantModel PlantModel::nominal() {
  PlantModel m;
  m.dead_time_s = 0.05;
  m.pressure_lag_s = 0.15;
  m.exhaust_lag_s = 0.15;
  m.length_lag_s = 0.08;
  m.offset_mm = 100.0;
  m.load_slope_mm_per_n = 0.6;
  m.load_ref_n = 3.0;
  m.width_kpa = 37.5;
  const double shape[] = {0.2, 1.6, 2.4, 2.2, 1.8, 1.4, 1.0, 0.7, 0.5};  // early contraction
  for (int j = 0; j < 9; ++j) m.centers_kpa.push_back(37.5 * j);
  m.low_load_mm.assign(std::begin(shape), std::end(shape));
  m.high_load_mm.assign(std::begin(shape), std::end(shape));
  // Scale so that l_ss(300 kPa) = 83 mm at 0 N (Section 2.4) and contraction is 15 % smaller
  // at 3 N.
  m.low_load_mm.assign(9, 0.0);
  m.high_load_mm.assign(9, 0.0);
  double unit = 0.0;
  for (int j = 0; j < 9; ++j) {
    m.low_load_mm[j] = shape[j];
    unit += shape[j] * (sigmoid((300.0 - m.centers_kpa[j]) / m.width_kpa) -
                        sigmoid(-m.centers_kpa[j] / m.width_kpa));
  }
  for (int j = 0; j < 9; ++j) {
    m.low_load_mm[j] *= 17.0 / unit;
    m.high_load_mm[j] = 0.85 * m.low_load_mm[j];
  }
  m.source = "nominal";
  return m;
}

PlantModel PlantModel::simulated_rig() {
  // `pamctl simulate --protocol train --seed 1 --rate-hz 100 --out train100.csv` then
  // `pamctl identify --data train100.csv --out plant.json` on the current simulator (100 Hz
  // resolves the 80 ms dead time). Fit: one-step pressure RMSE 0.28 kPa (fill and exhaust
  // lags and the slew-rate limit; 0.30 kPa with one lag). The length dynamics are chosen by
  // the predicted change over pressure holds (IdentifySettings::prediction_horizon_s), which
  // separates the rubber's creep from the braid hysteresis: creep 0.30 (the free-run
  // criterion took 0.45 of hysteresis for creep, and the MPC then overshot steps by 2 mm),
  // free-run length RMSE 0.89 mm without the hysteresis term. The hysteresis term, fitted to the
  // same predicted changes (IdentifySettings::fit_hysteresis), has plays of 0.87-3.83 mm and
  // half its friction at 30 kPa; with it the MPC tracks the triangle and smooth random 20-45 %
  // closer (docs/controllers.md). tests/controllers/test_plant_model.cpp re-identifies and
  // compares.
  PlantModel m;
  m.dead_time_s = 0.08;
  m.pressure_lag_s = 0.297894;
  m.exhaust_lag_s = 0.197507;
  m.lag_blend_kpa = 2;
  m.pressure_rate_kpa_per_s = 500.122;
  m.length_lag_s = 0.112033;
  m.creep_fraction = 0.3;
  m.creep_time_s = 5.44276;
  m.offset_mm = 100.35;
  m.load_slope_mm_per_n = 0.295908;
  m.load_ref_n = 2.62108;
  m.width_kpa = 37.575;
  m.centers_kpa = {0, 37.575, 75.15, 112.725, 150.3, 187.875, 225.45, 263.025, 300.6};
  m.low_load_mm = {0, 5.19273, 14.1607, 0, 0, 0, 0.549511, 1.89839, 0};
  m.high_load_mm = {11.3072, 0, 9.76968, 0, 0, 0, 3.24837, 0.188699, 0};
  m.fit_static_rmse_mm = 1.82193;
  m.fit_simulation_rmse_mm = 0.885319;
  m.hysteresis_play_mm = {0.87, 1.74, 2.61, 3.828};
  m.hysteresis_weights = {0.235991, 0.0987662, 0.0775985, 0.0876677};
  m.hysteresis_pressure_kpa = 30.06;
  m.fit_pressure_rmse_kpa = 0.279998;
  m.source = "simulated_rig";
  return m;
}

namespace {

// The static map's part of PlantModel::validate().
void validate_static_map(const PlantModel& m) {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw ModelError(m.source, field, what);
  };
  if (m.centers_kpa.empty()) fail("static_map.centers_kpa", "expected at least one centre");
  if (m.low_load_mm.size() != m.centers_kpa.size())
    fail("static_map.low_load_mm", "expected " + std::to_string(m.centers_kpa.size()) +
                                       " weights (one per centre), got " +
                                       std::to_string(m.low_load_mm.size()));
  if (m.high_load_mm.size() != m.centers_kpa.size())
    fail("static_map.high_load_mm", "expected " + std::to_string(m.centers_kpa.size()) +
                                        " weights (one per centre), got " +
                                        std::to_string(m.high_load_mm.size()));
  for (std::size_t j = 0; j < m.centers_kpa.size(); ++j) {
    const std::string idx = "[" + std::to_string(j) + "]";
    if (!std::isfinite(m.centers_kpa[j])) fail("static_map.centers_kpa" + idx, "not finite");
    if (!std::isfinite(m.low_load_mm[j]) || m.low_load_mm[j] < 0.0)
      fail("static_map.low_load_mm" + idx,
           "got " + num(m.low_load_mm[j]) + ", expected a finite weight >= 0 (monotone map)");
    if (!std::isfinite(m.high_load_mm[j]) || m.high_load_mm[j] < 0.0)
      fail("static_map.high_load_mm" + idx,
           "got " + num(m.high_load_mm[j]) + ", expected a finite weight >= 0 (monotone map)");
  }
}

// The hysteresis term's part of PlantModel::validate().
void validate_hysteresis(const PlantModel& m) {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw ModelError(m.source, field, what);
  };
  if (m.hysteresis_play_mm.size() > PlantModel::kMaxHysteresisElements)
    fail("hysteresis.play_mm", "got " + std::to_string(m.hysteresis_play_mm.size()) +
                                   " plays, expected at most " +
                                   std::to_string(PlantModel::kMaxHysteresisElements));
  if (m.hysteresis_weights.size() != m.hysteresis_play_mm.size())
    fail("hysteresis.weights", "expected " + std::to_string(m.hysteresis_play_mm.size()) +
                                   " weights (one per play), got " +
                                   std::to_string(m.hysteresis_weights.size()));
  for (std::size_t i = 0; i < m.hysteresis_play_mm.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (!std::isfinite(m.hysteresis_play_mm[i]) || m.hysteresis_play_mm[i] <= 0.0)
      fail("hysteresis.play_mm" + idx,
           "got " + num(m.hysteresis_play_mm[i]) + ", expected a finite half-width > 0 mm");
    if (!std::isfinite(m.hysteresis_weights[i]) || m.hysteresis_weights[i] < 0.0)
      fail("hysteresis.weights" + idx,
           "got " + num(m.hysteresis_weights[i]) + ", expected a finite weight >= 0");
  }
}

}  // namespace

void PlantModel::validate() const {
  validate_file_fields(*this, source);
  validate_static_map(*this);
  validate_hysteresis(*this);
}

double PlantModel::hysteresis_step_mm(double* z_mm, double static_mm,
                                      double pressure_kpa) const noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i < hysteresis_play_mm.size(); ++i) {
    const double r = hysteresis_play_mm[i];
    z_mm[i] = std::clamp(z_mm[i], static_mm - r, static_mm + r);
    sum += hysteresis_weights[i] * (z_mm[i] - static_mm);
  }
  const double p = std::max(0.0, pressure_kpa);
  return p / (p + hysteresis_pressure_kpa) * sum;
}

double PlantModel::regulator_step_kpa(double pressure_kpa, double command_kpa,
                                      double h_s) const noexcept {
  return detail::regulator_stage_limited(pressure_kpa, command_kpa, h_s, 1.0 / pressure_lag_s,
                                         1.0 / exhaust_lag_s, lag_blend_kpa,
                                         pressure_rate_kpa_per_s);
}

double PlantModel::static_length_mm(double p, double load_n) const noexcept {
  const double f = load_fraction(*this, load_n);
  const double load = std::isfinite(load_n) ? load_n : 0.0;
  double l = offset_mm + load_slope_mm_per_n * load;
  for (std::size_t j = 0; j < centers_kpa.size(); ++j) {
    const double w = (1.0 - f) * low_load_mm[j] + f * high_load_mm[j];
    l -= w * (sigmoid((p - centers_kpa[j]) / width_kpa) - sigmoid(-centers_kpa[j] / width_kpa));
  }
  return l;
}

double PlantModel::static_slope_mm_per_kpa(double p, double load_n) const noexcept {
  const double f = load_fraction(*this, load_n);
  double d = 0.0;
  for (std::size_t j = 0; j < centers_kpa.size(); ++j) {
    const double w = (1.0 - f) * low_load_mm[j] + f * high_load_mm[j];
    const double s = sigmoid((p - centers_kpa[j]) / width_kpa);
    d -= w * s * (1.0 - s) / width_kpa;
  }
  return d;
}

double PlantModel::static_curvature_mm_per_kpa2(double p, double load_n) const noexcept {
  const double f = load_fraction(*this, load_n);
  double d = 0.0;
  for (std::size_t j = 0; j < centers_kpa.size(); ++j) {
    const double w = (1.0 - f) * low_load_mm[j] + f * high_load_mm[j];
    const double s = sigmoid((p - centers_kpa[j]) / width_kpa);
    d -= w * s * (1.0 - s) * (1.0 - 2.0 * s) / (width_kpa * width_kpa);
  }
  return d;
}

double PlantModel::inverse_static_kpa(double length_mm, double load_n, double min_kpa,
                                      double max_kpa) const noexcept {
  if (!std::isfinite(length_mm)) return min_kpa;
  double lo = min_kpa;
  double hi = max_kpa;
  // l_ss is non-increasing in p: above l_ss(lo) -> lo, below l_ss(hi) -> hi.
  if (length_mm >= static_length_mm(lo, load_n)) return lo;
  if (length_mm <= static_length_mm(hi, load_n)) return hi;
  // Safeguarded Newton: Newton steps on l_ss(p) = length inside the bracket [lo, hi], a
  // bisection step whenever Newton would leave it or the slope is flat. Converges in a handful
  // of steps where bisection to 1e-9 kPa took about 38 (the MPC calls this N times per tick).
  double p = 0.5 * (lo + hi);
  for (int i = 0; i < 100 && hi - lo > 1e-9; ++i) {
    const double r = static_length_mm(p, load_n) - length_mm;
    if (r == 0.0) return p;
    if (r > 0.0)
      lo = p;  // still too long: more pressure
    else
      hi = p;
    const double slope = static_slope_mm_per_kpa(p, load_n);
    const double newton = slope < 0.0 ? p - r / slope : lo - 1.0;
    const double next = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
    if (std::abs(next - p) < 1e-10) return next;
    p = next;
  }
  return p;
}

// ---------------------------------------------------------------- the step kernel

namespace {

// Steps of at least this length see the whole dead time in the delay line (shorter ones see
// the oldest command it holds).
constexpr double kShortestStepS = 0.001;

// The state's discretisation for steps of dt_s (recomputed only when dt_s changes).
void discretise(const PlantModel& m, PlantState& s, double dt_s) noexcept {
  PlantState::Discretisation& d = s.discretisation;
  if (d.dt_s == dt_s) return;
  d.dt_s = dt_s;
  if (s.hold == LengthHold::kFirstOrder) {
    const detail::HoldWeights hf = detail::first_order_hold(m.length_lag_s, dt_s);
    const detail::HoldWeights hc = detail::first_order_hold(m.creep_time_s, dt_s);
    d.a_fast = hf.a;
    d.w0_fast = hf.w0;
    d.w1_fast = hf.w1;
    d.a_creep = hc.a;
    d.w0_creep = hc.w0;
    d.w1_creep = hc.w1;
  } else {
    d.a_fast = std::exp(-dt_s / m.length_lag_s);
    d.a_creep = std::exp(-dt_s / m.creep_time_s);
    d.w0_fast = d.w0_creep = 0.0;
    d.w1_fast = 1.0 - d.a_fast;
    d.w1_creep = 1.0 - d.a_creep;
  }
  // The dead time as whole steps and a fraction (as the MPC's regulator rows).
  const double delay = m.dead_time_s / dt_s;
  d.delay_steps = static_cast<std::size_t>(std::floor(delay + 1e-9));
  d.delay_fraction = std::max(0.0, delay - static_cast<double>(d.delay_steps));
}

// The command pushed `age` steps ago (0: this step's), the oldest held beyond the line.
double delayed_command(const PlantState& s, std::size_t age) noexcept {
  const std::size_t n = s.delay_kpa.size();
  const std::size_t a = std::min(age, n - 1);
  return s.delay_kpa[(s.delay_head + n - a) % n];
}

}  // namespace

PlantState PlantModel::make_state(LengthHold hold) const {
  PlantState s;
  s.hold = hold;
  s.delay_kpa.assign(static_cast<std::size_t>(std::ceil(dead_time_s / kShortestStepS)) + 2, 0.0);
  reset(s, 0.0, 0.0, 0.0);
  return s;
}

void PlantModel::reset(PlantState& s, double pressure_kpa, double load_n,
                       double command_kpa) const noexcept {
  s.pressure_kpa = pressure_kpa;
  s.static_mm = static_length_mm(pressure_kpa, load_n);
  s.fast_mm = s.static_mm;
  s.creep_mm = s.static_mm;
  s.hysteresis_mm = 0.0;
  s.play_mm.fill(s.static_mm);
  std::fill(s.delay_kpa.begin(), s.delay_kpa.end(), command_kpa);
  s.delay_head = 0;
}

Status PlantModel::step(PlantState& s, double command_kpa, double load_n,
                        double dt_s) const noexcept {
  if (!(std::isfinite(dt_s) && dt_s > 0.0) || !std::isfinite(command_kpa))
    return Status::kInvalidInput;
  discretise(*this, s, dt_s);
  const PlantState::Discretisation& d = s.discretisation;
  s.delay_head = (s.delay_head + 1) % s.delay_kpa.size();
  s.delay_kpa[s.delay_head] = command_kpa;
  // The older command for the dead time's fraction of the step, then the newer one.
  double p = s.pressure_kpa;
  if (d.delay_fraction > 1e-9)
    p = regulator_step_kpa(p, delayed_command(s, d.delay_steps + 1), d.delay_fraction * dt_s);
  p = regulator_step_kpa(p, delayed_command(s, d.delay_steps), (1.0 - d.delay_fraction) * dt_s);
  return follow_pressure(s, p, load_n, dt_s);
}

Status PlantModel::follow_pressure(PlantState& s, double pressure_kpa, double load_n,
                                   double dt_s) const noexcept {
  if (!(std::isfinite(dt_s) && dt_s > 0.0) || !std::isfinite(pressure_kpa))
    return Status::kInvalidInput;
  discretise(*this, s, dt_s);
  const PlantState::Discretisation& d = s.discretisation;
  const double lss = static_length_mm(pressure_kpa, load_n);
  if (s.hold == LengthHold::kFirstOrder) {
    s.fast_mm = d.a_fast * s.fast_mm + d.w0_fast * s.static_mm + d.w1_fast * lss;
    s.creep_mm = d.a_creep * s.creep_mm + d.w0_creep * s.static_mm + d.w1_creep * lss;
  } else {
    s.fast_mm = d.a_fast * s.fast_mm + d.w1_fast * lss;
    s.creep_mm = d.a_creep * s.creep_mm + d.w1_creep * lss;
  }
  s.pressure_kpa = pressure_kpa;
  s.static_mm = lss;
  s.hysteresis_mm = hysteresis_step_mm(s.play_mm.data(), lss, pressure_kpa);
  return Status::kOk;
}

double PlantModel::dynamic_length_mm(const PlantState& s) const noexcept {
  return (1.0 - creep_fraction) * s.fast_mm + creep_fraction * s.creep_mm;
}

double PlantModel::length_mm(const PlantState& s) const noexcept {
  return dynamic_length_mm(s) + s.hysteresis_mm;
}

// ---------------------------------------------------------------- ModelPlant

namespace {
constexpr double kPlantStepS = 0.001;
}

ModelPlant::ModelPlant(PlantModel model, double length_noise_mm, double pressure_noise_kpa)
    : model_(std::move(model)),
      length_noise_mm_(length_noise_mm),
      pressure_noise_kpa_(pressure_noise_kpa) {
  model_.validate();
  state_ = model_.make_state(LengthHold::kZeroOrder);
  reset(0);
}

void ModelPlant::reset(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  time_s_ = 0.0;
  model_.reset(state_, 0.0, profile_.at(0.0), 0.0);
}

Sample ModelPlant::step(double command_kpa, double dt_s) noexcept {
  const double u_cmd = std::isfinite(command_kpa) ? std::clamp(command_kpa, 0.0, 300.0) : 0.0;
  const long n = std::max(1L, std::lround(dt_s / kPlantStepS));
  const double h = dt_s / static_cast<double>(n);
  for (long i = 0; i < n; ++i) {
    time_s_ += h;
    (void)model_.step(state_, u_cmd, profile_.at(time_s_), h);  // h > 0 unless dt_s is not
  }
  Sample s;
  s.time_s = time_s_;
  s.command_kpa = command_kpa;
  s.load_n = profile_.at(time_s_);
  s.pressure_kpa = state_.pressure_kpa + pressure_noise_kpa_ * normal_(rng_);
  s.length_mm = model_.length_mm(state_) + length_noise_mm_ * normal_(rng_);
  return s;
}

}  // namespace pamctl
