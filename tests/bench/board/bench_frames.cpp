// Corrupted frames fed to the wire protocol's decoders: how many are acted on (issue 19;
// docs/board-protocol.md, "Measured"). Run on demand (bench preset), not in CI:
//
//   bench_frames [--frames N (default 1000000)] [--seed S (default 19)]
//
// The seeded sweep of tests/board/frame_corruption.hpp: streams of valid HELLO, SAMPLE (1-8
// channels), CONFIG and SETPOINT frames, each with one corruption of a kind, fed in random
// splits to pamctl::board::FrameDecoder; every frame body also checked by the C99 build of
// wire.h (the firmware's check). Prints the counts per corruption kind and the throughput;
// exits 1 if any frame was acted on that the oracle does not allow (or an intact one lost).
// test_board_protocol runs the same sweep with 10^4 frames in CI.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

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

  const auto start = std::chrono::steady_clock::now();
  const pamctl::test::SweepResult r = pamctl::test::run_corruption_sweep(seed, frames);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::printf("corrupted frames fed to the decoders (seed %llu)\n", u(seed));
  std::printf("%-24s %9s %9s %9s %9s %9s %9s %9s %9s\n", "corruption", "streams", "corrupted",
              "valid", "accepted", "acted_on", "good_lost", "c_acted", "c_lost");
  for (std::size_t k = 0; k < r.kinds.size(); ++k)
    row(pamctl::test::to_string(static_cast<pamctl::test::Corruption>(k)), r.kinds[k]);
  const pamctl::test::CorruptionCounts t = r.total();
  row("total", t);
  std::printf(
      "%.2f s in all (%.0f corrupted frames/s with generation and oracle); "
      "FrameDecoder::feed %.3f s for %.1f MB: %.1f MB/s\n",
      s, static_cast<double>(t.corrupted) / s, r.decode_s, 1e-6 * static_cast<double>(t.bytes),
      1e-6 * static_cast<double>(t.bytes) / r.decode_s);
  const bool ok =
      t.acted_on == 0 && t.good_dropped == 0 && t.c_acted_on == 0 && t.c_good_dropped == 0;
  std::printf("%s\n", ok ? "zero acted on" : "CORRUPTED OR OUT-OF-SEQUENCE FRAMES ACTED ON");
  return ok ? 0 : 1;
}
