#pragma once
/// @file
/// A real rig as a pamctl::Plant: the sensor board on a serial line (docs/board-protocol.md).
/// BoardPlant sends each pressure command as a SETPOINT and returns the first SAMPLE the board
/// took after applying it, converted to physical units by a rig config (docs/board-protocol.md,
/// "Rig config"), so the rig node, the closed loop and every tool that drives a Plant drive the
/// hardware the same way they drive the simulator: a step's sample shows its command.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <pamctl/board/protocol.hpp>
#include <pamctl/plant.hpp>

namespace pamctl::board {

/// counts -> physical value: `scale * counts + offset`.
struct ChannelMap {
  std::uint8_t channel = 0;  ///< PAMCTL_WIRE_CH_*; 0 = not on this rig
  double scale = 1.0;
  double offset = 0.0;
  double operator()(std::uint16_t counts) const noexcept { return scale * counts + offset; }
};

/// How the board's counts map to the rig's units, and how the rig runs.
struct RigConfig {
  double rate_hz = 100.0;           ///< sampling and command rate asked of the board
  std::uint16_t watchdog_ms = 250;  ///< the board vents after this long without a setpoint
  int baud = 500000;                ///< serial line speed
  ChannelMap pressure_kpa{PAMCTL_WIRE_CH_PRESSURE, 125.0 * 5.0 / 1024.0, -62.5};
  ChannelMap fiber{PAMCTL_WIRE_CH_FIBER, 5.0 / 1024.0, 0.0};  ///< photo-IC [V]
  ChannelMap load_n{PAMCTL_WIRE_CH_LOAD, 5.0 / 1024.0, 0.0};  ///< load cell [N]
  ChannelMap length_mm{0, 1.0, 0.0};                          ///< laser, if wired
  double regulator_kpa_per_count = 500.0 / 1023.0;  ///< E/P regulator: kPa per setpoint count
  double max_kpa = 300.0;                           ///< commands are clamped to [0, max_kpa]
  /// Throws ConfigError naming the field ("RigConfig.rate_hz", ...) and the allowed range.
  void validate() const;
};

/// A channel of a rig config: its name in the file, its unit, its map in RigConfig and the
/// board channel (PAMCTL_WIRE_CH_*) the reference wiring gives it. The one list that the file
/// reader and writer, calibration and the tool's `rig` commands walk.
struct RigChannel {
  const char* name;            ///< "pressure_kpa", "fiber", "load_n", "length_mm"
  const char* unit;            ///< "kPa", "V", "N", "mm"
  ChannelMap RigConfig::*map;  ///< where its counts -> value map lives
  std::uint8_t wire_id;        ///< PAMCTL_WIRE_CH_*
};

/// The rig config's channels, in the file's order.
const std::array<RigChannel, 4>& rig_channels() noexcept;

/// The channel named `name`; nullptr for any other name.
const RigChannel* find_rig_channel(const std::string& name) noexcept;

/// The channels' names, in the file's order (for messages that list them).
std::vector<std::string> rig_channel_names();

/// Reads a rig config file (JSON, docs/board-protocol.md); ModelError naming the file and the
/// field for anything wrong, e.g. "rig.json: field 'channels.pressure_kpa.scale': expected a
/// finite number, found \"x\"".
RigConfig load_rig_config(const std::string& path);

/// The rig config as the JSON text load_rig_config() reads (every field written, numbers in the
/// shortest form that reads back bit-exactly): `load_rig_config` of it gives `config` again.
/// Throws ConfigError (config.validate()) for a config the loader would refuse.
std::string format_rig_config(const RigConfig& config);

/// Writes format_rig_config(config) to `path` through write_output() (<pamctl/file_io.hpp>:
/// atomically, never a partial file). Throws ConfigError before the disk is touched, IoError
/// naming the path when it cannot be written.
void save_rig_config(const std::string& path, const RigConfig& config);

/// What a BoardPlant saw of its board.
struct BoardStatus {
  Hello hello;  ///< the last HELLO
  /// The wire protocol version the board speaks (that of its last frame, PAMCTL_WIRE_V1 or
  /// PAMCTL_WIRE_V2); the PC writes its frames in it. PAMCTL_WIRE_VERSION until a frame came.
  std::uint8_t wire_version = PAMCTL_WIRE_VERSION;
  std::uint64_t samples = 0;   ///< samples taken
  std::uint64_t timeouts = 0;  ///< steps that got no sample in time (sensors returned NaN)
  /// Steps whose sample does not show their setpoint (version 2 boards; version 1 cannot
  /// tell): the SETPOINT reached the board after its next sample was taken (a line round trip
  /// longer than the board period, e.g. 1 kHz over a pty or USB, or a late step) or not at
  /// all. The step returned that next sample all the same, keeping the board's rate.
  std::uint64_t late = 0;
  std::uint64_t resets = 0;     ///< samples flagged FRESH_BOOT after the handshake: restarts
  std::uint8_t last_flags = 0;  ///< flags of the last sample (PAMCTL_WIRE_FLAG_*)
  LinkStats link;               ///< frames accepted and dropped on the line
  /// When the bytes that completed the last sample were read from the line: steady-clock time
  /// since its epoch [ns], 0 before the first sample. The start of the PC's sensor -> command
  /// latency (docs/board-protocol.md, "Measured").
  std::int64_t sample_read_ns = 0;
};

/// The rig behind a serial sensor board. The constructor opens the line, sends a CONFIG with
/// the config's rate and watchdog and waits for the board's HELLO (IoError naming the device
/// when it cannot be opened or no HELLO comes within 3 s; ConfigError when the board lacks a
/// channel the config maps). It speaks the board's protocol version: the version of the frames
/// the board sends (version 2, or 1 for a board with old firmware); before any frame came it
/// sends its CONFIG in version 2, then in version 1, alternately. step() is real-time safe: it
/// never throws, allocates or prints.
class BoardPlant final : public Plant {
 public:
  BoardPlant(const std::string& device, const RigConfig& config);
  ~BoardPlant() override;
  BoardPlant(const BoardPlant&) = delete;
  BoardPlant& operator=(const BoardPlant&) = delete;

  /// Vents (setpoint 0) and restarts the plant clock; the seed is unused (a real rig).
  void reset(std::uint64_t seed) override;
  /// Sends `command_kpa` (clamped to [0, max_kpa]) as a SETPOINT and returns, in physical units,
  /// the board's next sample: the first one taken after the send (the samples already on the
  /// line were taken before and are skipped), which shows the command when the line's round
  /// trip is under a board period, so a loop at the board's rate sees each command in the next
  /// sample, as on the simulator. Version 2 board: the first sample whose applied_seq is this
  /// SETPOINT's; if the board's next sample does not show it (the setpoint came too late or
  /// was lost), that sample, counted in status().late: the rate is kept. Version 1 board (no
  /// applied_seq): the first sample at least half a board period newer than the newest one on
  /// the line at the send. Waits at most 2 dt_s + 50 ms; no sample in time: the sensor fields
  /// are NaN (counted in status().timeouts).
  Sample step(double command_kpa, double dt_s) noexcept override;
  /// True: step() waits for the board's next sample, so the board's clock paces the caller
  /// (the rig node does not sleep a period on top, docs/transport.md).
  bool paced_by_hardware() const noexcept override { return true; }
  /// The load is what the rig's load cell measures; these record nothing on a real rig.
  void set_load(double) override {}
  void set_load_profile(const LoadProfile&) override {}
  double time_s() const noexcept override { return time_s_; }
  /// Not ok while the line is gone (the device vanished: it is reopened at every step), after
  /// a step without a sample, while more than half of the frames of the last 16 steps were
  /// corrupted (a CRC storm), and for the step that saw the board restart.
  PlantHealth health() const noexcept override;
  /// status().sample_read_ns: when the bytes that completed the last sample were read.
  std::int64_t sample_time_ns() const noexcept override { return status_.sample_read_ns; }

  const BoardStatus& status() const noexcept { return status_; }
  const RigConfig& config() const noexcept { return config_; }
  /// The raw board sample the last step() returned (counts in status().hello.channels order;
  /// all zero before the first sample; unchanged by a step without a sample). Real-time safe.
  const SampleFrame& last_frame() const noexcept { return last_; }
  /// The regulator setpoint [counts] the last step() sent (0 before the first step and after
  /// reset()). Real-time safe.
  std::uint16_t last_setpoint_counts() const noexcept { return setpoint_counts_; }

 private:
  struct Line;
  // Whether the newest sample (last_) shows the setpoint `sent_seq` sent when the newest
  // sample was `base_us` (had_sample: there was one): step()'s rule.
  enum class SampleVerdict { kBefore, kApplied, kLate };
  SampleVerdict after_setpoint(bool had_sample, std::uint32_t base_us,
                               std::uint16_t sent_seq) const noexcept;
  bool read_frames(int timeout_ms) noexcept;  // true when at least one sample arrived
  bool open_line() noexcept;                  // (re)opens the device; false if it is not there
  void close_line() noexcept;
  void send_setpoint(std::uint16_t counts) noexcept;
  bool send_config() noexcept;                     // false when the line cannot be written
  bool configured(const Hello& h) const noexcept;  // h runs at the config's rate and watchdog

  RigConfig config_;
  std::unique_ptr<Line> line_;
  FrameDecoder decoder_;
  BoardStatus status_;
  SampleFrame last_{};
  bool have_sample_ = false;
  bool handshake_done_ = false;                   // the constructor's CONFIG was answered
  bool board_up_ = false;                         // a sample since the board's boot
  bool reconfigure_ = false;                      // the board restarted: send the CONFIG again
  bool gone_ = false;                             // the device vanished
  bool silent_ = false;                           // the last step got no sample
  bool restarted_ = false;                        // the last step saw the board restart
  bool storm_ = false;                            // most frames of the last steps were corrupted
  std::array<std::uint32_t, 16> good_{}, bad_{};  // frames per step, a ring
  std::size_t ring_ = 0;
  std::uint64_t faults_ = 0;
  bool was_ok_ = true;
  std::uint16_t seq_ = 0;
  std::uint16_t setpoint_counts_ = 0;
  double time_s_ = 0.0;
};

}  // namespace pamctl::board
