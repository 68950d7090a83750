// The data identify_plant() fits: the needed columns, and the rows, with short dropouts
// bridged by interpolation and longer ones splitting their run.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <pamctl/error.hpp>
#include <pamctl/names.hpp>
#include <pamctl/rig_log.hpp>

#include "../plant_detail.hpp"
#include "identify.hpp"

namespace pamctl::identify {
namespace {

// Throws DataError unless `data` has the columns the fit needs (command_kpa when `fit_reg`).
void check_columns(const Dataset& data, const std::string& name, bool fit_reg) {
  for (const char* c : {col::kTime, col::kPressure, col::kLoad, col::kLength}) {
    if (data.has_numeric(c)) continue;
    // The columns the data have, and the nearest one (a misspelt header).
    const std::vector<std::string> names = data.column_names();
    std::string found;
    for (const auto& n : names) found += (found.empty() ? "'" : ", '") + n + "'";
    const std::string near = nearest_name(c, names);
    throw DataError(name, 0, c,
                    "identification needs column '" + std::string(c) + "', found the columns " +
                        found +
                        (near.empty() ? "" : " (found '" + near + "': did you mean '" + c + "'?)"));
  }
  if (fit_reg && !data.has_numeric(col::kCommand))
    throw DataError(name, 0, col::kCommand,
                    "identification fits the regulator from column 'command_kpa' to "
                    "'pressure_kpa', and the data have no 'command_kpa'; to identify the rest "
                    "from the pressure alone, take the regulator from another plant model "
                    "(pamctl identify --regulator-from PLANT.json; "
                    "IdentifySettings::regulator_from)");
}

// Collects the pieces of the runs into a FitData, row by row.
class Collector {
 public:
  Collector(const Dataset& data, bool fit_reg, double max_gap_s, FitData& out)
      : t_(data.numeric(col::kTime)),
        u_(data.has_numeric(col::kCommand) ? data.numeric(col::kCommand) : no_commands()),
        p_(data.numeric(col::kPressure)),
        f_(data.numeric(col::kLoad)),
        l_(data.numeric(col::kLength)),
        fit_reg_(fit_reg),
        max_gap_s_(max_gap_s),
        out_(out) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    out_.p_lo = out_.f_lo = kInf;
    out_.p_hi = out_.f_hi = -kInf;
    // Every row kept has a command: when the regulator is fitted, rows without one are left
    // out; with a given regulator the commands are only used (to check it) if complete.
    out_.have_commands = fit_reg || (!u_.empty() && std::all_of(u_.begin(), u_.end(), [](double v) {
                           return std::isfinite(v);
                         }));
  }

  void run(const RunRange& rr) {
    for (std::size_t i = rr.begin; i < rr.end;) {
      if (missing(i) == nullptr) {
        keep(t_[i], out_.have_commands ? u_[i] : 0.0, p_[i], f_[i], l_[i]);
        ++i;
        continue;
      }
      // A gap [i, j): rows missing something, up to the next complete row j of the run.
      std::size_t j = i;
      bool timed = true;
      while (j < rr.end && missing(j) != nullptr) {
        timed = timed && std::isfinite(t_[j]);
        ++j;
      }
      if (out_.first_missing < 0) {
        out_.first_missing = static_cast<long>(i);
        out_.first_column = missing(i);
      }
      const bool bridge = timed && !r_.t.empty() && j < rr.end && t_[j] - r_.t.back() <= max_gap_s_;
      if (bridge) {
        bridge_gap(i, j);
      } else {
        out_.skipped += j - i;
        close_piece();
      }
      i = j;
    }
    close_piece();
  }

  std::vector<double>& steps() { return dts_; }

 private:
  static const std::vector<double>& no_commands() {
    static const std::vector<double> kNone;
    return kNone;
  }
  // The first value row i misses (nullptr: complete); a missing time cannot be bridged.
  const char* missing(std::size_t i) const {
    return !std::isfinite(t_[i])               ? col::kTime
           : fit_reg_ && !std::isfinite(u_[i]) ? col::kCommand
           : !std::isfinite(p_[i])             ? col::kPressure
           : !std::isfinite(f_[i])             ? col::kLoad
           : !std::isfinite(l_[i])             ? col::kLength
                                               : nullptr;
  }
  void keep(double ti, double ui, double pi, double fi, double li) {
    if (!r_.t.empty()) dts_.push_back(ti - r_.t.back());
    r_.t.push_back(ti);
    if (out_.have_commands) r_.u.push_back(ui);
    r_.p.push_back(pi);
    r_.f.push_back(fi);
    r_.l.push_back(li);
    out_.p_max = std::max(out_.p_max, pi);
    out_.f_max = std::max(out_.f_max, fi);
    out_.p_lo = std::min(out_.p_lo, pi);
    out_.p_hi = std::max(out_.p_hi, pi);
    out_.f_lo = std::min(out_.f_lo, fi);
    out_.f_hi = std::max(out_.f_hi, fi);
  }
  // Linear in time between the last kept row before the gap [i, j) and row j, for each value
  // a row misses (the anchors are taken before the gap's rows are kept).
  void bridge_gap(std::size_t i, std::size_t j) {
    const bool hc = out_.have_commands;
    const double t0 = r_.t.back(), t1 = t_[j];
    const double u0 = hc ? r_.u.back() : 0.0, p0 = r_.p.back(), f0 = r_.f.back(), l0 = r_.l.back();
    const auto fill = [&](double v, double v0, double v1, double ti) {
      return std::isfinite(v) ? v : v0 + (v1 - v0) * (ti - t0) / (t1 - t0);
    };
    for (std::size_t k = i; k < j; ++k)
      keep(t_[k], hc ? fill(u_[k], u0, u_[j], t_[k]) : 0.0, fill(p_[k], p0, p_[j], t_[k]),
           fill(f_[k], f0, f_[j], t_[k]), fill(l_[k], l0, l_[j], t_[k]));
    out_.interpolated += j - i;
  }
  // A gap too long to bridge ends the piece of the run before it.
  void close_piece() {
    if (r_.t.size() >= 3) out_.runs.push_back(std::move(r_));
    r_ = RunData{};
  }

  const std::vector<double>& t_;
  const std::vector<double>& u_;
  const std::vector<double>& p_;
  const std::vector<double>& f_;
  const std::vector<double>& l_;
  bool fit_reg_;
  double max_gap_s_;
  FitData& out_;
  RunData r_;                // the piece being collected
  std::vector<double> dts_;  // time steps within pieces
};

}  // namespace

FitData collect_runs(const Dataset& data, const std::string& name,
                     const IdentifySettings& settings) {
  // The regulator is fitted from the commands to the measured pressure, unless it is given.
  const bool fit_reg = !settings.regulator_from;
  check_columns(data, name, fit_reg);
  FitData out;
  Collector collect(data, fit_reg, settings.max_gap_s, out);
  for (const RunRange& rr : data.runs()) collect.run(rr);
  std::vector<double>& dts = collect.steps();
  if (dts.size() < 50)
    throw DataError(name, 0, col::kTime,
                    "identification needs at least 50 rows, got " +
                        std::to_string(dts.size() + out.runs.size()));
  std::nth_element(dts.begin(), dts.begin() + static_cast<long>(dts.size() / 2), dts.end());
  out.ts = dts[dts.size() / 2];
  if (!(out.ts > 0.0)) throw DataError(name, 0, col::kTime, "time_s does not increase");
  if (out.p_max < 50.0)
    throw DataError(name, 0, col::kPressure,
                    "the pressure never exceeds " + detail::format_number(out.p_max) +
                        " kPa; identification needs data spanning at least 0-50 kPa");
  return out;
}

}  // namespace pamctl::identify
