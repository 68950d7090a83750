#pragma once
/// @file
/// A seeded corruption sweep of the wire protocol (docs/board-protocol.md, "Measured"): short
/// streams of valid frames of every kind (HELLO, SAMPLE with 1-8 channels, CONFIG, SETPOINT),
/// all of one protocol version, each stream with one corruption, fed in random splits to a
/// FrameDecoder (which accepts both versions, as the PC's does), every frame body also to the
/// C99 build of wire.h's unpack accepting that version (what a board of that version runs). An
/// independent oracle says what a receiver may act on: a frame body that is byte for byte one of
/// the frames sent, whose sequence number passes the documented rules; anything else accepted is
/// "acted on". Used by bench_frames (10^6 frames, on demand) and by test_board_protocol (10^4, in
/// CI).

#include <array>
#include <cstddef>
#include <cstdint>

namespace pamctl::test {

/// What is done to a stream of valid frames.
enum class Corruption {
  kBitFlips,       ///< 1-8 random bits of one frame flipped
  kSubstitution,   ///< 1-3 bytes of one frame replaced by other values
  kTruncation,     ///< one frame cut short (its delimiter kept)
  kInsertion,      ///< 1-4 random bytes inserted into one frame
  kDeletion,       ///< 1-4 bytes deleted from one frame
  kSwap,           ///< two frames exchanged (the later arrives first)
  kDuplicate,      ///< one frame sent twice in a row
  kReplay,         ///< an earlier frame sent again later
  kLostDelimiter,  ///< the delimiter between two frames lost: one merged body
  kSplice,         ///< the head of one frame joined to the tail of another
  kCount
};

/// "bit flips", "substitution", ...
const char* to_string(Corruption c) noexcept;

/// Counts of one corruption kind.
struct CorruptionCounts {
  std::uint64_t streams = 0;         ///< streams made (one corruption each)
  std::uint64_t valid_sent = 0;      ///< valid frames encoded (before the corruption)
  std::uint64_t corrupted = 0;       ///< frames the corruption touched
  std::uint64_t accepted = 0;        ///< frames the decoder handed out
  std::uint64_t acted_on = 0;        ///< handed out but not allowed by the oracle: must be 0
  std::uint64_t good_dropped = 0;    ///< allowed by the oracle but not handed out: must be 0
  std::uint64_t c_acted_on = 0;      ///< bodies the C unpack passed that are not frames sent
  std::uint64_t c_good_dropped = 0;  ///< frames sent, intact, that the C unpack refused
  std::uint64_t bytes = 0;           ///< bytes fed
};

/// The sweep's result, per kind.
struct SweepResult {
  std::array<CorruptionCounts, static_cast<std::size_t>(Corruption::kCount)> kinds{};
  double decode_s = 0.0;  ///< wall time spent in FrameDecoder::feed [s]
  /// Sum over the kinds.
  CorruptionCounts total() const noexcept;
};

/// Makes streams of protocol `version` (PAMCTL_WIRE_V1 or PAMCTL_WIRE_V2) until at least
/// `corrupted_frames` frames were corrupted, cycling through the kinds; the same `seed` and
/// version give the same streams (and version 1 the streams of the sweep before version 2).
SweepResult run_corruption_sweep(std::uint64_t seed, std::uint64_t corrupted_frames,
                                 std::uint8_t version);

}  // namespace pamctl::test
