// Corrupted frames fed to the wire protocol's decoders: how many are acted on (issue 19;
// docs/board-protocol.md, "Measured"). Run on demand (bench preset), not in CI:
//
//   bench_frames [--frames N (default 1000000)] [--seed S (default 19)]
//
// The seeded sweep of tests/board/frame_corruption.hpp, run twice in the same process with the
// same seed: once on protocol version 1 (CRC-16, the baseline) and once on version 2 (CRC-32C,
// what the reference firmware speaks). Streams of valid HELLO, SAMPLE (1-8 channels), CONFIG
// and SETPOINT frames, each with one corruption of a kind, fed in random splits to
// pamctl::board::FrameDecoder; every frame body also checked by the C99 build of wire.h
// accepting that version (a board's check). Prints the counts per corruption kind and the
// throughput for each version, then both acted-on counts. Exits 1 if any version 2 frame was
// acted on that the oracle does not allow, or an intact version 2 frame was lost; version 1's
// counts are the baseline (about 2^-16 of the frames whose bytes still parse are acted on, and
// such a frame can cost an intact one) and are reported, not failed on.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <pamctl/board/wire.h>

#include "frame_corruption.hpp"

namespace {

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr, "bench_frames: %s\nusage: bench_frames [--frames N] [--seed S]\n", why);
  std::exit(2);
}

unsigned long long u(std::uint64_t v) { return static_cast<unsigned long long>(v); }

void row(const char* name, const pamctl::test::CorruptionCounts& c) {
  std::printf("%-24s %9llu %9llu %9llu %9llu %9llu %9llu %9llu %9llu\n", name, u(c.streams),
              u(c.corrupted), u(c.valid_sent), u(c.accepted), u(c.acted_on), u(c.good_dropped),
              u(c.c_acted_on), u(c.c_good_dropped));
}

// One version's sweep, printed; returns its total.
pamctl::test::CorruptionCounts sweep(std::uint64_t seed, std::uint64_t frames,
                                     std::uint8_t version) {
  const auto start = std::chrono::steady_clock::now();
  const pamctl::test::SweepResult r = pamctl::test::run_corruption_sweep(seed, frames, version);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("protocol version %u (%s): corrupted frames fed to the decoders (seed %llu)\n",
              static_cast<unsigned>(version), version == PAMCTL_WIRE_V1 ? "CRC-16" : "CRC-32C",
              u(seed));
  std::printf("%-24s %9s %9s %9s %9s %9s %9s %9s %9s\n", "corruption", "streams", "corrupted",
              "valid", "accepted", "acted_on", "good_lost", "c_acted", "c_lost");
  for (std::size_t k = 0; k < r.kinds.size(); ++k)
    row(pamctl::test::to_string(static_cast<pamctl::test::Corruption>(k)), r.kinds[k]);
  const pamctl::test::CorruptionCounts t = r.total();
  row("total", t);
  std::printf(
      "%.2f s in all (%.0f corrupted frames/s with generation and oracle); "
      "FrameDecoder::feed %.3f s for %.1f MB: %.1f MB/s\n\n",
      s, static_cast<double>(t.corrupted) / s, r.decode_s, 1e-6 * static_cast<double>(t.bytes),
      1e-6 * static_cast<double>(t.bytes) / r.decode_s);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t frames = 1000000, seed = 19;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) usage(("missing the value of " + a).c_str());
    if (a == "--frames")
      frames = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--seed")
      seed = std::strtoull(argv[++i], nullptr, 10);
    else
      usage(("unknown option " + a).c_str());
  }
  if (frames == 0) usage("--frames: expected at least 1");

  const pamctl::test::CorruptionCounts v1 = sweep(seed, frames, PAMCTL_WIRE_V1);
  const pamctl::test::CorruptionCounts v2 = sweep(seed, frames, PAMCTL_WIRE_V2);
  std::printf(
      "acted on (decoder + C check): version 1 (CRC-16, baseline) %llu + %llu of %llu "
      "corrupted, %llu intact lost; version 2 (CRC-32C) %llu + %llu of %llu corrupted, %llu "
      "intact lost\n",
      u(v1.acted_on), u(v1.c_acted_on), u(v1.corrupted), u(v1.good_dropped + v1.c_good_dropped),
      u(v2.acted_on), u(v2.c_acted_on), u(v2.corrupted), u(v2.good_dropped + v2.c_good_dropped));
  const bool ok =
      v2.acted_on == 0 && v2.c_acted_on == 0 && v2.good_dropped == 0 && v2.c_good_dropped == 0;
  std::printf("%s\n", ok ? "version 2: zero acted on, no intact frame lost"
                         : "VERSION 2: CORRUPTED OR OUT-OF-SEQUENCE FRAMES ACTED ON OR INTACT "
                           "ONES LOST");
  return ok ? 0 : 1;
}
