#!/usr/bin/env python3
"""Writes the binary seed corpora (corpus/dxl_packet, dxl_bus, mcp2221); the Dynamixel ones from the e-manual's
byte-exact example packets (Protocol 2.0 instruction and status packets) and replies built with the same
CRC-16 (poly 0x8005, init 0). Run once; the output is checked in."""
import os

def crc16(data, crc=0):
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc

def stuff(body):
    out = bytearray()
    for b in body:
        out.append(b)
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd":
            out.append(0xFD)
    return bytes(out)

def status(id_, err, params):
    body = stuff(bytes([0x55, err]) + bytes(params))
    ln = len(body) + 2
    pkt = bytes([0xFF, 0xFF, 0xFD, 0x00, id_, ln & 0xFF, ln >> 8]) + body
    c = crc16(pkt)
    return pkt + bytes([c & 0xFF, c >> 8])

def fast_reply(items):  # [(id, err, data)], running CRC after every slot (Fast Sync Read, protocol 2.0 e-manual)
    length = 1 + sum(2 + len(d) + 2 for _, _, d in items)
    pkt = bytearray([0xFF, 0xFF, 0xFD, 0x00, 0xFE, length & 0xFF, length >> 8, 0x55])
    for id_, err, d in items:
        pkt += bytes([err, id_]) + bytes(d)
        c = crc16(pkt)
        pkt += bytes([c & 0xFF, c >> 8])
    return bytes(pkt)

H = bytes.fromhex
manual = {  # e-manual examples, byte exact
    "ping": "FF FF FD 00 01 03 00 01 19 4E",
    "ping_reply": "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D",
    "broadcast_ping": "FF FF FD 00 FE 03 00 01 31 42",
    "read": "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15",
    "read_reply": "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0",
    "write_goal": "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89",
    "empty_ok": "FF FF FD 00 01 04 00 55 00 A1 0C",
    "stuffed_write": "FF FF FD 00 01 0A 00 03 E0 00 FF FF FD FD 01 67 7A",
    "sync_read": "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA",
    "bulk_write": "FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68",
    "fast_sync_reply": "FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08 00 07 1F 08 00 00 16 CA 00 04 FF 03 00 00 D1 9E",
}

def write(target, name, data):
    d = os.path.join(os.path.dirname(__file__), "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)

# dxl_packet: byte 0 picks the LEN limit (0xFF = 1023), the rest is the wire.
for name, hexs in manual.items():
    write("dxl_packet", name, b"\xff" + H(hexs))
write("dxl_packet", "junk_then_reply", b"\xff" + b"\x00\xff\xff\xfd\x07\x12" + H(manual["read_reply"]))
write("dxl_packet", "two_replies", b"\xff" + H(manual["ping_reply"]) + H(manual["empty_ok"]))
write("dxl_packet", "stuffed_status", b"\xff" + status(1, 0, b"\xff\xff\xfd\x01"))

# dxl_bus: byte 0 = retries, then per operation: op, length byte, and the stream's chunks
# (a size byte, then up to 64 reply bytes). op>>5 picks the call, 1 + op%3 the ID.
def chunk(reply):
    out = bytearray()
    for i in range(0, len(reply), 64):
        part = reply[i:i + 64]
        out += bytes([len(part) - 1]) + part
    return bytes(out)

val4 = [0xA6, 0x00, 0x00, 0x00]
write("dxl_bus", "ping", b"\x00" + bytes([0x00, 0x00]) + chunk(status(1, 0, [0x24, 0x04, 0x2D])))
write("dxl_bus", "read4", b"\x00" + bytes([0x21, 0x03]) + chunk(status(1, 0, val4)))
write("dxl_bus", "sync_read", b"\x00" + bytes([0x40, 0x03]) +
      chunk(status(1, 0, val4) + status(2, 0, val4) + status(3, 0, val4)))
write("dxl_bus", "fast_sync_read", b"\x00" + bytes([0x60, 0x03]) +
      chunk(fast_reply([(1, 0, val4), (2, 0, val4), (3, 0x80, val4)])))
write("dxl_bus", "bulk_read", b"\x00" + bytes([0x80, 0x03]) +
      chunk(status(1, 0, val4) + status(2, 0, [0x10, 0x00]) + status(3, 0, [0x01])))
write("dxl_bus", "write_ack", b"\x01" + bytes([0xA0, 0x00]) + chunk(status(1, 0, [])))
write("dxl_bus", "access_error", b"\x00" + bytes([0x21, 0x03]) + chunk(status(1, 0x07, [])))

# mcp2221: per operation op, write length, read length; then the chip's answers, each a
# control byte (even = echo the command, full 64-byte report) and up to 64 report bytes.
def rep(*fields):
    r = bytearray(64)
    for i, v in enumerate(fields):
        r[i] = v
    return b"\x00" + bytes(r)

ok = rep(0, 0x00)                         # command accepted
idle = rep(0, 0x00, 0x00, 0x00, 0, 0, 0, 0, 0x00)   # Status: I2C engine idle (byte 8)
write("mcp2221", "register_read", bytes([0x00, 1, 2]) + ok + idle + ok + rep(0, 0x00, 0x55, 2, 0x12, 0x34))
write("mcp2221", "repeated_start_read", bytes([0x01, 1, 2]) + ok + ok + rep(0, 0x00, 0x55, 2, 0xAB, 0xCD))
write("mcp2221", "register_write", bytes([0x00, 2, 0]) + ok + idle)
write("mcp2221", "address_nack", bytes([0x00, 1, 0]) + ok + rep(0, 0, 0, 0, 0, 0, 0, 0, 0x25, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x40) + ok)
write("mcp2221", "data_not_ready", bytes([0x00, 0, 2]) + ok + rep(0, 0x41, 0x54, 127) + rep(0, 0x00, 0x55, 2, 1, 2))
write("mcp2221", "status_and_speed", bytes([0x02, 0, 0, 0x06, 0, 0]) + rep(0, 0, 0x10, 0x20, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 117) + rep(0, 0, 0, 0x20))
