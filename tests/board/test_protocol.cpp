// The sensor-board wire protocol (docs/board-protocol.md): CRC and COBS against their published
// reference values, frames byte for byte against a hand-made frame and against the C build of
// wire.h (what the firmware runs), and the decoder: every malformed, corrupted, truncated,
// duplicated, reordered or foreign frame is dropped and counted, never handed out.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include <pamctl/board/protocol.hpp>

#include "frame_corruption.hpp"

extern "C" size_t pamctl_test_c_sample_frame(uint16_t seq, uint32_t time_us, uint8_t flags,
                                             const uint16_t* counts, uint8_t channels,
                                             uint8_t* frame);

namespace pamctl::board {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes cobs(const Bytes& in) {
  Bytes out(in.size() + in.size() / 254 + 2);
  out.resize(pamctl_wire_cobs_encode(in.data(), in.size(), out.data()));
  return out;
}

// A packet framed by hand, independently of pamctl_wire_frame(): its CRC appended
// (little-endian), COBS, the delimiter. For packets the encoders would never write.
Bytes frame_by_hand(Bytes packet) {
  const std::uint16_t crc = pamctl_wire_crc16(packet.data(), packet.size());
  packet.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  packet.push_back(static_cast<std::uint8_t>(crc >> 8));
  Bytes f = cobs(packet);
  f.push_back(0x00);
  return f;
}

Bytes sample_frame(std::uint16_t seq, std::uint32_t t = 1000, std::uint8_t channels = 3) {
  SampleFrame s;
  s.board_time_us = t;
  s.flags = 0;
  s.channel_count = channels;
  for (std::uint8_t c = 0; c < channels; ++c)
    s.counts[c] = static_cast<std::uint16_t>(100 * c + seq);
  Bytes f(kMaxFrameBytes);
  f.resize(encode_sample(seq, s, f.data()));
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
  // docs/board-protocol.md, "Example": setpoint 0x0123 counts, sequence 5.
  // packet: 01 20 05 00 23 01 | CRC over those 6 bytes, little-endian.
  const Bytes expected = frame_by_hand({0x01, 0x20, 0x05, 0x00, 0x23, 0x01});
  std::uint8_t frame[kMaxFrameBytes];
  const std::size_t n = encode_setpoint(5, 0x0123, frame);
  EXPECT_EQ(Bytes(frame, frame + n), expected);
  // The delimiter is the only 0x00.
  for (std::size_t i = 0; i + 1 < n; ++i) EXPECT_NE(frame[i], 0);
}

TEST(BoardWire, TheFirmwaresCBuildFramesTheSameBytes) {
  const std::uint16_t counts[4] = {0, 1023, 0x0100, 77};
  std::uint8_t c_frame[kMaxFrameBytes];
  const std::size_t n =
      pamctl_test_c_sample_frame(300, 0x01020304u, PAMCTL_WIRE_FLAG_VENTED, counts, 4, c_frame);
  SampleFrame s;
  s.board_time_us = 0x01020304u;
  s.flags = PAMCTL_WIRE_FLAG_VENTED;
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
  // Another version: a valid CRC over version 2.
  EXPECT_TRUE(
      decode(d, frame_by_hand({0x02, PAMCTL_WIRE_SETPOINT, 0x07, 0x00, 0x10, 0x00})).empty());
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
// dropped (the CRC-16 detects every burst error up to 16 bits); never acted on.
TEST(FrameDecoder, NoCorruptedFrameIsEverActedOn) {
  const Bytes good = sample_frame(7, 123456, 4);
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
  std::printf("corruption sweep: %llu corrupted frames, none accepted\n",
              static_cast<unsigned long long>(tried));
}

// The seeded sweep of bench_frames (docs/board-protocol.md, "Measured"), short: 10^4
// corrupted frames over every corruption kind and frame kind, none acted on by the decoder or
// passed by the C build of wire.h, and no intact frame lost next to a corrupted one.
TEST(FrameDecoder, ASeededCorruptionSweepOfEveryKindIsNeverActedOn) {
  const test::SweepResult r = test::run_corruption_sweep(19, 10000);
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

// Frames written by an independent implementation (the Python lines that made the fuzz seed
// tests/fuzz/corpus/board_frames/hello_and_samples.bin: its first byte is the fuzzer's chunk).
TEST(FrameDecoder, DecodesFramesMadeByAnIndependentEncoder) {
  std::FILE* f =
      std::fopen(PAMCTL_TEST_DATA_DIR "/../fuzz/corpus/board_frames/hello_and_samples.bin", "rb");
  ASSERT_NE(f, nullptr);
  Bytes bytes(4096);
  bytes.resize(std::fread(bytes.data(), 1, bytes.size(), f));
  std::fclose(f);
  ASSERT_GT(bytes.size(), 1u);
  FrameDecoder d;
  const auto got = decode(d, Bytes(bytes.begin() + 1, bytes.end()));
  ASSERT_EQ(got.size(), 6u);
  EXPECT_EQ(got[0].kind, Frame::Kind::kHello);
  EXPECT_EQ(got[0].hello.rate_hz, 1000);
  EXPECT_EQ(got[0].hello.setpoint_max, 1023);
  EXPECT_EQ(got[0].hello.channel_count, 3);
  for (std::uint16_t s = 1; s <= 5; ++s) {
    EXPECT_EQ(got[s].sample.board_time_us, 1000u * s);
    EXPECT_EQ(got[s].sample.counts[0], s);
    EXPECT_EQ(got[s].sample.counts[1], 512);
    EXPECT_EQ(got[s].sample.counts[2], 1023 - s);
  }
  EXPECT_EQ(d.stats().dropped(), 0u);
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
