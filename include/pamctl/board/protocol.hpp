#pragma once
/// @file
/// The PC side of the sensor-board wire protocol (docs/board-protocol.md): typed frames, their
/// encoders, and a stream decoder that finds frames in the bytes of a serial line and drops,
/// counting them, every frame that is malformed, corrupted, of another version, duplicated,
/// reordered or cut short. The bytes are framed and checked by the same C code the firmware
/// runs (<pamctl/board/wire.h>). The decoder reads protocol versions 1 (CRC-16) and 2 (CRC-32C,
/// the reference firmware's); the encoders write either (a board is answered in its version).
///
/// Real-time safe: nothing here allocates, throws or prints; every buffer is a member.

#include <array>
#include <cstddef>
#include <cstdint>

#include <pamctl/board/wire.h>

namespace pamctl::board {

/// The most channels a sample carries.
inline constexpr std::size_t kMaxChannels = PAMCTL_WIRE_MAX_CHANNELS;
/// The longest frame on the wire, delimiter included: the size of an encoder's output buffer.
inline constexpr std::size_t kMaxFrameBytes = PAMCTL_WIRE_MAX_FRAME;

/// Board -> PC, first after a reset and in answer to a Config: who the board is.
struct Hello {
  std::uint8_t firmware_major = 0, firmware_minor = 0, firmware_patch = 0;
  std::uint16_t rate_hz = 0;       ///< sampling rate the board runs at
  std::uint16_t watchdog_ms = 0;   ///< it vents when no valid setpoint came for this long
  std::uint8_t adc_bits = 10;      ///< resolution of the counts
  std::uint16_t setpoint_max = 0;  ///< full-scale setpoint in counts
  std::uint8_t reserved = 0;       ///< 0 in versions 1 and 2; kept as received
  std::uint8_t channel_count = 0;
  std::array<std::uint8_t, kMaxChannels> channels{};  ///< PAMCTL_WIRE_CH_* in sample order
};

/// Board -> PC at the sampling rate: raw ADC counts and the board's state.
struct SampleFrame {
  std::uint32_t board_time_us = 0;  ///< the board's clock (wraps after 71 min)
  std::uint8_t flags = 0;           ///< PAMCTL_WIRE_FLAG_*
  std::uint8_t channel_count = 0;
  /// Version 2: the sequence number of the last SETPOINT the board applied before taking this
  /// sample, valid when `flags` has PAMCTL_WIRE_FLAG_APPLIED (0 and not on the wire in
  /// version 1).
  std::uint16_t applied_seq = 0;
  std::array<std::uint16_t, kMaxChannels> counts{};
};

/// PC -> board: the rate and watchdog to run at (the board answers with a Hello).
struct Config {
  std::uint16_t rate_hz = 0;
  std::uint16_t watchdog_ms = 0;
};

/// One decoded frame.
struct Frame {
  enum class Kind { kHello, kSample, kConfig, kSetpoint };
  Kind kind = Kind::kSample;
  std::uint8_t version = PAMCTL_WIRE_VERSION;  ///< PAMCTL_WIRE_V1 or PAMCTL_WIRE_V2
  std::uint16_t seq = 0;
  Hello hello;                        ///< kHello
  SampleFrame sample;                 ///< kSample
  Config config;                      ///< kConfig
  std::uint16_t setpoint_counts = 0;  ///< kSetpoint
};

/// What a decoder saw on its line. Every byte ends up in exactly one accepted or dropped frame
/// (or in `noise_bytes` before the first delimiter).
struct LinkStats {
  std::uint64_t bytes = 0;        ///< bytes fed
  std::uint64_t frames = 0;       ///< frames accepted (handed out)
  std::uint64_t noise_bytes = 0;  ///< bytes before the first delimiter (joined mid-frame)
  std::uint64_t bad_cobs = 0;     ///< not valid COBS
  std::uint64_t too_short = 0;    ///< shorter than header + CRC (e.g. cut by a reset)
  std::uint64_t too_long = 0;     ///< longer than any frame (a lost delimiter)
  std::uint64_t bad_crc = 0;      ///< CRC mismatch: corrupted on the line
  std::uint64_t bad_version = 0;  ///< a protocol version the decoder does not accept
  std::uint64_t bad_type = 0;     ///< an unknown frame type
  std::uint64_t bad_length = 0;   ///< a payload length its type does not have
  std::uint64_t duplicates = 0;   ///< the sequence number of the last accepted frame again
  std::uint64_t reordered = 0;    ///< a sequence number behind the last accepted one
  /// More than PAMCTL_WIRE_SEQ_WINDOW ahead of the last accepted one (not acted on; the frame
  /// after it decides whether the sender's count moved on: `resyncs`).
  std::uint64_t out_of_window = 0;
  /// Frames accepted because they continued an out-of-window or behind frame (a sender that
  /// restarted its count, an outage longer than the window); counted in `frames` too.
  std::uint64_t resyncs = 0;
  std::uint64_t lost = 0;  ///< sequence numbers skipped (frames that never arrived)
  /// Frames dropped for any reason.
  std::uint64_t dropped() const noexcept {
    return bad_cobs + too_short + too_long + bad_crc + bad_version + bad_type + bad_length +
           duplicates + reordered + out_of_window;
  }
};

/// Finds and checks frames in a byte stream. Feed it whatever the line gives (any split of
/// the bytes); it hands out each valid frame once, in order, and drops the rest (LinkStats).
/// Sequence numbers are checked by pamctl_wire_seq_check() (wire.h, as on the board): a frame
/// 1 ... PAMCTL_WIRE_SEQ_WINDOW ahead is accepted, one further ahead or behind only when the
/// next frame continues it. A Hello restarts the sequence check (the board was reset and
/// counts from 0 again).
class FrameDecoder {
 public:
  /// A decoder of the protocol versions in `accept` (PAMCTL_WIRE_ACCEPT_*; both by default).
  explicit FrameDecoder(std::uint8_t accept = PAMCTL_WIRE_ACCEPT_ALL) noexcept : accept_(accept) {}
  /// Decodes `n` bytes; writes up to `max_frames` accepted frames to `out` and returns how many.
  /// Frames beyond `max_frames` in this call are still checked and counted, and dropped
  /// (count them with `overflow()`); a caller feeding one read at a time sizes `out` to the
  /// most frames one read can hold.
  std::size_t feed(const std::uint8_t* data, std::size_t n, Frame* out,
                   std::size_t max_frames) noexcept;
  /// The statistics so far.
  const LinkStats& stats() const noexcept { return stats_; }
  /// Accepted frames that did not fit the caller's array.
  std::uint64_t overflow() const noexcept { return overflow_; }
  /// Forgets a partial frame and the sequence state (e.g. after reopening the line); keeps the
  /// statistics.
  void reset() noexcept;

 private:
  bool finish_frame(Frame& frame) noexcept;
  bool check_sequence(const Frame& frame) noexcept;

  std::array<std::uint8_t, PAMCTL_WIRE_MAX_FRAME> buf_{};
  std::size_t len_ = 0;
  bool synced_ = false;    // a delimiter was seen: bytes now belong to frames
  bool too_long_ = false;  // the frame being collected overflowed the buffer
  pamctl_wire_seq seq_{};
  std::uint8_t accept_;
  LinkStats stats_;
  std::uint64_t overflow_ = 0;
};

/// Encoders: each writes one whole frame (delimiter included) of protocol `version`
/// (PAMCTL_WIRE_V1 or PAMCTL_WIRE_V2) to `out`, which has room for kMaxFrameBytes, and returns
/// its length (0 for a Hello or sample with more than kMaxChannels channels, or an unknown
/// version). A version 1 sample carries no applied_seq.
std::size_t encode_setpoint(std::uint16_t seq, std::uint16_t counts, std::uint8_t* out,
                            std::uint8_t version = PAMCTL_WIRE_VERSION) noexcept;
std::size_t encode_config(std::uint16_t seq, const Config& config, std::uint8_t* out,
                          std::uint8_t version = PAMCTL_WIRE_VERSION) noexcept;
std::size_t encode_sample(std::uint16_t seq, const SampleFrame& sample, std::uint8_t* out,
                          std::uint8_t version = PAMCTL_WIRE_VERSION) noexcept;
std::size_t encode_hello(std::uint16_t seq, const Hello& hello, std::uint8_t* out,
                         std::uint8_t version = PAMCTL_WIRE_VERSION) noexcept;

}  // namespace pamctl::board
