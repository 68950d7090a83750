#include <pamctl/board/protocol.hpp>

// The format is docs/board-protocol.md; the bytes are framed and checked by wire.h, which the
// firmware compiles too. This file only maps packets to typed frames and tracks sequences.

namespace pamctl::board {

std::size_t FrameDecoder::feed(const std::uint8_t* data, std::size_t n, Frame* out,
                               std::size_t max_frames) noexcept {
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t b = data[i];
    ++stats_.bytes;
    if (b != 0) {
      if (len_ < buf_.size())
        buf_[len_++] = b;
      else
        too_long_ = true;
      continue;
    }
    if (len_ > 0 || too_long_) {
      Frame frame;
      if (finish_frame(frame)) {
        if (count < max_frames)
          out[count++] = frame;
        else
          ++overflow_;
      }
    }
    len_ = 0;
    too_long_ = false;
    synced_ = true;
  }
  return count;
}

void FrameDecoder::reset() noexcept {
  len_ = 0;
  synced_ = false;
  too_long_ = false;
  seq_ = pamctl_wire_seq{};
}

bool FrameDecoder::finish_frame(Frame& frame) noexcept {
  // Before the first delimiter the line may have been joined mid-frame: what does not decode
  // there is noise, not an error of the board.
  if (too_long_) {
    if (synced_)
      ++stats_.too_long;
    else
      stats_.noise_bytes += len_;
    return false;
  }
  std::uint8_t packet[PAMCTL_WIRE_MAX_PACKET];
  std::uint8_t version = 0;
  std::uint8_t type = 0;
  std::uint16_t seq = 0;
  std::size_t plen = 0;
  const int status =
      pamctl_wire_unpack(buf_.data(), len_, accept_, packet, &version, &type, &seq, &plen);
  if (status != PAMCTL_WIRE_OK) {
    if (!synced_) {
      stats_.noise_bytes += len_;
      return false;
    }
    switch (status) {
      case PAMCTL_WIRE_BAD_COBS:
        ++stats_.bad_cobs;
        break;
      case PAMCTL_WIRE_TOO_SHORT:
        ++stats_.too_short;
        break;
      case PAMCTL_WIRE_BAD_CRC:
        ++stats_.bad_crc;
        break;
      case PAMCTL_WIRE_BAD_VERSION:
        ++stats_.bad_version;
        break;
      case PAMCTL_WIRE_BAD_TYPE:
        ++stats_.bad_type;
        break;
      default:
        ++stats_.bad_length;
        break;
    }
    return false;
  }
  const std::uint8_t* p = packet + PAMCTL_WIRE_HEADER;
  frame.version = version;
  frame.seq = seq;
  switch (type) {
    case PAMCTL_WIRE_SAMPLE: {
      frame.kind = Frame::Kind::kSample;
      frame.sample.board_time_us = pamctl_wire_get32(p);
      frame.sample.flags = p[4];
      frame.sample.channel_count = p[5];
      frame.sample.applied_seq = version == PAMCTL_WIRE_V2 ? pamctl_wire_get16(p + 6) : 0;
      const std::size_t fixed = pamctl_wire_sample_fixed(version);
      for (std::size_t c = 0; c < frame.sample.channel_count; ++c)
        frame.sample.counts[c] = pamctl_wire_get16(p + fixed + 2 * c);
      break;
    }
    case PAMCTL_WIRE_HELLO:
      frame.kind = Frame::Kind::kHello;
      frame.hello.firmware_major = p[0];
      frame.hello.firmware_minor = p[1];
      frame.hello.firmware_patch = p[2];
      frame.hello.rate_hz = pamctl_wire_get16(p + 3);
      frame.hello.watchdog_ms = pamctl_wire_get16(p + 5);
      frame.hello.adc_bits = p[7];
      frame.hello.setpoint_max = pamctl_wire_get16(p + 8);
      frame.hello.reserved = p[10];
      frame.hello.channel_count = p[11];
      for (std::size_t c = 0; c < frame.hello.channel_count; ++c)
        frame.hello.channels[c] = p[PAMCTL_WIRE_HELLO_FIXED + c];
      break;
    case PAMCTL_WIRE_CONFIG:
      frame.kind = Frame::Kind::kConfig;
      frame.config.rate_hz = pamctl_wire_get16(p);
      frame.config.watchdog_ms = pamctl_wire_get16(p + 2);
      break;
    default:  // PAMCTL_WIRE_SETPOINT: unpack() refused every other type
      frame.kind = Frame::Kind::kSetpoint;
      frame.setpoint_counts = pamctl_wire_get16(p);
      break;
  }
  return check_sequence(frame);
}

bool FrameDecoder::check_sequence(const Frame& frame) noexcept {
  // A Hello starts a board's life (or answers a Config): the count starts again from it.
  if (frame.kind == Frame::Kind::kHello) {
    pamctl_wire_seq_restart(&seq_, frame.seq);
    ++stats_.frames;
    return true;
  }
  std::uint16_t lost = 0;
  switch (pamctl_wire_seq_check(&seq_, frame.seq, &lost)) {
    case PAMCTL_WIRE_SEQ_DUPLICATE:
      ++stats_.duplicates;
      return false;
    case PAMCTL_WIRE_SEQ_BEHIND:
      ++stats_.reordered;
      return false;
    case PAMCTL_WIRE_SEQ_AHEAD:
      ++stats_.out_of_window;
      return false;
    case PAMCTL_WIRE_SEQ_RESYNC:
      ++stats_.resyncs;
      break;
    default:  // PAMCTL_WIRE_SEQ_NEXT
      break;
  }
  stats_.lost += lost;
  ++stats_.frames;
  return true;
}

std::size_t encode_setpoint(std::uint16_t seq, std::uint16_t counts, std::uint8_t* out,
                            std::uint8_t version) noexcept {
  std::uint8_t p[PAMCTL_WIRE_SETPOINT_SIZE];
  pamctl_wire_put16(p, counts);
  return pamctl_wire_frame_version(version, PAMCTL_WIRE_SETPOINT, seq, p, sizeof p, out);
}

std::size_t encode_config(std::uint16_t seq, const Config& config, std::uint8_t* out,
                          std::uint8_t version) noexcept {
  std::uint8_t p[PAMCTL_WIRE_CONFIG_SIZE];
  pamctl_wire_put16(p, config.rate_hz);
  pamctl_wire_put16(p + 2, config.watchdog_ms);
  return pamctl_wire_frame_version(version, PAMCTL_WIRE_CONFIG, seq, p, sizeof p, out);
}

std::size_t encode_sample(std::uint16_t seq, const SampleFrame& s, std::uint8_t* out,
                          std::uint8_t version) noexcept {
  if (s.channel_count > kMaxChannels) return 0;
  std::uint8_t p[PAMCTL_WIRE_SAMPLE_FIXED_V2 + 2 * kMaxChannels];
  pamctl_wire_put32(p, s.board_time_us);
  p[4] = s.flags;
  p[5] = s.channel_count;
  if (version == PAMCTL_WIRE_V2) pamctl_wire_put16(p + 6, s.applied_seq);
  const std::size_t fixed = pamctl_wire_sample_fixed(version);
  for (std::size_t c = 0; c < s.channel_count; ++c)
    pamctl_wire_put16(p + fixed + 2 * c, s.counts[c]);
  return pamctl_wire_frame_version(version, PAMCTL_WIRE_SAMPLE, seq, p,
                                   fixed + 2u * s.channel_count, out);
}

std::size_t encode_hello(std::uint16_t seq, const Hello& h, std::uint8_t* out,
                         std::uint8_t version) noexcept {
  if (h.channel_count > kMaxChannels) return 0;
  std::uint8_t p[PAMCTL_WIRE_HELLO_FIXED + kMaxChannels];
  p[0] = h.firmware_major;
  p[1] = h.firmware_minor;
  p[2] = h.firmware_patch;
  pamctl_wire_put16(p + 3, h.rate_hz);
  pamctl_wire_put16(p + 5, h.watchdog_ms);
  p[7] = h.adc_bits;
  pamctl_wire_put16(p + 8, h.setpoint_max);
  p[10] = h.reserved;
  p[11] = h.channel_count;
  for (std::size_t c = 0; c < h.channel_count; ++c) p[PAMCTL_WIRE_HELLO_FIXED + c] = h.channels[c];
  return pamctl_wire_frame_version(version, PAMCTL_WIRE_HELLO, seq, p,
                                   PAMCTL_WIRE_HELLO_FIXED + h.channel_count, out);
}

}  // namespace pamctl::board
