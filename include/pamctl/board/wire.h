/* The wire format between the PC and the rig's sensor board (docs/board-protocol.md, a stable
 * contract). Plain C99, header-only and allocation-free, so that the same code frames and
 * checks the bytes in the board's firmware (avr-gcc, examples/firmware/) and on the PC
 * (pamctl::board, <pamctl/board/protocol.hpp>): one definition of the format, two users.
 *
 * A frame on the wire is a COBS-encoded packet followed by one 0x00 delimiter. The packet is
 *
 *   version (1 byte) | type (1) | sequence (2) | payload (0 ... PAMCTL_WIRE_MAX_PAYLOAD bytes)
 *   | CRC over all the bytes before it
 *
 * where the CRC is CRC-32C (4 bytes) in version 2 and CRC-16/CCITT-FALSE (2 bytes) in version
 * 1. Version 2 also carries the applied setpoint's sequence number in a SAMPLE. Every
 * multi-byte field is little-endian. Nothing here allocates, prints or fails silently: each
 * function returns a length (0 on a bad input) or a status code. */
#ifndef PAMCTL_BOARD_WIRE_H
#define PAMCTL_BOARD_WIRE_H

#include <stddef.h>
#include <stdint.h>

/* Protocol versions. Version 1: CRC-16. Version 2: CRC-32C, and the applied setpoint's
 * sequence number in each SAMPLE. A receiver decodes the versions it is told to accept
 * (pamctl_wire_unpack's mask); a frame of any other version is dropped (counted). */
#define PAMCTL_WIRE_V1 1u
#define PAMCTL_WIRE_V2 2u
/* The version pamctl_wire_frame() writes and the reference firmware speaks. */
#define PAMCTL_WIRE_VERSION PAMCTL_WIRE_V2
/* Bits of pamctl_wire_unpack's `accept` mask: 1 << (version - 1). */
#define PAMCTL_WIRE_ACCEPT_V1 0x01u
#define PAMCTL_WIRE_ACCEPT_V2 0x02u
#define PAMCTL_WIRE_ACCEPT_ALL (PAMCTL_WIRE_ACCEPT_V1 | PAMCTL_WIRE_ACCEPT_V2)

/* Frame types. Board -> PC: HELLO, SAMPLE. PC -> board: CONFIG, SETPOINT. */
#define PAMCTL_WIRE_HELLO 0x01u    /* firmware version, channels, rate, watchdog */
#define PAMCTL_WIRE_SAMPLE 0x10u   /* board time, status flags, raw ADC counts */
#define PAMCTL_WIRE_CONFIG 0x02u   /* requested rate and watchdog; the board answers HELLO */
#define PAMCTL_WIRE_SETPOINT 0x20u /* regulator setpoint in DAC/PWM counts */

/* Sensor channels, in the order a SAMPLE carries them (HELLO lists the ones a board has). */
#define PAMCTL_WIRE_CH_PRESSURE 1u
#define PAMCTL_WIRE_CH_FIBER 2u
#define PAMCTL_WIRE_CH_LOAD 3u
#define PAMCTL_WIRE_CH_LASER 4u
#define PAMCTL_WIRE_MAX_CHANNELS 8u

/* SAMPLE status flags. */
#define PAMCTL_WIRE_FLAG_VENTED 0x01u      /* the board's watchdog vented: no valid setpoint */
#define PAMCTL_WIRE_FLAG_ADC_OVERRUN 0x02u /* a sampling period was missed before this sample */
#define PAMCTL_WIRE_FLAG_RX_ERRORS 0x04u   /* the board dropped a bad frame since the last sample */
#define PAMCTL_WIRE_FLAG_FRESH_BOOT 0x08u  /* first sample after a reset */
/* Version 2: the sample's applied_seq is the sequence number of the last SETPOINT the board
 * applied before taking it (clear: no SETPOINT applied since the boot or the last CONFIG). */
#define PAMCTL_WIRE_FLAG_APPLIED 0x10u

#define PAMCTL_WIRE_HEADER 4u /* version, type, sequence */
#define PAMCTL_WIRE_CRC_V1 2u /* CRC-16/CCITT-FALSE */
#define PAMCTL_WIRE_CRC_V2 4u /* CRC-32C */
#define PAMCTL_WIRE_MAX_PAYLOAD 32u
#define PAMCTL_WIRE_MAX_PACKET (PAMCTL_WIRE_HEADER + PAMCTL_WIRE_MAX_PAYLOAD + PAMCTL_WIRE_CRC_V2)
/* COBS adds at most one byte per 254 and the code byte; plus the 0x00 delimiter. */
#define PAMCTL_WIRE_MAX_FRAME (PAMCTL_WIRE_MAX_PACKET + PAMCTL_WIRE_MAX_PACKET / 254u + 2u)

/* Payload sizes by type. SAMPLE: board_time_us (4), flags (1), channel count (1), in version 2
 * then applied_seq (2); then 2 bytes per channel. */
#define PAMCTL_WIRE_SAMPLE_FIXED_V1 6u
#define PAMCTL_WIRE_SAMPLE_FIXED_V2 8u
#define PAMCTL_WIRE_SETPOINT_SIZE 2u
#define PAMCTL_WIRE_CONFIG_SIZE 4u /* rate_hz (2), watchdog_ms (2) */
#define PAMCTL_WIRE_HELLO_FIXED 12u
/* HELLO: fw major, minor, patch (3), rate_hz (2), watchdog_ms (2), adc_bits (1),
 * setpoint_max (2), reserved (1), channel count (1), then one channel id per channel. */

/* CRC-16/CCITT-FALSE: polynomial 0x1021, initial value 0xFFFF, no reflection, no final XOR
 * (check value of the ASCII bytes "123456789": 0x29B1). */
static inline uint16_t pamctl_wire_crc16(const uint8_t* data, size_t n) {
  uint16_t crc = 0xFFFFu;
  for (size_t i = 0; i < n; ++i) {
    crc ^= (uint16_t)((uint16_t)data[i] << 8);
    for (int b = 0; b < 8; ++b)
      crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
  }
  return crc;
}

/* CRC-32C (Castagnoli): polynomial 0x1EDC6F41 (reflected 0x82F63B78), initial value
 * 0xFFFFFFFF, input and output reflected, final XOR 0xFFFFFFFF (check value of the ASCII bytes
 * "123456789": 0xE3069283). Chosen over IEEE 802.3's CRC-32 for its Hamming distance at our
 * lengths (Koopman, "32-bit cyclic redundancy codes for Internet applications", DSN 2002): it
 * detects every error of up to 5 bits in messages of up to 5243 bits, IEEE's only up to 268
 * bits, and a packet here is up to 42 bytes (336 bits). A nibble table of 16 entries (64
 * bytes) keeps it cheap on an 8-bit board: two lookups per byte. */
static const uint32_t pamctl_wire_crc32c_nibble[16] = {
    0x00000000u, 0x105EC76Fu, 0x20BD8EDEu, 0x30E349B1u, 0x417B1DBCu, 0x5125DAD3u,
    0x61C69362u, 0x7198540Du, 0x82F63B78u, 0x92A8FC17u, 0xA24BB5A6u, 0xB21572C9u,
    0xC38D26C4u, 0xD3D3E1ABu, 0xE330A81Au, 0xF36E6F75u};

static inline uint32_t pamctl_wire_crc32c(const uint8_t* data, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    crc = (crc >> 4) ^ pamctl_wire_crc32c_nibble[crc & 0x0Fu];
    crc = (crc >> 4) ^ pamctl_wire_crc32c_nibble[crc & 0x0Fu];
  }
  return crc ^ 0xFFFFFFFFu;
}

/* The CRC's size in bytes in a packet of `version`; 0 for a version this header does not
 * know. */
static inline size_t pamctl_wire_crc_size(uint8_t version) {
  return version == PAMCTL_WIRE_V2 ? PAMCTL_WIRE_CRC_V2
                                   : (version == PAMCTL_WIRE_V1 ? PAMCTL_WIRE_CRC_V1 : 0u);
}

/* A SAMPLE's fixed part (before the counts) in `version`. */
static inline size_t pamctl_wire_sample_fixed(uint8_t version) {
  return version == PAMCTL_WIRE_V1 ? PAMCTL_WIRE_SAMPLE_FIXED_V1 : PAMCTL_WIRE_SAMPLE_FIXED_V2;
}

/* COBS-encodes `n` bytes of `in` into `out` (room for n + n/254 + 1 bytes), without the 0x00
 * delimiter. Returns the encoded length. */
static inline size_t pamctl_wire_cobs_encode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t code_at = 0, w = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
      continue;
    }
    out[w++] = in[i];
    if (++code == 0xFF) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
    }
  }
  out[code_at] = code;
  return w;
}

/* Decodes `n` COBS bytes (no delimiter, none of them 0x00) into `out` (room for `cap` bytes).
 * Returns the decoded length, or 0 for a malformed input (a 0x00 byte, a code running past the
 * end, or more than `cap` bytes). */
static inline size_t pamctl_wire_cobs_decode(const uint8_t* in, size_t n, uint8_t* out,
                                             size_t cap) {
  size_t r = 0, w = 0;
  while (r < n) {
    const uint8_t code = in[r++];
    if (code == 0 || r + (size_t)(code - 1) > n) return 0;
    for (uint8_t k = 1; k < code; ++k) {
      if (in[r] == 0 || w >= cap) return 0;
      out[w++] = in[r++];
    }
    if (code != 0xFF && r < n) {
      if (w >= cap) return 0;
      out[w++] = 0;
    }
  }
  return w;
}

static inline void pamctl_wire_put16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)(v & 0xFFu);
  p[1] = (uint8_t)(v >> 8);
}
static inline uint16_t pamctl_wire_get16(const uint8_t* p) {
  return (uint16_t)(p[0] | ((uint16_t)p[1] << 8));
}
static inline void pamctl_wire_put32(uint8_t* p, uint32_t v) {
  pamctl_wire_put16(p, (uint16_t)(v & 0xFFFFu));
  pamctl_wire_put16(p + 2, (uint16_t)(v >> 16));
}
static inline uint32_t pamctl_wire_get32(const uint8_t* p) {
  return (uint32_t)pamctl_wire_get16(p) | ((uint32_t)pamctl_wire_get16(p + 2) << 16);
}

/* Builds one frame of protocol `version` (PAMCTL_WIRE_V1 or PAMCTL_WIRE_V2): header,
 * `payload` (`n` bytes, at most PAMCTL_WIRE_MAX_PAYLOAD, laid out for that version), CRC, COBS,
 * delimiter, into `frame` (room for PAMCTL_WIRE_MAX_FRAME bytes). Returns the frame length
 * including the delimiter, or 0 when the payload is too long or the version unknown. */
static inline size_t pamctl_wire_frame_version(uint8_t version, uint8_t type, uint16_t seq,
                                               const uint8_t* payload, size_t n, uint8_t* frame) {
  uint8_t packet[PAMCTL_WIRE_MAX_PACKET];
  const size_t crc_size = pamctl_wire_crc_size(version);
  if (n > PAMCTL_WIRE_MAX_PAYLOAD || crc_size == 0) return 0;
  packet[0] = version;
  packet[1] = type;
  pamctl_wire_put16(packet + 2, seq);
  for (size_t i = 0; i < n; ++i) packet[PAMCTL_WIRE_HEADER + i] = payload[i];
  const size_t body = PAMCTL_WIRE_HEADER + n;
  if (version == PAMCTL_WIRE_V2)
    pamctl_wire_put32(packet + body, pamctl_wire_crc32c(packet, body));
  else
    pamctl_wire_put16(packet + body, pamctl_wire_crc16(packet, body));
  const size_t len = pamctl_wire_cobs_encode(packet, body + crc_size, frame);
  frame[len] = 0;
  return len + 1;
}

/* pamctl_wire_frame_version() in PAMCTL_WIRE_VERSION (2), what the reference firmware sends. */
static inline size_t pamctl_wire_frame(uint8_t type, uint16_t seq, const uint8_t* payload, size_t n,
                                       uint8_t* frame) {
  return pamctl_wire_frame_version((uint8_t)PAMCTL_WIRE_VERSION, type, seq, payload, n, frame);
}

/* Status of pamctl_wire_unpack(). */
#define PAMCTL_WIRE_OK 0
#define PAMCTL_WIRE_BAD_COBS 1    /* not valid COBS, or longer than a packet can be */
#define PAMCTL_WIRE_TOO_SHORT 2   /* fewer bytes than header and CRC */
#define PAMCTL_WIRE_BAD_CRC 3     /* the CRC does not match */
#define PAMCTL_WIRE_BAD_VERSION 4 /* a protocol version the receiver does not accept */
#define PAMCTL_WIRE_BAD_LENGTH 5  /* a payload length its type does not have */
#define PAMCTL_WIRE_BAD_TYPE 6    /* an unknown frame type */

/* The payload length a frame of `type` in `version` must have, given its first bytes
 * (`payload`, `n`); -1 when the type is unknown. SAMPLE and HELLO carry their channel count. */
static inline int pamctl_wire_expected_payload(uint8_t version, uint8_t type,
                                               const uint8_t* payload, size_t n) {
  switch (type) {
    case PAMCTL_WIRE_SETPOINT:
      return (int)PAMCTL_WIRE_SETPOINT_SIZE;
    case PAMCTL_WIRE_CONFIG:
      return (int)PAMCTL_WIRE_CONFIG_SIZE;
    case PAMCTL_WIRE_SAMPLE: {
      const size_t fixed = pamctl_wire_sample_fixed(version);
      if (n < fixed) return (int)fixed;
      const uint8_t channels = payload[5];
      if (channels > PAMCTL_WIRE_MAX_CHANNELS) return -2;
      return (int)(fixed + 2u * channels);
    }
    case PAMCTL_WIRE_HELLO: {
      if (n < PAMCTL_WIRE_HELLO_FIXED) return (int)PAMCTL_WIRE_HELLO_FIXED;
      const uint8_t channels = payload[11];
      if (channels > PAMCTL_WIRE_MAX_CHANNELS) return -2;
      return (int)(PAMCTL_WIRE_HELLO_FIXED + channels);
    }
    default:
      return -1;
  }
}

/* Checks and unpacks one COBS frame body (the bytes between two delimiters), accepting the
 * versions in `accept` (PAMCTL_WIRE_ACCEPT_*: the PC takes both, the reference firmware only
 * version 2). The version byte says which CRC follows the payload. On PAMCTL_WIRE_OK,
 * `packet` (room for PAMCTL_WIRE_MAX_PACKET bytes) holds the decoded packet and *version,
 * *type, *seq, *payload_len are set; the payload starts at packet + PAMCTL_WIRE_HEADER. */
static inline int pamctl_wire_unpack(const uint8_t* cobs, size_t n, uint8_t accept, uint8_t* packet,
                                     uint8_t* version, uint8_t* type, uint16_t* seq,
                                     size_t* payload_len) {
  const size_t len = pamctl_wire_cobs_decode(cobs, n, packet, PAMCTL_WIRE_MAX_PACKET);
  if (len == 0) return PAMCTL_WIRE_BAD_COBS;
  const uint8_t v = packet[0];
  const size_t crc_size = pamctl_wire_crc_size(v);
  if (crc_size == 0 || !(accept & (1u << (v - 1u)))) return PAMCTL_WIRE_BAD_VERSION;
  if (len < PAMCTL_WIRE_HEADER + crc_size) return PAMCTL_WIRE_TOO_SHORT;
  const size_t body = len - crc_size;
  if (v == PAMCTL_WIRE_V2 ? pamctl_wire_get32(packet + body) != pamctl_wire_crc32c(packet, body)
                          : pamctl_wire_get16(packet + body) != pamctl_wire_crc16(packet, body))
    return PAMCTL_WIRE_BAD_CRC;
  const size_t plen = body - PAMCTL_WIRE_HEADER;
  const int expected =
      pamctl_wire_expected_payload(v, packet[1], packet + PAMCTL_WIRE_HEADER, plen);
  if (expected == -1) return PAMCTL_WIRE_BAD_TYPE;
  if (expected < 0 || (size_t)expected != plen) return PAMCTL_WIRE_BAD_LENGTH;
  *version = v;
  *type = packet[1];
  *seq = pamctl_wire_get16(packet + 2);
  *payload_len = plen;
  return PAMCTL_WIRE_OK;
}

/* ---- a sender's sequence numbers (docs/board-protocol.md, "What a receiver drops") ------
 * A receiver acts on a frame 1 ... PAMCTL_WIRE_SEQ_WINDOW ahead of the last one it accepted
 * (modulo 2^16), counting the skipped numbers as lost. A frame further ahead, or behind, is
 * not acted on but remembered as a candidate; when the next frame that passes the checks is
 * the candidate + 1, the receiver follows it (a resync: the sender restarted its count, or the
 * line was out for more than the window). So a frame whose sequence number was corrupted (and
 * whose CRC still matched) costs at most one intact frame, never a lockout, and a real outage
 * of any length costs one frame more than it lost. A HELLO, and on the board a CONFIG,
 * restarts the check (pamctl_wire_seq_restart). */
#define PAMCTL_WIRE_SEQ_WINDOW 64u

/* The receiver's state: 6 bytes, zero-initialised = nothing accepted yet. */
struct pamctl_wire_seq {
  uint16_t last;          /* the last accepted sequence number */
  uint16_t candidate;     /* the out-of-window frame before, when have_candidate */
  uint8_t have_last;      /* something was accepted */
  uint8_t have_candidate; /* the frame before this one was out of the window */
};

/* Verdicts of pamctl_wire_seq_check(): act on the frame only for NEXT and RESYNC. */
#define PAMCTL_WIRE_SEQ_NEXT 0      /* 1 ... WINDOW ahead (or the first frame): accepted */
#define PAMCTL_WIRE_SEQ_RESYNC 1    /* continues the out-of-window frame before it: accepted */
#define PAMCTL_WIRE_SEQ_DUPLICATE 2 /* the last accepted number again: dropped */
#define PAMCTL_WIRE_SEQ_BEHIND 3    /* behind the last accepted one: dropped, a candidate */
#define PAMCTL_WIRE_SEQ_AHEAD 4     /* more than WINDOW ahead: dropped, a candidate */

/* Starts the check again at `seq`, which is accepted (a HELLO; a CONFIG on the board). */
static inline void pamctl_wire_seq_restart(struct pamctl_wire_seq* s, uint16_t seq) {
  s->last = seq;
  s->have_last = 1u;
  s->have_candidate = 0u;
}

/* Checks `seq` of a frame that passed pamctl_wire_unpack(); returns a PAMCTL_WIRE_SEQ_*
 * verdict and sets *lost to the sequence numbers that never arrived (0 unless accepted; 0 for
 * a resync backwards, where the number is unknown). */
static inline int pamctl_wire_seq_check(struct pamctl_wire_seq* s, uint16_t seq, uint16_t* lost) {
  const uint16_t ahead = (uint16_t)(seq - s->last);
  const uint8_t continues = s->have_candidate && seq == (uint16_t)(s->candidate + 1u);
  *lost = 0u;
  s->have_candidate = 0u;
  if (!s->have_last) {
    pamctl_wire_seq_restart(s, seq);
    return PAMCTL_WIRE_SEQ_NEXT;
  }
  if (ahead == 0u) return PAMCTL_WIRE_SEQ_DUPLICATE;
  if (ahead <= PAMCTL_WIRE_SEQ_WINDOW) {
    *lost = (uint16_t)(ahead - 1u);
    s->last = seq;
    return PAMCTL_WIRE_SEQ_NEXT;
  }
  if (continues) {
    /* The candidate arrived (counted as dropped), the numbers between it and `last` did not. */
    if (ahead < 0x8000u) *lost = (uint16_t)(ahead - 2u);
    s->last = seq;
    return PAMCTL_WIRE_SEQ_RESYNC;
  }
  s->candidate = seq;
  s->have_candidate = 1u;
  return ahead < 0x8000u ? PAMCTL_WIRE_SEQ_AHEAD : PAMCTL_WIRE_SEQ_BEHIND;
}

#endif /* PAMCTL_BOARD_WIRE_H */
