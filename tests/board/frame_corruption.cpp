#include "frame_corruption.hpp"

#include <algorithm>
#include <chrono>
#include <vector>

#include <pamctl/board/protocol.hpp>

extern "C" int pamctl_test_c_unpack(const std::uint8_t* cobs, std::size_t n, std::uint8_t accept);

namespace pamctl::test {
namespace {

using Bytes = std::vector<std::uint8_t>;
using board::Frame;

// splitmix64: small, seeded, the same streams on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() noexcept {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, n), n > 0.
  std::size_t below(std::size_t n) noexcept { return static_cast<std::size_t>(next() % n); }
  std::uint8_t byte() noexcept { return static_cast<std::uint8_t>(next()); }
  std::uint16_t u16() noexcept { return static_cast<std::uint16_t>(next()); }

 private:
  std::uint64_t s_;
};

// A frame as sent: its bytes (delimiter included), sequence number and whether it is a HELLO
// (which restarts the receiver's sequence check).
struct Sent {
  Bytes bytes;
  std::uint16_t seq = 0;
  bool hello = false;
};

Sent random_frame(Rng& rng, std::uint16_t seq, std::uint8_t version) {
  Sent s;
  s.seq = seq;
  s.bytes.resize(board::kMaxFrameBytes);
  std::size_t n = 0;
  switch (rng.below(4)) {
    case 0: {
      board::Hello h;
      h.firmware_major = rng.byte();
      h.firmware_minor = rng.byte();
      h.firmware_patch = rng.byte();
      h.rate_hz = rng.u16();
      h.watchdog_ms = rng.u16();
      h.adc_bits = rng.byte();
      h.setpoint_max = rng.u16();
      h.reserved = rng.byte();
      h.channel_count = static_cast<std::uint8_t>(1 + rng.below(board::kMaxChannels));
      for (std::size_t c = 0; c < h.channel_count; ++c) h.channels[c] = rng.byte();
      n = board::encode_hello(seq, h, s.bytes.data(), version);
      s.hello = true;
      break;
    }
    case 1: {
      board::SampleFrame f;
      f.board_time_us = static_cast<std::uint32_t>(rng.next());
      f.flags = rng.byte();
      f.channel_count = static_cast<std::uint8_t>(1 + rng.below(board::kMaxChannels));
      for (std::size_t c = 0; c < f.channel_count; ++c) f.counts[c] = rng.u16();
      // Drawn only for version 2, so that version 1 makes the streams it made before.
      if (version == PAMCTL_WIRE_V2) f.applied_seq = rng.u16();
      n = board::encode_sample(seq, f, s.bytes.data(), version);
      break;
    }
    case 2: {
      board::Config c;
      c.rate_hz = rng.u16();
      c.watchdog_ms = rng.u16();
      n = board::encode_config(seq, c, s.bytes.data(), version);
      break;
    }
    default:
      n = board::encode_setpoint(seq, rng.u16(), s.bytes.data(), version);
      break;
  }
  s.bytes.resize(n);
  return s;
}

// `m` distinct positions in [0, n), m <= n.
std::vector<std::size_t> positions(Rng& rng, std::size_t n, std::size_t m) {
  std::vector<std::size_t> p;
  while (p.size() < m) {
    const std::size_t k = rng.below(n);
    if (std::find(p.begin(), p.end(), k) == p.end()) p.push_back(k);
  }
  return p;
}

// Applies `kind` to the frames (as they go on the line, in order); returns how many frames it
// touched. Frames keep their delimiter unless the corruption is losing it.
std::uint64_t corrupt(Rng& rng, Corruption kind, std::vector<Bytes>& line) {
  const std::size_t k = line.size();
  const std::size_t i = rng.below(k);
  Bytes& f = line[i];
  const std::size_t body = f.size() - 1;  // without the delimiter
  switch (kind) {
    case Corruption::kBitFlips: {
      const std::size_t bits = 1 + rng.below(8);
      for (const std::size_t b : positions(rng, 8 * body, bits))
        f[b / 8] ^= static_cast<std::uint8_t>(1u << (b % 8));
      return 1;
    }
    case Corruption::kSubstitution:
      for (const std::size_t p : positions(rng, body, 1 + rng.below(3)))
        f[p] = static_cast<std::uint8_t>(f[p] ^ (1 + rng.below(255)));
      return 1;
    case Corruption::kTruncation:
      f.erase(f.begin() + static_cast<std::ptrdiff_t>(rng.below(body)), f.end() - 1);
      return 1;
    case Corruption::kInsertion:
      for (std::size_t m = 1 + rng.below(4); m > 0; --m)
        f.insert(f.begin() + static_cast<std::ptrdiff_t>(rng.below(f.size())), rng.byte());
      return 1;
    case Corruption::kDeletion:
      for (std::size_t m = 1 + rng.below(std::min<std::size_t>(4, body)); m > 0; --m)
        f.erase(f.begin() + static_cast<std::ptrdiff_t>(rng.below(f.size() - 1)));
      return 1;
    case Corruption::kSwap: {
      std::size_t j = rng.below(k - 1);
      if (j >= i) ++j;
      std::swap(line[i], line[j]);
      return 1;
    }
    case Corruption::kDuplicate:
      line.insert(line.begin() + static_cast<std::ptrdiff_t>(i) + 1, Bytes(f));
      return 1;
    case Corruption::kReplay: {  // frame r again, after at least one later frame
      const std::size_t r = rng.below(k - 1);
      const std::size_t at = r + 2 + rng.below(k - r - 1);
      line.insert(line.begin() + static_cast<std::ptrdiff_t>(at), Bytes(line[r]));
      return 1;
    }
    case Corruption::kLostDelimiter: {
      const std::size_t a = rng.below(k - 1);
      line[a].pop_back();
      return 2;
    }
    default: {  // kSplice
      std::size_t j = rng.below(k - 1);
      if (j >= i) ++j;
      const Bytes& g = line[j];
      Bytes s(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(1 + rng.below(body)));
      s.insert(s.end(), g.begin() + static_cast<std::ptrdiff_t>(1 + rng.below(g.size() - 2)),
               g.end());
      f = s;
      return 1;
    }
  }
}

// The frame an accepted Frame is, re-encoded in its version (empty if it does not encode).
Bytes encoded(const Frame& f) {
  Bytes b(board::kMaxFrameBytes);
  std::size_t n = 0;
  switch (f.kind) {
    case Frame::Kind::kHello:
      n = board::encode_hello(f.seq, f.hello, b.data(), f.version);
      break;
    case Frame::Kind::kSample:
      n = board::encode_sample(f.seq, f.sample, b.data(), f.version);
      break;
    case Frame::Kind::kConfig:
      n = board::encode_config(f.seq, f.config, b.data(), f.version);
      break;
    case Frame::Kind::kSetpoint:
      n = board::encode_setpoint(f.seq, f.setpoint_counts, b.data(), f.version);
      break;
  }
  b.resize(n);
  return b;
}

// The oracle, independent of the decoder: the frames a receiver may act on, in order. A body
// between two delimiters may be acted on only if it is byte for byte a frame that was sent,
// and then only by the sequence rules of docs/board-protocol.md ("What a receiver drops"),
// written here from the document: a HELLO, or the first frame, always; a frame 1 ... 64 ahead
// of the last accepted one (modulo 2^16); and a frame further ahead or behind only when the
// frame right before it (the last body that was a frame) was out of the window and this one
// is that frame's number + 1. The sequence state follows only the frames that were sent, so a
// corrupted frame whose CRC still matched shows as `acted_on` and every intact frame it makes
// the decoder drop as `good_dropped`.
struct Oracle {
  std::vector<Bytes> allowed;
  std::uint64_t c_acted_on = 0, c_good_dropped = 0;
};

Oracle judge(const Bytes& stream, const std::vector<Sent>& sent, std::uint8_t version) {
  const std::uint8_t accept = static_cast<std::uint8_t>(1u << (version - 1u));
  constexpr std::uint16_t kWindow = 64;  // docs/board-protocol.md
  Oracle o;
  bool have = false;
  std::uint16_t last = 0;
  bool out_before = false;  // the frame before was out of the window
  std::uint16_t out_seq = 0;
  std::size_t from = 1;  // the stream starts with a delimiter
  for (std::size_t at = 1; at < stream.size(); ++at) {
    if (stream[at] != 0) continue;
    const Bytes body(stream.begin() + static_cast<std::ptrdiff_t>(from),
                     stream.begin() + static_cast<std::ptrdiff_t>(at));
    from = at + 1;
    if (body.empty()) continue;
    const Sent* match = nullptr;
    for (const Sent& s : sent)
      if (s.bytes.size() == body.size() + 1 &&
          std::equal(body.begin(), body.end(), s.bytes.begin()))
        match = &s;
    // The firmware's receive loop drops a body longer than its frame buffer before any check.
    const bool c_ok = body.size() <= PAMCTL_WIRE_MAX_FRAME &&
                      pamctl_test_c_unpack(body.data(), body.size(), accept) == PAMCTL_WIRE_OK;
    if (c_ok && match == nullptr) ++o.c_acted_on;
    if (!c_ok && match != nullptr) ++o.c_good_dropped;
    if (match == nullptr) continue;
    const auto ahead = static_cast<std::uint16_t>(match->seq - last);
    const bool in_window = ahead >= 1 && ahead <= kWindow;
    const bool resync = out_before && match->seq == static_cast<std::uint16_t>(out_seq + 1);
    out_before = have && !match->hello && ahead != 0 && !in_window && !resync;
    out_seq = match->seq;
    if (match->hello || !have || in_window || (ahead != 0 && resync)) {
      have = true;
      last = match->seq;
      o.allowed.push_back(match->bytes);
    }
  }
  return o;
}

}  // namespace

const char* to_string(Corruption c) noexcept {
  switch (c) {
    case Corruption::kBitFlips:
      return "bit flips (1-8)";
    case Corruption::kSubstitution:
      return "byte substitution (1-3)";
    case Corruption::kTruncation:
      return "truncation";
    case Corruption::kInsertion:
      return "insertion (1-4 bytes)";
    case Corruption::kDeletion:
      return "deletion (1-4 bytes)";
    case Corruption::kSwap:
      return "swapped frames";
    case Corruption::kDuplicate:
      return "duplicated frame";
    case Corruption::kReplay:
      return "replayed frame";
    case Corruption::kLostDelimiter:
      return "lost delimiter";
    case Corruption::kSplice:
      return "splice (head + tail)";
    default:
      return "?";
  }
}

CorruptionCounts SweepResult::total() const noexcept {
  CorruptionCounts t;
  for (const auto& k : kinds) {
    t.streams += k.streams;
    t.valid_sent += k.valid_sent;
    t.corrupted += k.corrupted;
    t.accepted += k.accepted;
    t.acted_on += k.acted_on;
    t.good_dropped += k.good_dropped;
    t.c_acted_on += k.c_acted_on;
    t.c_good_dropped += k.c_good_dropped;
    t.bytes += k.bytes;
  }
  return t;
}

SweepResult run_corruption_sweep(std::uint64_t seed, std::uint64_t corrupted_frames,
                                 std::uint8_t version) {
  Rng rng(seed);
  SweepResult r;
  std::uint64_t done = 0;
  Frame out[64];
  for (std::uint64_t n = 0; done < corrupted_frames; ++n) {
    const auto kind = static_cast<Corruption>(n % static_cast<std::uint64_t>(Corruption::kCount));
    CorruptionCounts& c = r.kinds[static_cast<std::size_t>(kind)];
    // 2 ... 5 valid frames from one sender, its count starting anywhere (wraps included).
    std::vector<Sent> sent;
    std::uint16_t seq = rng.u16();
    for (std::size_t k = 2 + rng.below(4); k > 0; --k)
      sent.push_back(random_frame(rng, seq++, version));
    std::vector<Bytes> line;
    for (const Sent& s : sent) line.push_back(s.bytes);
    const std::uint64_t touched = corrupt(rng, kind, line);
    Bytes stream = {0x00};  // the receiver is in sync
    for (const Bytes& f : line) stream.insert(stream.end(), f.begin(), f.end());
    if (stream.back() != 0) stream.push_back(0);  // a last lost delimiter: end the body

    board::FrameDecoder d;
    std::vector<Bytes> got;
    std::chrono::steady_clock::duration feeding{};
    for (std::size_t at = 0; at < stream.size();) {
      const std::size_t len = std::min(stream.size() - at, 1 + rng.below(64));
      const auto t0 = std::chrono::steady_clock::now();
      const std::size_t k = d.feed(stream.data() + at, len, out, 64);
      feeding += std::chrono::steady_clock::now() - t0;
      for (std::size_t q = 0; q < k; ++q) got.push_back(encoded(out[q]));
      at += len;
    }
    r.decode_s += std::chrono::duration<double>(feeding).count();
    const Oracle o = judge(stream, sent, version);
    // Both lists in order: what the decoder handed out must be what the oracle allows.
    std::size_t e = 0;
    for (const Bytes& g : got) {
      const auto it =
          std::find(o.allowed.begin() + static_cast<std::ptrdiff_t>(e), o.allowed.end(), g);
      if (g.empty() || it == o.allowed.end()) {
        ++c.acted_on;
        continue;
      }
      const auto idx = static_cast<std::size_t>(it - o.allowed.begin());
      c.good_dropped += idx - e;
      e = idx + 1;
    }
    c.good_dropped += o.allowed.size() - e;
    ++c.streams;
    c.valid_sent += sent.size();
    c.corrupted += touched;
    c.accepted += got.size();
    c.c_acted_on += o.c_acted_on;
    c.c_good_dropped += o.c_good_dropped;
    c.bytes += stream.size();
    done += touched;
  }
  return r;
}

}  // namespace pamctl::test
