// The sensor-board wire protocol (docs/board-protocol.md): CRCs and COBS against their published
// reference values, frames byte for byte against a hand-made frame and against the C build of
// wire.h (what the firmware runs), both protocol versions (1: CRC-16, 2: CRC-32C), and the
// decoder: every malformed, corrupted, truncated, duplicated, reordered or foreign frame is
// dropped and counted, never handed out.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <pamctl/board/protocol.hpp>

#include "frame_corruption.hpp"

extern "C" size_t pamctl_test_c_sample_frame(uint16_t seq, uint32_t time_us, uint8_t flags,
                                             uint16_t applied_seq, const uint16_t* counts,
                                             uint8_t channels, uint8_t* frame);

namespace pamctl::board {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes cobs(const Bytes& in) {
  Bytes out(in.size() + in.size() / 254 + 2);
  out.resize(pamctl_wire_cobs_encode(in.data(), in.size(), out.data()));
  return out;
}

// CRC-32C bit by bit from its definition (reflected polynomial 0x82F63B78), independently of
// wire.h's nibble table.
std::uint32_t crc32c_bitwise(const Bytes& data) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::uint8_t b : data) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? (crc >> 1) ^ 0x82F63B78u : crc >> 1;
  }
  return ~crc;
}

// A packet framed by hand, independently of pamctl_wire_frame(): the CRC of `crc_version`
// appended (little-endian; version 1: CRC-16, 2: CRC-32C), COBS, the delimiter. For packets
// the encoders would never write. By default the CRC of the packet's own version byte.
Bytes frame_by_hand(Bytes packet, int crc_version = 0) {
  if (crc_version == 0) crc_version = packet[0] == PAMCTL_WIRE_V2 ? 2 : 1;
  if (crc_version == 2) {
    const std::uint32_t crc = crc32c_bitwise(packet);
    for (int k = 0; k < 4; ++k) packet.push_back(static_cast<std::uint8_t>(crc >> (8 * k)));
  } else {
    const std::uint16_t crc = pamctl_wire_crc16(packet.data(), packet.size());
    packet.push_back(static_cast<std::uint8_t>(crc & 0xFF));
    packet.push_back(static_cast<std::uint8_t>(crc >> 8));
  }
  Bytes f = cobs(packet);
  f.push_back(0x00);
  return f;
}

Bytes sample_frame(std::uint16_t seq, std::uint32_t t = 1000, std::uint8_t channels = 3,
                   std::uint8_t version = PAMCTL_WIRE_V2) {
  SampleFrame s;
  s.board_time_us = t;
  s.flags = 0;
  s.channel_count = channels;
  for (std::uint8_t c = 0; c < channels; ++c)
    s.counts[c] = static_cast<std::uint16_t>(100 * c + seq);
  Bytes f(kMaxFrameBytes);
  f.resize(encode_sample(seq, s, f.data(), version));
  return f;
}

// Feeds `bytes` in one piece; returns the accepted frames.
std::vector<Frame> decode(FrameDecoder& d, const Bytes& bytes) {
  std::vector<Frame> out(64);
  out.resize(d.feed(bytes.data(), bytes.size(), out.data(), out.size()));
  return out;
}

TEST(BoardWire, Crc16IsCcittFalse) {
  const char* check = "123456789";  // the catalogue's check input
  EXPECT_EQ(pamctl_wire_crc16(reinterpret_cast<const std::uint8_t*>(check), 9), 0x29B1);
  EXPECT_EQ(pamctl_wire_crc16(nullptr, 0), 0xFFFF);
}

TEST(BoardWire, Crc32IsCastagnoliWithItsCheckValue) {
  const char* check = "123456789";  // the catalogue's check input (CRC-32C: 0xE3069283)
  EXPECT_EQ(pamctl_wire_crc32c(reinterpret_cast<const std::uint8_t*>(check), 9), 0xE3069283u);
  EXPECT_EQ(pamctl_wire_crc32c(nullptr, 0), 0u);
  // The nibble table against the bitwise definition, every length a packet can have.
  std::mt19937 rng(11);
  for (std::size_t n = 1; n <= PAMCTL_WIRE_MAX_PACKET; ++n) {
    Bytes data(n);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    EXPECT_EQ(pamctl_wire_crc32c(data.data(), n), crc32c_bitwise(data)) << n << " bytes";
  }
}

TEST(BoardWire, CobsMatchesThePublishedExamples) {
  // The examples of Cheshire & Baker's COBS paper (as listed in its usual references).
  EXPECT_EQ(cobs({0x00}), (Bytes{0x01, 0x01}));
  EXPECT_EQ(cobs({0x00, 0x00}), (Bytes{0x01, 0x01, 0x01}));
  EXPECT_EQ(cobs({0x11, 0x22, 0x00, 0x33}), (Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  EXPECT_EQ(cobs({0x11, 0x22, 0x33, 0x44}), (Bytes{0x05, 0x11, 0x22, 0x33, 0x44}));
  EXPECT_EQ(cobs({0x11, 0x00, 0x00, 0x00}), (Bytes{0x02, 0x11, 0x01, 0x01, 0x01}));
  Bytes run254(254);
  for (int i = 0; i < 254; ++i) run254[i] = static_cast<std::uint8_t>(i + 1);
  const Bytes enc = cobs(run254);
  ASSERT_EQ(enc.size(), 256u);  // code 0xFF, 254 bytes, then the final empty block
  EXPECT_EQ(enc.front(), 0xFF);
  EXPECT_EQ(enc.back(), 0x01);
}

TEST(BoardWire, CobsRoundTripsEveryLengthAndRefusesMalformedInput) {
  std::mt19937 rng(7);
  for (std::size_t n = 1; n < 600; n += 7) {
    Bytes in(n);
    for (auto& b : in) b = static_cast<std::uint8_t>(rng() % 4 == 0 ? 0 : rng() % 256);
    const Bytes enc = cobs(in);
    for (auto b : enc) ASSERT_NE(b, 0) << "a 0x00 inside an encoded frame";
    Bytes dec(n);
    ASSERT_EQ(pamctl_wire_cobs_decode(enc.data(), enc.size(), dec.data(), dec.size()), n);
    EXPECT_EQ(dec, in);
    // One byte short of room: refused, not overrun.
    EXPECT_EQ(pamctl_wire_cobs_decode(enc.data(), enc.size(), dec.data(), n - 1), 0u);
  }
  std::uint8_t out[8];
  const Bytes overrun = {0x05, 0x11, 0x22};  // a code running past the end
  EXPECT_EQ(pamctl_wire_cobs_decode(overrun.data(), overrun.size(), out, sizeof out), 0u);
  const Bytes zero = {0x03, 0x11, 0x00};
  EXPECT_EQ(pamctl_wire_cobs_decode(zero.data(), zero.size(), out, sizeof out), 0u);
}

TEST(BoardWire, ASetpointFrameIsExactlyTheDocumentedBytes) {
  // docs/board-protocol.md, "Example": setpoint 0x0123 counts, sequence 5, version 2.
  // packet: 02 20 05 00 23 01 | CRC-32C over those 6 bytes, little-endian: 0x886E3ACD.
  const Bytes packet = {0x02, 0x20, 0x05, 0x00, 0x23, 0x01};
  EXPECT_EQ(crc32c_bitwise(packet), 0x886E3ACDu);
  const Bytes expected = {0x04, 0x02, 0x20, 0x05, 0x07, 0x23, 0x01, 0xCD, 0x3A, 0x6E, 0x88, 0x00};
  EXPECT_EQ(frame_by_hand(packet), expected);
  std::uint8_t frame[kMaxFrameBytes];
  const std::size_t n = encode_setpoint(5, 0x0123, frame);
  EXPECT_EQ(Bytes(frame, frame + n), expected);
  // The delimiter is the only 0x00.
  for (std::size_t i = 0; i + 1 < n; ++i) EXPECT_NE(frame[i], 0);
  // Version 1, the same setpoint: 01 20 05 00 23 01 | CRC-16.
  const std::size_t n1 = encode_setpoint(5, 0x0123, frame, PAMCTL_WIRE_V1);
  EXPECT_EQ(Bytes(frame, frame + n1), frame_by_hand({0x01, 0x20, 0x05, 0x00, 0x23, 0x01}));
}

TEST(BoardWire, TheFirmwaresCBuildFramesTheSameBytes) {
  const std::uint16_t counts[4] = {0, 1023, 0x0100, 77};
  std::uint8_t c_frame[kMaxFrameBytes];
  const std::size_t n = pamctl_test_c_sample_frame(
      300, 0x01020304u, PAMCTL_WIRE_FLAG_VENTED | PAMCTL_WIRE_FLAG_APPLIED, 299, counts, 4,
      c_frame);
  SampleFrame s;
  s.board_time_us = 0x01020304u;
  s.flags = PAMCTL_WIRE_FLAG_VENTED | PAMCTL_WIRE_FLAG_APPLIED;
  s.applied_seq = 299;
  s.channel_count = 4;
  for (int c = 0; c < 4; ++c) s.counts[c] = counts[c];
  std::uint8_t cpp_frame[kMaxFrameBytes];
  ASSERT_EQ(encode_sample(300, s, cpp_frame), n);
  EXPECT_EQ(Bytes(c_frame, c_frame + n), Bytes(cpp_frame, cpp_frame + n));
}

TEST(FrameDecoder, DecodesEveryFrameKindInAnySplitOfTheStream) {
  Hello h;
  h.firmware_major = 1;
  h.firmware_minor = 2;
  h.firmware_patch = 3;
  h.rate_hz = 1000;
  h.watchdog_ms = 250;
  h.adc_bits = 10;
  h.setpoint_max = 1023;
  h.channel_count = 3;
  h.channels = {PAMCTL_WIRE_CH_PRESSURE, PAMCTL_WIRE_CH_FIBER, PAMCTL_WIRE_CH_LOAD};
  Bytes stream(kMaxFrameBytes);
  stream.resize(encode_hello(0, h, stream.data()));
  for (std::uint16_t seq = 1; seq <= 20; ++seq) {
    const Bytes f = sample_frame(seq, 1000u * seq);
    stream.insert(stream.end(), f.begin(), f.end());
  }
  for (std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{17}, stream.size()}) {
    FrameDecoder d;
    std::vector<Frame> got;
    for (std::size_t at = 0; at < stream.size(); at += chunk) {
      Frame out[32];
      const std::size_t k =
          d.feed(stream.data() + at, std::min(chunk, stream.size() - at), out, 32);
      got.insert(got.end(), out, out + k);
    }
    ASSERT_EQ(got.size(), 21u) << "chunk " << chunk;
    EXPECT_EQ(got[0].kind, Frame::Kind::kHello);
    EXPECT_EQ(got[0].hello.rate_hz, 1000);
    EXPECT_EQ(got[0].hello.watchdog_ms, 250);
    EXPECT_EQ(got[0].hello.setpoint_max, 1023);
    EXPECT_EQ(got[0].hello.firmware_patch, 3);
    EXPECT_EQ(got[0].hello.channels[1], PAMCTL_WIRE_CH_FIBER);
    for (std::uint16_t seq = 1; seq <= 20; ++seq) {
      const Frame& f = got[seq];
      EXPECT_EQ(f.kind, Frame::Kind::kSample);
      EXPECT_EQ(f.seq, seq);
      EXPECT_EQ(f.sample.board_time_us, 1000u * seq);
      EXPECT_EQ(f.sample.channel_count, 3);
      EXPECT_EQ(f.sample.counts[2], 200 + seq);
    }
    EXPECT_EQ(d.stats().frames, 21u);
    EXPECT_EQ(d.stats().dropped(), 0u);
    EXPECT_EQ(d.stats().lost, 0u);
    EXPECT_EQ(d.stats().bytes, stream.size());
  }
}

TEST(FrameDecoder, DuplicatedReorderedAndLostFramesAreCounted) {
  FrameDecoder d;
  Bytes s;
  for (std::uint16_t seq : {1, 2, 2, 5, 4, 6, 6, 7}) {
    const Bytes f = sample_frame(seq);
    s.insert(s.end(), f.begin(), f.end());
  }
  const auto got = decode(d, s);
  std::vector<std::uint16_t> seqs;
  for (const auto& f : got) seqs.push_back(f.seq);
  EXPECT_EQ(seqs, (std::vector<std::uint16_t>{1, 2, 5, 6, 7}));
  EXPECT_EQ(d.stats().duplicates, 2u);
  EXPECT_EQ(d.stats().reordered, 1u);
  EXPECT_EQ(d.stats().lost, 2u);  // 3 and 4 (4 came too late)
  // The sequence wraps at 2^16.
  FrameDecoder w;
  Bytes wrap;
  for (std::uint16_t seq : {65534, 65535, 0, 1}) {
    const Bytes f = sample_frame(seq);
    wrap.insert(wrap.end(), f.begin(), f.end());
  }
  EXPECT_EQ(decode(w, wrap).size(), 4u);
  EXPECT_EQ(w.stats().dropped() + w.stats().lost, 0u);
}

// A frame whose sequence number is wrong but whose CRC still matches (CRC-16 lets about 1 in
// 2^16 corrupted frames through) must not cut a healthy line: far ahead of the last accepted
// one it is not acted on, and the intact frames after it are (docs/board-protocol.md, "What a
// receiver drops"). Before the forward window every one of them was dropped as reordered.
TEST(FrameDecoder, AFarAheadFrameWithAValidCrcCostsOnlyItself) {
  for (const std::uint16_t jump : {65u, 1000u, 30000u, 32767u, 40000u, 65535u}) {
    FrameDecoder d;
    Bytes s;
    std::vector<std::uint16_t> intact;
    for (std::uint16_t seq = 1; seq <= 5; ++seq) intact.push_back(seq);
    const Bytes bad = sample_frame(static_cast<std::uint16_t>(5 + jump));
    for (std::uint16_t seq = 6; seq <= 40; ++seq) intact.push_back(seq);
    for (const std::uint16_t seq : intact) {
      const Bytes f = sample_frame(seq);
      s.insert(s.end(), f.begin(), f.end());
      if (seq == 5) s.insert(s.end(), bad.begin(), bad.end());
    }
    std::vector<std::uint16_t> seqs;
    for (const auto& f : decode(d, s)) seqs.push_back(f.seq);
    EXPECT_EQ(seqs, intact) << "a frame " << jump << " ahead";
    EXPECT_EQ(d.stats().lost, 0u) << "a frame " << jump << " ahead";
    EXPECT_EQ(d.stats().out_of_window + d.stats().reordered, 1u) << "a frame " << jump << " ahead";
    EXPECT_EQ(d.stats().resyncs, 0u) << "a frame " << jump << " ahead";
  }
}

// Sequence numbers fed to a fresh decoder as SAMPLEs: the ones it accepts.
std::vector<std::uint16_t> accepted_seqs(FrameDecoder& d, const std::vector<std::uint16_t>& in) {
  Bytes s;
  for (const std::uint16_t seq : in) {
    const Bytes f = sample_frame(seq);
    s.insert(s.end(), f.begin(), f.end());
  }
  std::vector<std::uint16_t> seqs;
  std::vector<Frame> out(in.size() + 1);
  out.resize(d.feed(s.data(), s.size(), out.data(), out.size()));
  for (const auto& f : out) seqs.push_back(f.seq);
  return seqs;
}

TEST(FrameDecoder, GapsUpToTheWindowAreLostFramesBeyondItAResync) {
  FrameDecoder d;
  EXPECT_EQ(accepted_seqs(d, {10, 10 + PAMCTL_WIRE_SEQ_WINDOW}),
            (std::vector<std::uint16_t>{10, 10 + PAMCTL_WIRE_SEQ_WINDOW}));
  EXPECT_EQ(d.stats().lost, PAMCTL_WIRE_SEQ_WINDOW - 1u);
  EXPECT_EQ(d.stats().dropped(), 0u);
  // A cable pulled for 1000 frames: the first frame after it is not acted on, the second is.
  FrameDecoder o;
  std::vector<std::uint16_t> sent, expected;
  for (unsigned k = 0; k < 10; ++k) sent.push_back(static_cast<std::uint16_t>(65000 + k));
  for (unsigned k = 0; k < 10; ++k)  // wraps at 2^16 on the way
    sent.push_back(static_cast<std::uint16_t>(65010 + 1000 + k));
  expected = sent;
  expected.erase(expected.begin() + 10);
  EXPECT_EQ(accepted_seqs(o, sent), expected);
  EXPECT_EQ(o.stats().out_of_window, 1u);
  EXPECT_EQ(o.stats().resyncs, 1u);
  EXPECT_EQ(o.stats().lost, 1000u) << "the frames that never arrived, not the one dropped";
  EXPECT_EQ(o.stats().dropped(), 1u);
}

TEST(FrameDecoder, ASenderThatRestartsItsCountWithoutAHelloIsFollowedAfterOneFrame) {
  FrameDecoder d;
  EXPECT_EQ(accepted_seqs(d, {5000, 5001, 5002, 0, 1, 2, 3}),
            (std::vector<std::uint16_t>{5000, 5001, 5002, 1, 2, 3}));
  EXPECT_EQ(d.stats().reordered, 1u);
  EXPECT_EQ(d.stats().resyncs, 1u);
  EXPECT_EQ(d.stats().lost, 0u) << "going back, how many were lost is unknown";
}

// A corrupted frame whose CRC still matches and whose sequence number lands inside the window
// is acted on (CRC-16's limit, docs/board-protocol.md "Measured"); the intact frames are then
// behind it, and the receiver follows them again after one.
TEST(FrameDecoder, ACorruptedFrameInsideTheWindowCostsAtMostOneIntactFrame) {
  FrameDecoder d;
  EXPECT_EQ(accepted_seqs(d, {1, 2, 3, 3 + 40, 4, 5, 6, 7}),
            (std::vector<std::uint16_t>{1, 2, 3, 43, 5, 6, 7}));
  EXPECT_EQ(d.stats().reordered, 1u);
  EXPECT_EQ(d.stats().resyncs, 1u);
}

TEST(FrameDecoder, AHelloRestartsTheSequenceAfterABoardReset) {
  FrameDecoder d;
  Bytes s;
  for (std::uint16_t seq : {100, 101}) {
    const Bytes f = sample_frame(seq);
    s.insert(s.end(), f.begin(), f.end());
  }
  Hello h;
  h.channel_count = 1;
  Bytes hello(kMaxFrameBytes);
  hello.resize(encode_hello(0, h, hello.data()));
  s.insert(s.end(), hello.begin(), hello.end());
  const Bytes after = sample_frame(1);
  s.insert(s.end(), after.begin(), after.end());
  EXPECT_EQ(decode(d, s).size(), 4u);
  EXPECT_EQ(d.stats().reordered, 0u);
}

TEST(FrameDecoder, TruncatedForeignAndOverlongFramesAreDroppedAndCounted) {
  FrameDecoder d;
  const Bytes good = sample_frame(1);
  (void)decode(d, good);  // synced
  // Cut short: the first half of a frame, then a delimiter (a reset mid-frame).
  Bytes cut(good.begin(), good.begin() + 4);
  cut.push_back(0);
  EXPECT_TRUE(decode(d, cut).empty());
  // Another version: a valid CRC over version 3 (neither CRC helps a version not known).
  EXPECT_TRUE(
      decode(d, frame_by_hand({0x03, PAMCTL_WIRE_SETPOINT, 0x07, 0x00, 0x10, 0x00}, 2)).empty());
  // An unknown type and a wrong payload length, both with a valid CRC.
  for (const Bytes& bad : {Bytes{0x01, 0x7E, 0x08, 0x00, 0x10, 0x00},
                           Bytes{0x01, PAMCTL_WIRE_SETPOINT, 0x09, 0x00, 0x10, 0x00, 0x00}})
    EXPECT_TRUE(decode(d, frame_by_hand(bad)).empty());
  // A lost delimiter: 300 bytes without a 0x00.
  Bytes noise(300, 0x41);
  noise.push_back(0);
  EXPECT_TRUE(decode(d, noise).empty());
  EXPECT_EQ(d.stats().too_short + d.stats().bad_crc + d.stats().bad_cobs, 1u);
  EXPECT_EQ(d.stats().bad_version, 1u);
  EXPECT_EQ(d.stats().bad_type, 1u);
  EXPECT_EQ(d.stats().bad_length, 1u);
  EXPECT_EQ(d.stats().too_long, 1u);
  // And it still decodes the next good frame.
  EXPECT_EQ(decode(d, sample_frame(2)).size(), 1u);
}

TEST(FrameDecoder, BytesBeforeTheFirstDelimiterAreNoiseNotErrors) {
  FrameDecoder d;
  const Bytes good = sample_frame(1);
  Bytes joined(good.begin() + 3, good.end());  // the line was opened mid-frame
  const Bytes next = sample_frame(2);
  joined.insert(joined.end(), next.begin(), next.end());
  const auto got = decode(d, joined);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].seq, 2);
  EXPECT_EQ(d.stats().noise_bytes, good.size() - 4);
  EXPECT_EQ(d.stats().dropped(), 0u);
}

// A corruption sweep: every single-bit flip and every single-byte change of a valid frame is
// dropped (CRC-16 detects every burst error up to 16 bits, CRC-32C up to 32); never acted on.
// Both versions.
class FrameDecoderVersions : public ::testing::TestWithParam<std::uint8_t> {};

TEST_P(FrameDecoderVersions, NoCorruptedFrameIsEverActedOn) {
  const Bytes good = sample_frame(7, 123456, 4, GetParam());
  std::uint64_t tried = 0;
  for (std::size_t i = 0; i + 1 < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes bad = good;
      bad[i] ^= static_cast<std::uint8_t>(1u << bit);
      FrameDecoder d;
      Bytes s = {0x00};  // synced
      s.insert(s.end(), bad.begin(), bad.end());
      const auto got = decode(d, s);
      ++tried;
      // A flip that makes a 0x00 splits the frame in two: both halves must be dropped too.
      EXPECT_TRUE(got.empty()) << "byte " << i << " bit " << bit;
    }
    for (int v = 1; v < 256; v += 17) {
      Bytes bad = good;
      bad[i] = static_cast<std::uint8_t>(bad[i] ^ v);
      FrameDecoder d;
      Bytes s = {0x00};
      s.insert(s.end(), bad.begin(), bad.end());
      EXPECT_TRUE(decode(d, s).empty()) << "byte " << i << " xor " << v;
      ++tried;
    }
  }
  std::printf("corruption sweep, version %u: %llu corrupted frames, none accepted\n",
              static_cast<unsigned>(GetParam()), static_cast<unsigned long long>(tried));
}

// The seeded sweep of bench_frames (docs/board-protocol.md, "Measured"), short: 10^4
// corrupted frames over every corruption kind and frame kind, none acted on by the decoder or
// passed by the C build of wire.h, and no intact frame lost next to a corrupted one. (At
// 10^6, version 1 lets about one through: CRC-16's 2^-16; bench_frames reports it.)
TEST_P(FrameDecoderVersions, ASeededCorruptionSweepOfEveryKindIsNeverActedOn) {
  const test::SweepResult r = test::run_corruption_sweep(19, 10000, GetParam());
  for (std::size_t k = 0; k < r.kinds.size(); ++k) {
    const test::CorruptionCounts& c = r.kinds[k];
    const char* kind = test::to_string(static_cast<test::Corruption>(k));
    EXPECT_GT(c.streams, 0u) << kind;
    EXPECT_EQ(c.acted_on, 0u) << kind;
    EXPECT_EQ(c.good_dropped, 0u) << kind;
    EXPECT_EQ(c.c_acted_on, 0u) << kind;
    EXPECT_EQ(c.c_good_dropped, 0u) << kind;
  }
  EXPECT_GE(r.total().corrupted, 10000u);
  EXPECT_GT(r.total().accepted, 0u) << "the intact frames around the corrupted ones come through";
}

// A frame of each kind round-trips in both versions; a version 2 sample carries applied_seq,
// a version 1 sample has none (it is not on the wire).
TEST_P(FrameDecoderVersions, EveryKindRoundTripsWithItsVersion) {
  const std::uint8_t v = GetParam();
  Hello h;
  h.firmware_major = 2;
  h.rate_hz = 100;
  h.watchdog_ms = 250;
  h.setpoint_max = 1023;
  h.channel_count = 2;
  h.channels = {PAMCTL_WIRE_CH_PRESSURE, PAMCTL_WIRE_CH_FIBER};
  SampleFrame smp;
  smp.board_time_us = 777;
  smp.flags = PAMCTL_WIRE_FLAG_APPLIED;
  smp.channel_count = 2;
  smp.applied_seq = 41;
  smp.counts = {5, 1000};
  Config cfg{1000, 100};
  Bytes s(4 * kMaxFrameBytes);
  std::size_t n = encode_hello(0, h, s.data(), v);
  n += encode_sample(1, smp, s.data() + n, v);
  n += encode_config(2, cfg, s.data() + n, v);
  n += encode_setpoint(3, 512, s.data() + n, v);
  s.resize(n);
  FrameDecoder d;
  const auto got = decode(d, s);
  ASSERT_EQ(got.size(), 4u);
  for (const Frame& f : got) EXPECT_EQ(f.version, v);
  EXPECT_EQ(got[0].hello.firmware_major, 2);
  EXPECT_EQ(got[0].hello.channels[1], PAMCTL_WIRE_CH_FIBER);
  EXPECT_EQ(got[1].sample.board_time_us, 777u);
  EXPECT_EQ(got[1].sample.counts[1], 1000);
  EXPECT_EQ(got[1].sample.applied_seq, v == PAMCTL_WIRE_V2 ? 41 : 0);
  EXPECT_EQ(got[2].config.rate_hz, 1000);
  EXPECT_EQ(got[3].setpoint_counts, 512);
  EXPECT_EQ(d.stats().dropped(), 0u);
  // The sample's payload: 8 + 2 per channel in version 2, 6 + 2 in version 1.
  std::uint8_t packet[PAMCTL_WIRE_MAX_PACKET];
  std::uint8_t version = 0, type = 0;
  std::uint16_t seq = 0;
  std::size_t plen = 0;
  const Bytes one = sample_frame(9, 1, 2, v);
  ASSERT_EQ(pamctl_wire_unpack(one.data(), one.size() - 1, PAMCTL_WIRE_ACCEPT_ALL, packet, &version,
                               &type, &seq, &plen),
            PAMCTL_WIRE_OK);
  EXPECT_EQ(plen, (v == PAMCTL_WIRE_V2 ? 8u : 6u) + 4u);
}

INSTANTIATE_TEST_SUITE_P(BothVersions, FrameDecoderVersions,
                         ::testing::Values(std::uint8_t{PAMCTL_WIRE_V1},
                                           std::uint8_t{PAMCTL_WIRE_V2}),
                         [](const auto& info) { return "V" + std::to_string(info.param); });

// A board with the old firmware still works: its version 1 stream (hand-framed, CRC-16) is
// decoded. And a version 2 frame corrupted on the line is dropped and counted as a bad CRC,
// while a version 1 frame's CRC-16 put on version 2's bytes does not pass.
TEST(FrameDecoder, ReadsVersionOneAndDropsACorruptedVersionTwoFrame) {
  FrameDecoder d;
  // v1 SETPOINT 0x0123, seq 5, framed by hand: the layout of the version 1 contract.
  auto got = decode(d, frame_by_hand({0x01, PAMCTL_WIRE_SETPOINT, 0x05, 0x00, 0x23, 0x01}));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].version, PAMCTL_WIRE_V1);
  EXPECT_EQ(got[0].setpoint_counts, 0x0123);
  // v2, seq 6, one bit of its CRC flipped: dropped, counted.
  Bytes bad = frame_by_hand({0x02, PAMCTL_WIRE_SETPOINT, 0x06, 0x00, 0x23, 0x01});
  bad[bad.size() - 3] ^= 0x10;
  EXPECT_TRUE(decode(d, bad).empty());
  EXPECT_EQ(d.stats().bad_crc, 1u);
  // A version 2 packet with a CRC-16 after it (what a v1 board would send with the byte 2):
  // the 2 bytes are read as part of a CRC-32C and fail.
  EXPECT_TRUE(
      decode(d, frame_by_hand({0x02, PAMCTL_WIRE_SETPOINT, 0x07, 0x00, 0x23, 0x01}, 1)).empty());
  EXPECT_EQ(d.stats().bad_crc + d.stats().too_short + d.stats().bad_length, 2u);
  // The intact v2 frame after them is taken.
  got = decode(d, frame_by_hand({0x02, PAMCTL_WIRE_SETPOINT, 0x08, 0x00, 0x23, 0x01}));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].version, PAMCTL_WIRE_V2);
}

// The reference firmware accepts only version 2 (a version 1 SETPOINT from an old PC would
// be checked by CRC-16 alone): wire.h's accept mask, as the firmware calls it.
TEST(FrameDecoder, AVersionTwoOnlyReceiverDropsVersionOneFrames) {
  FrameDecoder d(PAMCTL_WIRE_ACCEPT_V2);
  Bytes v1 = {0x00};  // synced: a bad frame before the first delimiter would be noise
  const Bytes f = sample_frame(1, 1000, 3, PAMCTL_WIRE_V1);
  v1.insert(v1.end(), f.begin(), f.end());
  EXPECT_TRUE(decode(d, v1).empty());
  EXPECT_EQ(d.stats().bad_version, 1u);
  EXPECT_EQ(decode(d, sample_frame(2, 1000, 3, PAMCTL_WIRE_V2)).size(), 1u);
}

// Frames written by independent implementations: the Python lines that made the fuzz seed
// tests/fuzz/corpus/board_frames/hello_and_samples.bin (version 1) and
// tests/golden/make_board_frames_v2.py (hello_and_samples_v2.bin, version 2); the first byte of
// each is the fuzzer's chunk.
TEST(FrameDecoder, DecodesFramesMadeByAnIndependentEncoder) {
  for (const std::uint8_t v : {PAMCTL_WIRE_V1, PAMCTL_WIRE_V2}) {
    const std::string name =
        v == PAMCTL_WIRE_V1 ? "hello_and_samples.bin" : "hello_and_samples_v2.bin";
    std::FILE* f =
        std::fopen((PAMCTL_TEST_DATA_DIR "/../fuzz/corpus/board_frames/" + name).c_str(), "rb");
    ASSERT_NE(f, nullptr) << name;
    Bytes bytes(4096);
    bytes.resize(std::fread(bytes.data(), 1, bytes.size(), f));
    std::fclose(f);
    ASSERT_GT(bytes.size(), 1u);
    FrameDecoder d;
    const auto got = decode(d, Bytes(bytes.begin() + 1, bytes.end()));
    ASSERT_EQ(got.size(), 6u) << name;
    EXPECT_EQ(got[0].kind, Frame::Kind::kHello);
    EXPECT_EQ(got[0].hello.rate_hz, 1000);
    EXPECT_EQ(got[0].hello.setpoint_max, 1023);
    EXPECT_EQ(got[0].hello.channel_count, 3);
    for (std::uint16_t s = 1; s <= 5; ++s) {
      EXPECT_EQ(got[s].version, v);
      EXPECT_EQ(got[s].sample.board_time_us, 1000u * s);
      EXPECT_EQ(got[s].sample.counts[0], s);
      EXPECT_EQ(got[s].sample.counts[1], 512);
      EXPECT_EQ(got[s].sample.counts[2], 1023 - s);
      if (v == PAMCTL_WIRE_V2) {
        EXPECT_TRUE(got[s].sample.flags & PAMCTL_WIRE_FLAG_APPLIED);
        EXPECT_EQ(got[s].sample.applied_seq, 100 + s);
      }
    }
    EXPECT_EQ(d.stats().dropped(), 0u) << name;
  }
}

TEST(FrameDecoder, FramesBeyondTheCallersArrayAreCountedNotWritten) {
  FrameDecoder d;
  Bytes s;
  for (std::uint16_t seq = 1; seq <= 5; ++seq) {
    const Bytes f = sample_frame(seq);
    s.insert(s.end(), f.begin(), f.end());
  }
  Frame out[2];
  EXPECT_EQ(d.feed(s.data(), s.size(), out, 2), 2u);
  EXPECT_EQ(d.overflow(), 3u);
  EXPECT_EQ(out[1].seq, 2);
}

}  // namespace
}  // namespace pamctl::board
