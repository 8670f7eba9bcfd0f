"""Frame codec of the PC protocol (docs/protocol.md): encoding and an incremental decoder.

Pure functions and classes on bytes, no I/O and no threads, so that the same code serves the
link reader, the tests and the fuzzer. The decoder accepts bytes in chunks of any size, returns
every complete frame as soon as its last byte arrives, counts what it had to drop (CRC errors,
bad frames, garbage between frames) and resynchronises on the next SOF byte, which never occurs
inside a stuffed frame.
"""

from __future__ import annotations

import binascii
import re
import struct
from dataclasses import dataclass

SOF = 0x7E
ESC = 0x7D
ESC_XOR = 0x20
HEADER_SIZE = 4  # CMD, SEQ, DLEN (u16): LEN counts these plus DATA
MAX_LEN = 0xFFFF

_ESCAPED = {SOF ^ ESC_XOR: SOF, ESC ^ ESC_XOR: ESC}
# One stuffed frame may be as large as LEN's range allows; the decoder takes a tighter limit
# once the peer has told its max_payload.
DEFAULT_MAX_PAYLOAD = MAX_LEN - HEADER_SIZE
_SPECIAL = re.compile(b"[\x7d\x7e]")
_LEN = struct.Struct("<H")
_BODY_HEAD = struct.Struct("<BBH")


def crc16(content: bytes) -> int:
    """CRC-16/CCITT-FALSE, the frame check of the protocol."""
    return binascii.crc_hqx(content, 0xFFFF)


@dataclass(frozen=True, slots=True)
class Frame:
    """One decoded frame: command number, the sender's sequence number and the data."""

    cmd: int
    seq: int
    data: bytes


def stuff(content: bytes) -> bytes:
    """SOF followed by ``content`` with every SOF and ESC byte escaped."""
    escaped = content.replace(b"\x7d", b"\x7d\x5d").replace(b"\x7e", b"\x7d\x5e")
    return b"\x7e" + escaped


def encode_frame(cmd: int, seq: int, data: bytes = b"") -> bytes:
    """The wire bytes of one frame; raises ``ValueError`` for fields out of their range."""
    if not 0 <= cmd <= 0xFF or not 0 <= seq <= 0xFF:
        raise ValueError(f"cmd and seq must be bytes, got cmd={cmd} seq={seq}")
    if len(data) > DEFAULT_MAX_PAYLOAD:
        raise ValueError(f"frame data of {len(data)} bytes exceeds {DEFAULT_MAX_PAYLOAD}")
    body = _BODY_HEAD.pack(cmd, seq, len(data)) + bytes(data)
    head = _LEN.pack(len(body)) + body
    return stuff(head + _LEN.pack(crc16(head)))


@dataclass(slots=True)
class DecoderStats:
    """What the decoder saw: good frames, CRC errors, other dropped frames, stray bytes."""

    frames: int = 0
    crc_errors: int = 0
    bad_frames: int = 0
    garbage_bytes: int = 0


class FrameDecoder:
    """Incremental decoder: ``feed(chunk)`` returns the frames completed by that chunk.

    ``max_payload`` bounds DLEN; a frame announcing more is dropped at once instead of
    swallowing the next frames while waiting for bytes that will never come.
    """

    def __init__(self, max_payload: int = DEFAULT_MAX_PAYLOAD) -> None:
        self.stats = DecoderStats()
        self.max_payload = max_payload
        self._in_frame = False
        self._escape = False
        self._content = bytearray()
        self._needed = 2  # bytes of content until the next decision (LEN, then the whole frame)

    @property
    def max_payload(self) -> int:
        return self._max_payload

    @max_payload.setter
    def max_payload(self, value: int) -> None:
        if not 0 <= value <= DEFAULT_MAX_PAYLOAD:
            raise ValueError(f"max_payload must be in 0..{DEFAULT_MAX_PAYLOAD}, got {value}")
        self._max_payload = value

    def reset(self) -> None:
        """Forget a partial frame (counters are kept)."""
        self._in_frame = False
        self._escape = False
        self._content.clear()
        self._needed = 2

    def feed(self, chunk: bytes) -> list[Frame]:
        frames: list[Frame] = []
        pos = 0
        end = len(chunk)
        while pos < end:
            if not self._in_frame:
                start = chunk.find(SOF, pos)
                if start < 0:
                    self.stats.garbage_bytes += end - pos
                    break
                self.stats.garbage_bytes += start - pos
                self._begin()
                pos = start + 1
                continue
            pos = self._take(chunk, pos, end, frames)
        return frames

    def _begin(self) -> None:
        self._in_frame = True
        self._escape = False
        self._content.clear()
        self._needed = 2

    def _drop(self) -> None:
        self.stats.bad_frames += 1
        self._in_frame = False

    def _take(self, chunk: bytes, pos: int, end: int, frames: list[Frame]) -> int:
        """Consume bytes of the current frame from ``chunk[pos:end]``; return the new position."""
        byte = chunk[pos]
        if self._escape:
            self._escape = False
            if byte == SOF:  # the frame was cut short; this SOF starts the next one
                self._drop()
                return pos
            if byte not in _ESCAPED:
                self._drop()
                return pos + 1
            self._content.append(_ESCAPED[byte])
            pos += 1
        elif byte == SOF:
            if self._content:
                self._drop()  # truncated: the next frame began before this one was complete
                return pos
            self._begin()  # SOF right after SOF carries no frame: idle fill, as the C decoder says
            return pos + 1
        elif byte == ESC:
            self._escape = True
            return pos + 1
        else:
            # Copy the run of plain bytes up to the next special byte, but no further than the
            # frame needs: anything after a complete frame is the caller's next business.
            limit = min(end, pos + self._needed - len(self._content))
            match = _SPECIAL.search(chunk, pos, limit)
            stop = match.start() if match else limit
            self._content += chunk[pos:stop]
            pos = stop
        if len(self._content) >= self._needed:
            self._decide(frames)
        return pos

    def _decide(self, frames: list[Frame]) -> None:
        content = self._content
        if self._needed == 2:
            (length,) = _LEN.unpack_from(content)
            if length < HEADER_SIZE or length > self._max_payload + HEADER_SIZE:
                self._drop()
                return
            self._needed = length + 4  # LEN field, body, CRC
            return
        self._in_frame = False
        crc_offset = self._needed - 2
        (received_crc,) = _LEN.unpack_from(content, crc_offset)
        if crc16(bytes(content[:crc_offset])) != received_crc:
            self.stats.crc_errors += 1
            return
        cmd, seq, dlen = _BODY_HEAD.unpack_from(content, 2)
        if dlen != crc_offset - 2 - HEADER_SIZE:
            self.stats.bad_frames += 1
            return
        self.stats.frames += 1
        frames.append(Frame(cmd, seq, bytes(content[6:crc_offset])))
