#!/usr/bin/env python3
"""Writes tests/fuzz/corpus/board_frames/hello_and_samples_v2.bin: a HELLO and five SAMPLEs in
wire protocol version 2 (docs/board-protocol.md), encoded here from the document, independently
of wire.h: CRC-32C bit by bit, COBS, little-endian fields. Its first byte is the fuzzer's chunk
size (tests/fuzz/targets.cpp, board_frames). test_board_protocol decodes it
(FrameDecoder.DecodesFramesMadeByAnIndependentEncoder).

Usage: python3 tests/golden/make_board_frames_v2.py
"""
import pathlib
import struct


def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF


def cobs(data):
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
            continue
        block.append(b)
        if len(block) == 254:
            out += b"\xff" + block
            block = bytearray()
    return bytes(out + bytes([len(block) + 1]) + block)


def frame(ftype, seq, payload):
    packet = struct.pack("<BBH", 2, ftype, seq) + payload
    return cobs(packet + struct.pack("<I", crc32c(packet))) + b"\x00"


HELLO, SAMPLE, APPLIED = 0x01, 0x10, 0x10
# fw 2.0.0, 1000 Hz, watchdog 250 ms, 10 bits, setpoint max 1023, reserved, 3 channels 1 2 3
stream = frame(HELLO, 0, struct.pack("<BBBHHBHBB", 2, 0, 0, 1000, 250, 10, 1023, 0, 3) + b"\x01\x02\x03")
for s in range(1, 6):
    # board time, flags (APPLIED), 3 channels, applied setpoint seq 100 + s, counts
    stream += frame(SAMPLE, s, struct.pack("<IBBH3H", 1000 * s, APPLIED, 3, 100 + s, s, 512, 1023 - s))
out = pathlib.Path(__file__).resolve().parent.parent / "fuzz/corpus/board_frames/hello_and_samples_v2.bin"
out.write_bytes(b"\x05" + stream)
print(f"wrote {out} ({len(stream) + 1} bytes)")
