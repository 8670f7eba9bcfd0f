"""Write ``frames.txt``: the frame vectors both the C and the Python codec are tested against.

This is a deliberately naive transcription of docs/protocol.md (no shared code with either
codec), so that a mistake in one codec shows up as a disagreement with the vectors. Run it
only when the protocol changes: ``python tests/vectors/make_vectors.py``.
"""

from __future__ import annotations

import binascii
import random
import struct
from pathlib import Path

SOF, ESC = 0x7E, 0x7D


def stuff(content: bytes) -> bytes:
    out = bytearray([SOF])
    for b in content:
        out += bytes([ESC, b ^ 0x20]) if b in (SOF, ESC) else bytes([b])
    return bytes(out)


def with_crc(head: bytes) -> bytes:
    return head + struct.pack("<H", binascii.crc_hqx(head, 0xFFFF))


def content_of(cmd: int, seq: int, data: bytes) -> bytes:
    body = bytes([cmd, seq]) + struct.pack("<H", len(data)) + data
    return with_crc(struct.pack("<H", len(body)) + body)


def main() -> None:
    rng = random.Random(20261213)
    lines = [
        "# Frame vectors for the PC protocol (docs/protocol.md), made by make_vectors.py.",
        "# crc ASCII_HEX CRC_HEX            CRC-16/CCITT-FALSE of the bytes",
        "# frame CMD SEQ DATA_HEX WIRE_HEX  encode(CMD, SEQ, DATA) == WIRE,",
        "#                                  and decode(WIRE) gives it back",
        "# bad REASON WIRE_HEX              fed WIRE and then the first 'frame' vector,",
        "#                                  a decoder yields exactly that one frame",
        "#                                  (REASON: crc, length, escape, truncated)",
        "# DATA_HEX '-' means empty",
        "crc 313233343536373839 29b1",
        "crc - ffff",
    ]
    frames = [
        (0x01, 0x00, b""),
        (0x02, 0x7E, struct.pack("<QH", 0x00007F3A1234567E, 4)),
        (0x03, 0x7D, bytes([0x7E, 0x7D, 0x7E, 0x7D, 0x00, 0xFF])),
        (0x81, 0x05, bytes([0x00, 0x00]) + bytes(range(40))),
        (0xE0, 0xFF, bytes([1]) + struct.pack("<I", 123456) + b"walk: started"),
        (0xE1, 0x10, struct.pack("<12I", *range(100, 112))),
        (0x04, 0x20, bytes([2]) + struct.pack("<IHIH", 0x20000000, 4, 0x2000007E, 8)),
    ]
    for _ in range(12):
        n = rng.choice([0, 1, 2, 7, 31, 64, 200, 1000])
        data = bytes(rng.choice([0x7E, 0x7D, rng.randrange(256)]) for _ in range(n))
        frames.append((rng.randrange(256), rng.randrange(256), data))
    for cmd, seq, data in frames:
        wire = stuff(content_of(cmd, seq, data))
        lines.append(f"frame {cmd:02x} {seq:02x} {data.hex() or '-'} {wire.hex()}")

    good = content_of(0x02, 0x01, struct.pack("<IH", 0x20000000, 4))
    flipped = bytearray(good)
    flipped[6] ^= 0x04
    lines.append(f"bad crc {stuff(bytes(flipped)).hex()}")
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    lines.append(f"bad crc {stuff(bytes(bad_crc)).hex()}")
    # DLEN disagrees with LEN (CRC made valid so only the length check can catch it).
    body = bytes([0x02, 0x01]) + struct.pack("<H", 5) + struct.pack("<IH", 0x20000000, 4)
    head = struct.pack("<H", len(body)) + body
    lines.append(f"bad length {stuff(with_crc(head)).hex()}")
    # LEN below the minimum of 4.
    head = struct.pack("<H", 3) + bytes([0x01, 0x00, 0x00])
    lines.append(f"bad length {stuff(with_crc(head)).hex()}")
    # An escape followed by a byte that is not 0x5E or 0x5D.
    wire = bytearray(stuff(good))
    wire[3:3] = bytes([ESC, 0x41])
    lines.append(f"bad escape {bytes(wire).hex()}")
    # Truncated: the next SOF arrives before the frame is complete; the second frame is good.
    lines.append(f"bad truncated {stuff(good)[:-3].hex()}")
    Path(__file__).with_name("frames.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
