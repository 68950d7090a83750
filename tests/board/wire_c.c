/* wire.h compiled as C99 (as the firmware compiles it), for test_protocol.cpp to compare with
 * the C++ encoders (a SAMPLE frame built here, the way the firmware builds it) and for the
 * corruption sweep (a frame body checked here, the way the firmware checks it). */
#include <pamctl/board/wire.h>

size_t pamctl_test_c_sample_frame(uint16_t seq, uint32_t time_us, uint8_t flags,
                                  uint16_t applied_seq, const uint16_t* counts, uint8_t channels,
                                  uint8_t* frame);

/* A version 2 SAMPLE, laid out as examples/firmware/pamctl_board.c lays it out. */
size_t pamctl_test_c_sample_frame(uint16_t seq, uint32_t time_us, uint8_t flags,
                                  uint16_t applied_seq, const uint16_t* counts, uint8_t channels,
                                  uint8_t* frame) {
  uint8_t payload[PAMCTL_WIRE_SAMPLE_FIXED_V2 + 2u * PAMCTL_WIRE_MAX_CHANNELS];
  uint8_t c;
  if (channels > PAMCTL_WIRE_MAX_CHANNELS) return 0;
  pamctl_wire_put32(payload, time_us);
  payload[4] = flags;
  payload[5] = channels;
  pamctl_wire_put16(payload + 6, applied_seq);
  for (c = 0; c < channels; ++c)
    pamctl_wire_put16(payload + PAMCTL_WIRE_SAMPLE_FIXED_V2 + 2u * c, counts[c]);
  return pamctl_wire_frame(PAMCTL_WIRE_SAMPLE, seq, payload,
                           PAMCTL_WIRE_SAMPLE_FIXED_V2 + 2u * channels, frame);
}

/* The check a board runs on each frame body it receives (the bytes between two delimiters),
 * accepting the versions in `accept` (the reference firmware: PAMCTL_WIRE_ACCEPT_V2):
 * PAMCTL_WIRE_OK or why it is dropped. For the corruption sweep (frame_corruption.cpp). */
int pamctl_test_c_unpack(const uint8_t* cobs, size_t n, uint8_t accept);

int pamctl_test_c_unpack(const uint8_t* cobs, size_t n, uint8_t accept) {
  uint8_t packet[PAMCTL_WIRE_MAX_PACKET];
  uint8_t version, type;
  uint16_t seq;
  size_t plen;
  return pamctl_wire_unpack(cobs, n, accept, packet, &version, &type, &seq, &plen);
}
