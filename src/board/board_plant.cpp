#include <pamctl/board/board_plant.hpp>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <pamctl/error.hpp>
#include <pamctl/file_io.hpp>
#include <pamctl/names.hpp>

namespace pamctl::board {
namespace {

using Clock = std::chrono::steady_clock;

const char* channel_name(std::uint8_t id) {
  switch (id) {
    case PAMCTL_WIRE_CH_PRESSURE:
      return "pressure";
    case PAMCTL_WIRE_CH_FIBER:
      return "fiber";
    case PAMCTL_WIRE_CH_LOAD:
      return "load";
    case PAMCTL_WIRE_CH_LASER:
      return "laser";
    default:
      return "unknown";
  }
}

speed_t baud_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    default:
      return 0;
  }
}

void check_map(const ChannelMap& m, const char* field) {
  if (!(std::isfinite(m.scale) && m.scale != 0.0 && std::isfinite(m.offset)))
    throw ConfigError(std::string("RigConfig.") + field,
                      "expected a finite, non-zero scale and a finite offset");
  if (m.channel > PAMCTL_WIRE_MAX_CHANNELS)
    throw ConfigError(std::string("RigConfig.") + field + ".channel",
                      "is " + std::to_string(m.channel) + ", expected 0 (not wired) ... 8");
}

}  // namespace

void RigConfig::validate() const {
  if (!(rate_hz >= 1.0 && rate_hz <= 1000.0))
    throw ConfigError("RigConfig.rate_hz",
                      "is " + std::to_string(rate_hz) + ", expected 1 ... 1000");
  if (watchdog_ms < 1) throw ConfigError("RigConfig.watchdog_ms", "is 0, expected at least 1 ms");
  if (baud_constant(baud) == 0)
    throw ConfigError("RigConfig.baud",
                      "is " + std::to_string(baud) +
                          ", expected one of 9600 19200 38400 57600 115200 230400 460800 500000 "
                          "921600 1000000 2000000");
  check_map(pressure_kpa, "pressure_kpa");
  check_map(fiber, "fiber");
  check_map(load_n, "load_n");
  check_map(length_mm, "length_mm");
  if (pressure_kpa.channel == 0 || fiber.channel == 0)
    throw ConfigError("RigConfig.pressure_kpa/fiber",
                      "the estimators need both: expected channels");
  if (!(std::isfinite(regulator_kpa_per_count) && regulator_kpa_per_count > 0.0))
    throw ConfigError("RigConfig.regulator_kpa_per_count", "expected a finite number > 0");
  if (!(max_kpa > 0.0 && max_kpa <= 300.0))
    throw ConfigError("RigConfig.max_kpa", "is " + std::to_string(max_kpa) + ", expected (0, 300]");
}

const std::array<RigChannel, 4>& rig_channels() noexcept {
  static const std::array<RigChannel, 4> channels = {{
      {"pressure_kpa", "kPa", &RigConfig::pressure_kpa, PAMCTL_WIRE_CH_PRESSURE},
      {"fiber", "V", &RigConfig::fiber, PAMCTL_WIRE_CH_FIBER},
      {"load_n", "N", &RigConfig::load_n, PAMCTL_WIRE_CH_LOAD},
      {"length_mm", "mm", &RigConfig::length_mm, PAMCTL_WIRE_CH_LASER},
  }};
  return channels;
}

const RigChannel* find_rig_channel(const std::string& name) noexcept {
  for (const RigChannel& c : rig_channels())
    if (name == c.name) return &c;
  return nullptr;
}

std::vector<std::string> rig_channel_names() {
  std::vector<std::string> names;
  for (const RigChannel& c : rig_channels()) names.emplace_back(c.name);
  return names;
}

RigConfig load_rig_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ModelError(path, "", "cannot open the rig config for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw ModelError(path, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("format", "") != "pamctl-rig")
    throw ModelError(path, "format", "expected \"pamctl-rig\" (a rig config file)");
  // Every key is one the format has: a misspelt one ("rate_hzz") is refused, not ignored.
  // `calibration` is the record `pamctl rig calibrate` writes beside the fields (not read).
  const auto known_keys = [&](const nlohmann::json& o, const std::string& where,
                              std::initializer_list<const char*> keys) {
    for (auto it = o.begin(); it != o.end(); ++it) {
      if (std::any_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
        continue;
      std::string list;
      for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
      throw ModelError(path, where.empty() ? it.key() : where + "." + it.key(),
                       "unknown field; expected one of " + list);
    }
  };
  known_keys(j, "",
             {"format", "rate_hz", "watchdog_ms", "baud", "channels", "regulator", "calibration"});
  RigConfig c;
  const auto number = [&](const nlohmann::json& o, const char* key, const std::string& field,
                          double& out) {
    if (!o.contains(key)) return;
    if (!o[key].is_number())
      throw ModelError(path, field, "expected a number, found " + o[key].dump());
    out = o[key].get<double>();
  };
  // A whole number in [lo, hi] (checked before it is narrowed: 300 must not become 44).
  const auto whole = [&](const nlohmann::json& o, const char* key, const std::string& field,
                         double lo, double hi, const char* unit, double& out) {
    number(o, key, field, out);
    if (out >= lo && out <= hi && std::trunc(out) == out) return;
    char what[160];
    std::snprintf(what, sizeof what, "expected a whole number %.10g ... %.10g%s, found %.10g", lo,
                  hi, unit, out);
    throw ModelError(path, field, what);
  };
  double v = c.rate_hz;
  number(j, "rate_hz", "rate_hz", v);
  c.rate_hz = v;
  v = c.watchdog_ms;
  whole(j, "watchdog_ms", "watchdog_ms", 1, 60000, " ms", v);
  c.watchdog_ms = static_cast<std::uint16_t>(v);
  v = c.baud;
  whole(j, "baud", "baud", 1, 1e8, " baud", v);
  c.baud = static_cast<int>(v);
  if (j.contains("channels")) {
    const auto& ch = j["channels"];
    if (!ch.is_object()) throw ModelError(path, "channels", "expected an object");
    for (auto it = ch.begin(); it != ch.end(); ++it) {
      const RigChannel* rc = find_rig_channel(it.key());
      const std::string field = "channels." + it.key();
      if (rc == nullptr)
        throw ModelError(path, field,
                         "unknown column; expected " + join_names(rig_channel_names()));
      ChannelMap* m = &(c.*(rc->map));
      if (!it->is_object()) throw ModelError(path, field, "expected an object");
      known_keys(*it, field, {"channel", "scale", "offset"});
      double id = m->channel;
      whole(*it, "channel", field + ".channel", 0, PAMCTL_WIRE_MAX_CHANNELS, " (0: not wired)", id);
      m->channel = static_cast<std::uint8_t>(id);
      number(*it, "scale", field + ".scale", m->scale);
      number(*it, "offset", field + ".offset", m->offset);
    }
  }
  if (j.contains("regulator")) {
    if (!j["regulator"].is_object()) throw ModelError(path, "regulator", "expected an object");
    known_keys(j["regulator"], "regulator", {"kpa_per_count", "max_kpa"});
    number(j["regulator"], "kpa_per_count", "regulator.kpa_per_count", c.regulator_kpa_per_count);
    number(j["regulator"], "max_kpa", "regulator.max_kpa", c.max_kpa);
  }
  try {
    c.validate();
  } catch (const ConfigError& e) {
    throw ModelError(path, e.field(), e.what());
  }
  return c;
}

std::string format_rig_config(const RigConfig& c) {
  c.validate();
  const auto channel = [](const ChannelMap& m) {
    return nlohmann::ordered_json{{"channel", m.channel}, {"scale", m.scale}, {"offset", m.offset}};
  };
  // Ordered as the docs show it; nlohmann writes doubles in their shortest round-trip form.
  nlohmann::ordered_json j;
  j["format"] = "pamctl-rig";
  j["rate_hz"] = c.rate_hz;
  j["watchdog_ms"] = c.watchdog_ms;
  j["baud"] = c.baud;
  for (const RigChannel& rc : rig_channels()) j["channels"][rc.name] = channel(c.*(rc.map));
  j["regulator"] = {{"kpa_per_count", c.regulator_kpa_per_count}, {"max_kpa", c.max_kpa}};
  return j.dump(2) + "\n";
}

void save_rig_config(const std::string& path, const RigConfig& config) {
  write_output(path, format_rig_config(config));
}

// The serial line: a tty (or pty) in raw mode.
struct BoardPlant::Line {
  int fd = -1;
  std::string device;
  ~Line() {
    if (fd >= 0) ::close(fd);
  }
};

BoardPlant::BoardPlant(const std::string& device, const RigConfig& config)
    : config_((config.validate(), config)), line_(std::make_unique<Line>()) {
  line_->device = device;
  if (!open_line())
    throw IoError("cannot open the board's serial line '" + device + "': " + std::strerror(errno));
  // Handshake: CONFIG, until the board answers with a HELLO (it may be booting).
  // A board that has sent nothing yet is asked in version 2, then in 1, alternately; one that
  // has is asked again at once in its version.
  const auto give_up = Clock::now() + std::chrono::seconds(3);
  bool hello = false;
  while (!hello && Clock::now() < give_up) {
    if (!send_config())
      throw IoError("cannot write to the board's serial line '" + device +
                    "': " + std::strerror(errno));
    const std::uint8_t asked_in = status_.wire_version;
    const std::uint64_t heard_before = decoder_.stats().frames;
    const auto resend = Clock::now() + std::chrono::milliseconds(500);
    while (!hello && Clock::now() < resend && status_.wire_version == asked_in) {
      (void)read_frames(50);
      // The answer to the CONFIG, not the HELLO a booting board sends by itself.
      hello = configured(status_.hello);
    }
    if (!hello && decoder_.stats().frames == heard_before)
      status_.wire_version = asked_in == PAMCTL_WIRE_V2 ? PAMCTL_WIRE_V1 : PAMCTL_WIRE_V2;
  }
  if (!hello)
    throw IoError("no HELLO from a board on '" + device +
                  "' within 3 s (is the firmware flashed, the baud rate " +
                  std::to_string(config_.baud) + "?)");
  handshake_done_ = true;
  reconfigure_ = false;
  for (const RigChannel& rc : rig_channels()) {
    const ChannelMap* m = &(config_.*(rc.map));
    if (m->channel == 0) continue;
    const std::uint8_t* begin = status_.hello.channels.data();
    const std::uint8_t* end = begin + status_.hello.channel_count;
    if (std::find(begin, end, m->channel) == end)
      throw ConfigError("RigConfig.channels", std::string("channel ") + std::to_string(m->channel) +
                                                  " (" + channel_name(m->channel) +
                                                  ") is not on the board on '" + device + "'");
  }
}

bool BoardPlant::open_line() noexcept {
  line_->fd = ::open(line_->device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (line_->fd < 0) return false;
  termios t{};
  if (::tcgetattr(line_->fd, &t) == 0) {
    ::cfmakeraw(&t);
    ::cfsetispeed(&t, baud_constant(config_.baud));
    ::cfsetospeed(&t, baud_constant(config_.baud));
    t.c_cflag |= CLOCAL | CREAD;
    (void)::tcsetattr(line_->fd, TCSANOW, &t);
  }
  decoder_.reset();
  return true;
}

void BoardPlant::close_line() noexcept {
  if (line_->fd >= 0) ::close(line_->fd);
  line_->fd = -1;
  gone_ = true;
}

bool BoardPlant::configured(const Hello& h) const noexcept {
  // The watchdog asked for and a rate the board could take (a board may round it).
  return h.channel_count > 0 && h.watchdog_ms == config_.watchdog_ms &&
         std::abs(h.rate_hz - config_.rate_hz) <= 0.25 * config_.rate_hz;
}

PlantHealth BoardPlant::health() const noexcept {
  PlantHealth h;
  h.faults = faults_;
  h.ok = false;
  if (gone_)
    h.reason = "the board's serial line is gone (cable pulled?)";
  else if (storm_)  // before silence: a storm leaves no sample either, and says why
    h.reason = "most frames on the line are corrupted (CRC storm)";
  else if (silent_)
    h.reason = "no sample from the board (silent or unplugged)";
  else if (restarted_)
    h.reason = "the board restarted (vented; configured again)";
  else
    h.ok = true;
  return h;
}

BoardPlant::~BoardPlant() {
  if (line_ && line_->fd >= 0) send_setpoint(0);  // vent before letting go
}

bool BoardPlant::send_config() noexcept {
  Config cfg;
  cfg.rate_hz = static_cast<std::uint16_t>(std::lround(config_.rate_hz));
  cfg.watchdog_ms = config_.watchdog_ms;
  std::uint8_t f[kMaxFrameBytes];
  const std::size_t n = encode_config(seq_++, cfg, f, status_.wire_version);
  return ::write(line_->fd, f, n) >= 0 || errno == EAGAIN;
}

void BoardPlant::send_setpoint(std::uint16_t counts) noexcept {
  std::uint8_t f[kMaxFrameBytes];
  const std::size_t n = encode_setpoint(seq_++, counts, f, status_.wire_version);
  if (line_->fd >= 0) (void)!::write(line_->fd, f, n);  // full or gone: the board's watchdog vents
}

bool BoardPlant::read_frames(int timeout_ms) noexcept {
  bool sample = false;
  if (line_->fd < 0) return false;
  pollfd p{line_->fd, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) return false;
  if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {  // the device is gone
    close_line();
    return false;
  }
  std::uint8_t buf[512];
  Frame frames[32];
  for (;;) {
    const ssize_t n = ::read(line_->fd, buf, sizeof buf);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
      close_line();
      break;
    }
    if (n < 0) break;
    const std::int64_t read_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
            .count();
    const std::size_t k = decoder_.feed(buf, static_cast<std::size_t>(n), frames, 32);
    for (std::size_t i = 0; i < k; ++i) {
      status_.wire_version = frames[i].version;  // answered in the board's version
      if (frames[i].kind == Frame::Kind::kHello) {
        status_.hello = frames[i].hello;
        // Not at the rate and watchdog asked for (a board back at its defaults): again.
        if (handshake_done_ && !configured(status_.hello)) reconfigure_ = true;
      } else if (frames[i].kind == Frame::Kind::kSample) {
        // The first sample after a reset says so: a board that had been running came back
        // vented at its defaults (the first sample after power-up is no restart).
        const bool fresh_boot = frames[i].sample.flags & PAMCTL_WIRE_FLAG_FRESH_BOOT;
        if (fresh_boot && board_up_ && handshake_done_) {
          ++status_.resets;
          restarted_ = true;
          reconfigure_ = true;
        }
        board_up_ = !fresh_boot;
        if (have_sample_)
          time_s_ += 1e-6 * static_cast<std::uint32_t>(frames[i].sample.board_time_us -
                                                       last_.board_time_us);
        last_ = frames[i].sample;
        have_sample_ = true;
        sample = true;
        ++status_.samples;
        status_.sample_read_ns = read_ns;
      }
    }
  }
  status_.link = decoder_.stats();
  return sample;
}

void BoardPlant::reset(std::uint64_t) {
  setpoint_counts_ = 0;
  send_setpoint(0);
  time_s_ = 0.0;
  have_sample_ = false;
}

BoardPlant::SampleVerdict BoardPlant::after_setpoint(bool had_sample, std::uint32_t base_us,
                                                     std::uint16_t sent_seq) const noexcept {
  const double period_us = 1e6 / std::max<double>(1.0, status_.hello.rate_hz);
  const double elapsed_us = static_cast<std::uint32_t>(last_.board_time_us - base_us);
  // Version 2: the board says which setpoint it had applied (applied_seq at or after ours).
  if (status_.wire_version >= PAMCTL_WIRE_V2) {
    if ((last_.flags & PAMCTL_WIRE_FLAG_APPLIED) &&
        static_cast<std::uint16_t>(last_.applied_seq - sent_seq) < 0x8000u)
      return SampleVerdict::kApplied;
    if (!had_sample) return SampleVerdict::kBefore;  // no base yet: this sample becomes it
    // The board's next sample does not show it: the setpoint came after that sample was taken
    // (a line round trip longer than the period, a late step) or not at all. Returned all the
    // same: the loop keeps the board's rate, with one period of delay for this step.
    return elapsed_us >= 0.5 * period_us ? SampleVerdict::kLate : SampleVerdict::kBefore;
  }
  // Version 1: the first sample a board period after the newest one at the send, taken after
  // the setpoint arrived if the line's delay is under a period (docs/board-protocol.md); with
  // nothing on the line before the send, the first one.
  if (!had_sample) return SampleVerdict::kApplied;
  return elapsed_us >= 0.5 * period_us ? SampleVerdict::kApplied : SampleVerdict::kBefore;
}

Sample BoardPlant::step(double command_kpa, double dt_s) noexcept {
  // A vanished device is looked for again at every step (a cable plugged back in).
  if (gone_ && open_line()) {
    gone_ = false;
    reconfigure_ = true;
  }
  restarted_ = false;
  const std::uint64_t good_before = decoder_.stats().frames;
  const std::uint64_t bad_before = decoder_.stats().dropped();
  const double cmd =
      std::isfinite(command_kpa) ? std::clamp(command_kpa, 0.0, config_.max_kpa) : 0.0;
  const double full = status_.hello.setpoint_max;
  const double counts = std::clamp(std::round(cmd / config_.regulator_kpa_per_count), 0.0, full);
  if (reconfigure_) {
    send_config();
    reconfigure_ = false;
  }
  // Paced by the board: what is on the line now was taken before this command; the step
  // returns the first sample taken after the board applied it (after_setpoint()).
  (void)read_frames(0);
  const bool had_sample = have_sample_;
  const std::uint32_t base_us = last_.board_time_us;
  setpoint_counts_ = static_cast<std::uint16_t>(counts);
  send_setpoint(setpoint_counts_);
  const std::uint16_t sent_seq = static_cast<std::uint16_t>(seq_ - 1);
  const std::uint64_t before = status_.samples;
  const int wait_ms = static_cast<int>(std::ceil(1000.0 * (2.0 * std::max(dt_s, 0.0)) + 50.0));
  const auto give_up = Clock::now() + std::chrono::milliseconds(wait_ms);
  bool shows_it = false;
  bool had_sample_now = had_sample;
  std::uint32_t base_now_us = base_us;
  while (!gone_) {
    if (status_.samples != before) {
      const SampleVerdict v = after_setpoint(had_sample_now, base_now_us, sent_seq);
      if (v == SampleVerdict::kBefore && !had_sample_now) {
        had_sample_now = true;  // the first sample since a reset: the base to count from
        base_now_us = last_.board_time_us;
      }
      if (v != SampleVerdict::kBefore) {
        shows_it = v == SampleVerdict::kApplied;
        break;
      }
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(give_up - Clock::now());
    if (left.count() <= 0) break;
    (void)read_frames(static_cast<int>(std::max<long>(1, left.count())));
  }
  if (!shows_it && status_.samples != before) ++status_.late;
  // The health of this step: silence, and the share of corrupted frames over the last steps.
  good_[ring_] = static_cast<std::uint32_t>(decoder_.stats().frames - good_before);
  bad_[ring_] = static_cast<std::uint32_t>(decoder_.stats().dropped() - bad_before);
  ring_ = (ring_ + 1) % good_.size();
  std::uint64_t good = 0, bad = 0;
  for (std::size_t k = 0; k < good_.size(); ++k) {
    good += good_[k];
    bad += bad_[k];
  }
  storm_ = bad >= 8 && bad > good;
  silent_ = status_.samples == before;
  const bool ok = health().ok;
  if (!ok && was_ok_) ++faults_;
  was_ok_ = ok;
  Sample s;
  s.command_kpa = counts * config_.regulator_kpa_per_count;
  s.time_s = time_s_;
  if (silent_) {  // the board is gone or stuck: no measurement
    ++status_.timeouts;
    return s;
  }
  status_.last_flags = last_.flags;
  const auto value = [&](const ChannelMap& m) {
    if (m.channel == 0) return kNotMeasured;
    for (std::size_t c = 0; c < status_.hello.channel_count && c < last_.channel_count; ++c)
      if (status_.hello.channels[c] == m.channel) return m(last_.counts[c]);
    return kNotMeasured;
  };
  s.pressure_kpa = value(config_.pressure_kpa);
  s.fiber = value(config_.fiber);
  s.load_n = value(config_.load_n);
  s.length_mm = value(config_.length_mm);
  return s;
}

}  // namespace pamctl::board
