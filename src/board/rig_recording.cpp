#include <pamctl/board/rig_recording.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

#include <pamctl/command_timing.hpp>
#include <pamctl/error.hpp>

namespace pamctl::board {
namespace {

// BoardPlant::health()'s reason for a step without a sample.
constexpr const char* kSilentReason = "no sample from the board (silent or unplugged)";
constexpr double kMaxSilenceS = 0.5;

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

const char* counts_column(std::uint8_t channel) {
  switch (channel) {
    case PAMCTL_WIRE_CH_PRESSURE:
      return "pressure_counts";
    case PAMCTL_WIRE_CH_FIBER:
      return "fiber_counts";
    case PAMCTL_WIRE_CH_LOAD:
      return "load_counts";
    case PAMCTL_WIRE_CH_LASER:
      return "laser_counts";
    default:
      return "";
  }
}

std::vector<double> StaircaseSettings::default_levels_kpa(const RigConfig& config) {
  std::vector<double> levels;
  for (const double f : {0.0, 0.2, 0.4, 0.6, 0.8}) levels.push_back(f * config.max_kpa);
  return levels;
}

void StaircaseSettings::validate(const RigConfig& config) const {
  if (levels_kpa.size() < 2)
    throw ConfigError("StaircaseSettings.levels_kpa",
                      "has " + std::to_string(levels_kpa.size()) +
                          " level(s); expected at least 2 (a fit needs two pressures)");
  for (std::size_t i = 0; i < levels_kpa.size(); ++i)
    if (!(levels_kpa[i] >= 0.0 && levels_kpa[i] <= config.max_kpa))
      throw ConfigError("StaircaseSettings.levels_kpa[" + std::to_string(i) + "]",
                        "is " + number_text(levels_kpa[i]) + " kPa, expected 0 ... " +
                            number_text(config.max_kpa) + " kPa (the rig config's max_kpa)");
  if (!(hold_s >= 0.1 && hold_s <= 600.0))
    throw ConfigError("StaircaseSettings.hold_s",
                      "is " + number_text(hold_s) + " s, expected 0.1 ... 600 s");
}

Dataset record_staircase(BoardPlant& plant, const StaircaseSettings& settings,
                         const std::atomic<bool>* stop) {
  const RigConfig& config = plant.config();
  settings.validate(config);
  const Hello hello = plant.status().hello;
  const double dt_s = 1.0 / config.rate_hz;
  const auto per_level = static_cast<std::size_t>(std::ceil(settings.hold_s * config.rate_hz));
  const std::size_t rows = per_level * settings.levels_kpa.size();
  // Every column sized before the first step: the loop only stores.
  std::vector<double> time_s, board_us, flags, setpoint, command;
  std::vector<std::vector<double>> counts(hello.channel_count);
  for (auto* v : {&time_s, &board_us, &flags, &setpoint, &command}) v->reserve(rows);
  for (auto& v : counts) v.reserve(rows);

  plant.reset(0);  // vented, the clock from 0
  double silent_s = 0.0;
  std::uint64_t missed = 0;
  for (const double level : settings.levels_kpa) {
    for (std::size_t k = 0; k < per_level; ++k) {
      if (stop != nullptr && stop->load()) break;
      const std::uint64_t timeouts = plant.status().timeouts;
      (void)plant.step(level, dt_s);
      const PlantHealth h = plant.health();
      // A step without a sample (a late board, a busy PC) loses one row, not the recording;
      // a board silent for longer than kMaxSilenceS, a vanished line, a CRC storm or a
      // restart (the board vented) end it.
      const bool silent =
          plant.status().timeouts != timeouts && std::strcmp(h.reason, kSilentReason) == 0;
      silent_s = silent ? silent_s + dt_s : 0.0;
      if (!h.ok && !(silent && silent_s < kMaxSilenceS)) {
        const double at_s = plant.time_s();
        plant.reset(0);
        throw IoError(std::string("the board faulted during the recording at ") +
                      number_text(level) + " kPa, " + number_text(at_s) + " s in: " + h.reason +
                      "; nothing was recorded");
      }
      if (silent) {
        ++missed;
        continue;
      }
      const SampleFrame& f = plant.last_frame();
      time_s.push_back(plant.time_s());
      board_us.push_back(f.board_time_us);
      flags.push_back(f.flags);
      setpoint.push_back(plant.last_setpoint_counts());
      command.push_back(level);
      for (std::size_t c = 0; c < counts.size(); ++c)
        counts[c].push_back(c < f.channel_count ? f.counts[c] : std::nan(""));
    }
  }
  plant.reset(0);

  Dataset d;
  d.set_numeric(col::kTime, std::move(time_s));
  d.set_numeric("board_time_us", std::move(board_us));
  d.set_numeric("flags", std::move(flags));
  d.set_numeric("setpoint_counts", std::move(setpoint));
  d.set_numeric(col::kCommand, std::move(command));
  for (std::size_t c = 0; c < counts.size(); ++c) {
    std::string name = counts_column(hello.channels[c]);
    if (name.empty()) name = "channel" + std::to_string(hello.channels[c]) + "_counts";
    d.set_numeric(name, std::move(counts[c]));
  }
  char firmware[16];
  std::snprintf(firmware, sizeof firmware, "%u.%u.%u", hello.firmware_major, hello.firmware_minor,
                hello.firmware_patch);
  d.metadata = {{"firmware", firmware},
                {"rate_hz", std::to_string(hello.rate_hz)},
                {"adc_bits", std::to_string(hello.adc_bits)},
                {"setpoint_max", std::to_string(hello.setpoint_max)},
                {"hold_s", number_text(settings.hold_s)},
                {"missed_samples", std::to_string(missed)}};
  mark_command_timing(d.metadata);  // a row: the sample after a step at its level
  return d;
}

}  // namespace pamctl::board
