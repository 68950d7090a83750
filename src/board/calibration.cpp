#include <pamctl/board/calibration.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include <pamctl/board/rig_recording.hpp>
#include <pamctl/error.hpp>
#include <pamctl/names.hpp>

namespace pamctl::board {
namespace {

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

const std::vector<double>& column(const Dataset& d, const std::string& file,
                                  const std::string& name, const std::string& why) {
  if (!d.has_numeric(name)) {
    std::string found;
    for (const std::string& c : d.column_names()) found += (found.empty() ? "'" : ", '") + c + "'";
    throw DataError(file, 0, name,
                    "the recording has no numeric column '" + name + "' (" + why +
                        "); found the columns " + found);
  }
  return d.numeric(name);
}

// The checks every fit passes before it is used: enough levels, known values that vary, a
// residual within the threshold.
void check_fit(const LineFit& fit, const std::string& file, const std::string& what,
               const std::string& x_name, const std::string& y_name, const char* unit,
               const CalibrationSettings& settings) {
  if (fit.levels < 2)
    throw DataError(file, 0, x_name,
                    what + ": found " + std::to_string(fit.levels) + " distinct value(s) of '" +
                        x_name + "' (" + number_text(fit.x_min) +
                        "); expected at least 2 distinct count levels (record at more than one "
                        "pressure, weight or length)");
  if (fit.value_span == 0.0)
    throw DataError(file, 0, y_name,
                    what + ": every known value is " + number_text(fit.offset) + " " + unit +
                        "; expected known values that vary with the counts (a degenerate fit)");
  if (!(std::isfinite(fit.scale) && fit.scale != 0.0 && std::isfinite(fit.offset)))
    throw DataError(file, 0, y_name,
                    what + ": the fit is degenerate (scale " + number_text(fit.scale) +
                        "); expected a finite, non-zero scale");
  const double limit = settings.max_rms_fraction * fit.value_span;
  if (!(fit.rms <= limit))
    throw DataError(file, 0, y_name,
                    what + ": poor fit: residual RMS " + number_text(fit.rms) + " " + unit +
                        " (max " + number_text(fit.max_abs) + ", R^2 " + number_text(fit.r2) +
                        ") exceeds " + number_text(100.0 * settings.max_rms_fraction) +
                        " % of the known values' span " + number_text(fit.value_span) + " " + unit +
                        " (" + number_text(limit) + " " + unit +
                        "); expected a linear sensor read at the same moment as its reference "
                        "(raise the limit with --max-residual-pct if this is what it is)");
}

// The regulator: the mean calibrated pressure of the settled rows of each staircase step.
RegulatorCalibration fit_regulator(const Dataset& d, const std::string& file,
                                   const ChannelMap& pressure,
                                   const CalibrationSettings& settings) {
  const auto& time = column(d, file, col::kTime, "the regulator fit needs the time");
  const auto& setpoint =
      column(d, file, "setpoint_counts", "the regulator fit needs the setpoint counts");
  const auto& counts =
      column(d, file, "pressure_counts", "the regulator fit needs the pressure counts");
  std::vector<double> x, y;
  RegulatorCalibration r;
  std::size_t begin = 0;
  while (begin < d.rows()) {
    std::size_t end = begin;
    while (end < d.rows() && setpoint[end] == setpoint[begin]) ++end;
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = begin; i < end; ++i)
      // 1e-9 s: rows written with one decimal (0.6 - 0.4 < 0.2 in doubles) still count
      if (time[i] - time[begin] >= settings.settle_s - 1e-9) {
        sum += pressure.scale * counts[i] + pressure.offset;
        ++n;
      }
    if (n > 0 && setpoint[begin] > 0.0) {  // a vented step says nothing of kPa per count
      x.push_back(setpoint[begin]);
      y.push_back(sum / static_cast<double>(n));
      r.rows += n;
    }
    begin = end;
  }
  if (x.size() < 2)
    throw DataError(file, 0, "setpoint_counts",
                    "regulator fit: found " + std::to_string(x.size()) +
                        " step(s) with a non-zero setpoint held longer than --settle-s " +
                        number_text(settings.settle_s) +
                        " s; expected at least 2 (record a staircase with longer holds)");
  r.fit = fit_line(x, y, true);
  check_fit(r.fit, file, "regulator fit (settled pressure vs setpoint_counts)", "setpoint_counts",
            "pressure_counts", "kPa", settings);
  return r;
}

}  // namespace

LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y, bool through_origin) {
  LineFit f;
  f.points = x.size();
  if (x.empty() || x.size() != y.size()) {
    f.scale = std::nan("");
    return f;
  }
  const double n = static_cast<double>(x.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (through_origin) {
    double xx = 0.0, xy = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      xx += x[i] * x[i];
      xy += x[i] * y[i];
    }
    f.scale = xy / xx;
    f.offset = 0.0;
  } else {
    f.scale = sxy / sxx;
    f.offset = my - f.scale * mx;
  }
  const auto [xmin, xmax] = std::minmax_element(x.begin(), x.end());
  const auto [ymin, ymax] = std::minmax_element(y.begin(), y.end());
  f.x_min = *xmin;
  f.x_max = *xmax;
  f.value_span = *ymax - *ymin;
  f.levels = std::set<double>(x.begin(), x.end()).size();
  double ss = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double r = y[i] - (f.scale * x[i] + f.offset);
    ss += r * r;
    f.max_abs = std::max(f.max_abs, std::abs(r));
  }
  f.rms = std::sqrt(ss / n);
  f.r2 = syy > 0.0 ? 1.0 - ss / syy : std::nan("");
  return f;
}

std::string counts_column_of(const std::string& channel) {
  const RigChannel* c = find_rig_channel(channel);
  return c == nullptr ? std::string() : counts_column(c->wire_id);
}

RigCalibration calibrate_rig(const Dataset& recording, const std::string& name,
                             const std::vector<KnownColumn>& known, bool fit_regulator_too,
                             const RigConfig& base, const CalibrationSettings& settings) {
  settings.validate();
  base.validate();
  RigCalibration out;
  out.config = base;
  for (std::size_t i = 0; i < known.size(); ++i) {
    const KnownColumn& k = known[i];
    const RigChannel* info = find_rig_channel(k.channel);
    const std::string field = "known[" + std::to_string(i) + "]";
    if (info == nullptr)
      throw ConfigError(field, "channel '" + k.channel +
                                   "' is not a rig-config channel; expected " +
                                   join_names(rig_channel_names()));
    for (std::size_t j = 0; j < i; ++j)
      if (known[j].channel == k.channel)
        throw ConfigError(field, "channel '" + k.channel + "' is given twice; expected each once");
    const std::string counts = counts_column(info->wire_id);
    const auto& x =
        column(recording, name, counts, std::string("the counts of channel ") + info->name);
    const auto& y = column(recording, name, k.column, "the known values of channel " + k.channel);
    ChannelCalibration c;
    c.channel = info->name;
    c.counts_column = counts;
    c.known_column = k.column;
    c.unit = info->unit;
    c.fit = fit_line(x, y);
    check_fit(c.fit, name, c.channel + " from '" + c.counts_column + "' against '" + k.column + "'",
              c.counts_column, k.column, info->unit, settings);
    ChannelMap& m = out.config.*(info->map);
    m.scale = c.fit.scale;
    m.offset = c.fit.offset;
    if (m.channel == 0) m.channel = info->wire_id;  // calibrated: so it is wired
    out.channels.push_back(std::move(c));
  }
  if (fit_regulator_too) {
    out.regulator = fit_regulator(recording, name, out.config.pressure_kpa, settings);
    out.regulator_fitted = true;
    out.config.regulator_kpa_per_count = out.regulator.fit.scale;
  }
  out.config.validate();
  return out;
}

}  // namespace pamctl::board
