"""Command numbers, status codes and typed payloads of the PC protocol, version 1: the generic part.

Vendor-neutral: HELLO, memory, STATUS, LOG and FRAME_ERROR; the parameter codecs are in
``params``, stream records in ``stream``, a firmware's own commands in its extension module
(the bundled humanoid's in ``humanoid``). Everything here is a pure translation between bytes
and dataclasses, following docs/protocol.md: request encoders take the target's
``address_size`` (learnt from HELLO), reply decoders raise ``ProtocolError`` on a payload that
is too short or ill-formed instead of returning half-parsed values. Multi-byte protocol fields
are little-endian; memory contents and parameter values pass through as the protocol defines
them.
"""

from __future__ import annotations

import enum
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field

from .api import ByteOrder
from .errors import BadReply, ProtocolError

PROTOCOL_VERSION = 1
REPLY_FLAG = 0x80
ERROR_REPLY = 0xFF
REQUEST_MAX = 0x5F


class Command(enum.IntEnum):
    HELLO = 0x01
    READ_MEM = 0x02
    WRITE_MEM = 0x03
    READ_MANY = 0x04
    MASKED_WRITE = 0x05
    STATUS_GET = 0x06
    MEM_REGIONS = 0x07
    PARAM_COUNT = 0x10
    PARAM_INFO = 0x11
    PARAM_GET = 0x12
    PARAM_SET = 0x13
    PARAM_SAVE = 0x14
    PARAM_LOAD = 0x15
    PARAM_DEFAULTS = 0x16
    SET_LOG_LEVEL = 0x20
    SET_STATUS_PERIOD = 0x21
    STREAM_CONFIG = 0x30  # streaming: payloads in firmware_bridge.stream
    STREAM_START = 0x31
    STREAM_STOP = 0x32
    STREAM_INFO = 0x33


class Message(enum.IntEnum):
    """Unsolicited firmware -> PC messages."""

    LOG = 0xE0
    STATUS = 0xE1
    STREAM_DATA = 0xE2
    FRAME_ERROR = 0xE3


class Status(enum.IntEnum):
    OK = 0
    UNKNOWN_COMMAND = 1
    BAD_LENGTH = 2
    BAD_CRC = 3
    OUT_OF_RANGE = 4
    READ_ONLY = 5
    BUSY = 6
    BAD_VALUE = 7
    UNKNOWN_PARAM = 8
    STORAGE_ERROR = 9
    TOO_LARGE = 10
    OVER_BUDGET = 11


def status_name(code: int) -> str:
    try:
        return Status(code).name
    except ValueError:
        return f"status {code}"


class Capability(enum.IntFlag):
    MEMORY = 1 << 0
    READ_MANY = 1 << 1
    MASKED_WRITE = 1 << 2
    PARAMETERS = 1 << 3
    LOG = 1 << 4
    STATUS = 1 << 5
    STREAMING = 1 << 6
    MOTION = 1 << 7
    SIMULATED_BODY = 1 << 8


class LogLevel(enum.IntEnum):
    DEBUG = 0
    INFO = 1
    WARNING = 2
    ERROR = 3
    OFF = 4

    @classmethod
    def parse(cls, value: LogLevel | int | str) -> LogLevel:
        """A level from its number or (case-insensitive) name; ``ValueError`` otherwise."""
        if isinstance(value, str):
            key = value.strip().upper()
            if key == "WARN":
                key = "WARNING"
            if key.isdigit():
                return cls(int(key))
            try:
                return cls[key]
            except KeyError:
                names = ", ".join(level.name.lower() for level in cls)
                raise ValueError(f"unknown log level {value!r} (one of {names})") from None
        return cls(value)


class PayloadReader:
    """Reads little-endian fields from a payload, raising ``ProtocolError`` when it runs short."""

    def __init__(self, data: bytes, what: str) -> None:
        self._data = bytes(data)
        self._pos = 0
        self._what = what

    @property
    def remaining(self) -> int:
        return len(self._data) - self._pos

    def take(self, n: int) -> bytes:
        if n < 0 or self._pos + n > len(self._data):
            raise BadReply(
                self._what,
                f"payload too short ({len(self._data)} bytes, needed {self._pos + n})",
            )
        chunk = self._data[self._pos : self._pos + n]
        self._pos += n
        return chunk

    def uint(self, size: int) -> int:
        return int.from_bytes(self.take(size), "little")

    def u8(self) -> int:
        return self.uint(1)

    def u16(self) -> int:
        return self.uint(2)

    def u32(self) -> int:
        return self.uint(4)

    def u64(self) -> int:
        return self.uint(8)

    def blob8(self) -> bytes:
        return self.take(self.u8())

    def text8(self) -> str:
        raw = self.blob8()
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise BadReply(self._what, f"text field is not UTF-8: {raw!r}") from exc

    def rest(self) -> bytes:
        return self.take(self.remaining)

    def done(self) -> None:
        """Raise ``BadReply`` if bytes are left over: a field count or length was wrong."""
        if self.remaining:
            raise BadReply(self._what, f"{self.remaining} byte(s) left over after the last "
                           f"field of a {len(self._data)}-byte payload")


def encode_address(address: int, address_size: int) -> bytes:
    if address < 0 or address >= 1 << (8 * address_size):
        raise ValueError(f"address {address:#x} does not fit in {address_size} bytes")
    return address.to_bytes(address_size, "little")


# --- replies --------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Reply:
    """The common head of every reply: which request it answers and how it went."""

    cmd: int  # the request's command number (for 0xFF replies: the offending one)
    reqseq: int
    status: int
    payload: bytes


def parse_reply(cmd: int, data: bytes) -> Reply:
    """Split a reply frame (``0x81..0xDF`` or ``0xFF``) into its head and payload."""
    reader = PayloadReader(data, f"reply {cmd:#04x}")
    reqseq = reader.u8()
    status = reader.u8()
    if cmd == ERROR_REPLY:
        request_cmd = reader.u8() if reader.remaining else ERROR_REPLY
        return Reply(request_cmd, reqseq, status, reader.rest())
    return Reply(cmd & ~REPLY_FLAG, reqseq, status, reader.rest())


def is_reply(cmd: int) -> bool:
    return cmd == ERROR_REPLY or REPLY_FLAG < cmd <= REPLY_FLAG | REQUEST_MAX


# --- HELLO ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Hello:
    protocol_version: int
    max_payload: int
    byte_order: ByteOrder
    address_size: int
    cycle_period_us: int
    capabilities: Capability
    anchor_address: int
    build_id: bytes
    firmware_name: str
    firmware_version: str
    anchor_symbol: str

    @classmethod
    def decode(cls, payload: bytes) -> Hello:
        r = PayloadReader(payload, "HELLO")
        version = r.u16()
        max_payload = r.u16()
        order = r.u8()
        address_size = r.u8()
        cycle = r.u32()
        caps = r.u32()
        anchor = r.u64()
        build_id = r.blob8()
        name = r.text8()
        fw_version = r.text8()
        anchor_symbol = r.text8()
        if order not in (0, 1):
            raise ProtocolError(f"HELLO: byte order {order} is neither 0 nor 1")
        if address_size not in (2, 4, 8):
            raise ProtocolError(f"HELLO: address size {address_size} is not 2, 4 or 8")
        return cls(
            protocol_version=version,
            max_payload=max_payload,
            byte_order="big" if order else "little",
            address_size=address_size,
            cycle_period_us=cycle,
            capabilities=Capability(caps),
            anchor_address=anchor,
            build_id=build_id,
            firmware_name=name,
            firmware_version=fw_version,
            anchor_symbol=anchor_symbol,
        )


# --- STATUS ---------------------------------------------------------------------------

STATUS_FIELDS = (
    "cycle_counter",
    "last_cycle_ns",
    "max_cycle_ns",
    "overruns",
    "active_module",
    "rx_frames",
    "tx_frames",
    "rx_crc_errors",
    "rx_bad_frames",
    "rx_lost_frames",
    "tx_dropped",
    "uptime_ms",
)


@dataclass(frozen=True, slots=True)
class StatusRecord:
    """The firmware's status; fields a newer firmware appends are kept in ``extra``."""

    cycle_counter: int = 0
    last_cycle_ns: int = 0
    max_cycle_ns: int = 0
    overruns: int = 0
    active_module: int = 0
    rx_frames: int = 0
    tx_frames: int = 0
    rx_crc_errors: int = 0
    rx_bad_frames: int = 0
    rx_lost_frames: int = 0
    tx_dropped: int = 0
    uptime_ms: int = 0
    extra: tuple[int, ...] = field(default=())

    @classmethod
    def decode(cls, payload: bytes) -> StatusRecord:
        if len(payload) % 4:
            raise ProtocolError(f"STATUS: {len(payload)} bytes is not a whole number of u32")
        values = struct.unpack(f"<{len(payload) // 4}I", payload)
        if len(values) < len(STATUS_FIELDS):
            raise ProtocolError(
                f"STATUS: {len(values)} fields, version 1 has {len(STATUS_FIELDS)}"
            )
        known = dict(zip(STATUS_FIELDS, values, strict=False))
        return cls(**known, extra=tuple(values[len(STATUS_FIELDS) :]))

    def as_dict(self) -> dict[str, int]:
        return {name: getattr(self, name) for name in STATUS_FIELDS}


# --- LOG and FRAME_ERROR --------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class LogMessage:
    level: LogLevel | int
    cycle: int
    text: str

    @classmethod
    def decode(cls, payload: bytes) -> LogMessage:
        r = PayloadReader(payload, "LOG")
        level = r.u8()
        cycle = r.u32()
        text = r.rest().decode("utf-8", errors="replace")
        try:
            level_value: LogLevel | int = LogLevel(level)
        except ValueError:
            level_value = level
        return cls(level_value, cycle, text)


@dataclass(frozen=True, slots=True)
class FrameErrorReport:
    status: int
    rx_crc_errors: int
    rx_bad_frames: int

    @classmethod
    def decode(cls, payload: bytes) -> FrameErrorReport:
        r = PayloadReader(payload, "FRAME_ERROR")
        return cls(r.u8(), r.u32(), r.u32())


# --- memory ---------------------------------------------------------------------------


def encode_read_mem(address: int, length: int, address_size: int) -> bytes:
    return encode_address(address, address_size) + struct.pack("<H", length)


def encode_write_mem(address: int, data: bytes, address_size: int) -> bytes:
    if not data:
        raise ValueError("a memory write needs at least one byte")
    return encode_address(address, address_size) + bytes(data)


def encode_read_many(ranges: Sequence[tuple[int, int]], address_size: int) -> bytes:
    if not 1 <= len(ranges) <= 255:
        raise ValueError(f"read-many takes 1..255 ranges, got {len(ranges)}")
    out = bytearray([len(ranges)])
    for address, length in ranges:
        out += encode_read_mem(address, length, address_size)
    return bytes(out)


def encode_masked_write(address: int, value: bytes, mask: bytes, address_size: int) -> bytes:
    if len(value) != len(mask) or not 1 <= len(value) <= 8:
        raise ValueError(
            f"masked write needs value and mask of equal width 1..8, got {len(value)}/{len(mask)}"
        )
    return encode_address(address, address_size) + bytes([len(value)]) + value + mask


@dataclass(frozen=True, slots=True)
class MemRegion:
    start: int
    length: int
    readable: bool
    writable: bool
    name: str

    @property
    def end(self) -> int:
        return self.start + self.length

    def contains(self, address: int, length: int = 1) -> bool:
        return self.start <= address and address + length <= self.end


def decode_mem_regions(payload: bytes, address_size: int) -> list[MemRegion]:
    """The region table; ``BadReply`` unless ``count`` entries fill the payload exactly and
    every region lies inside the address space."""
    r = PayloadReader(payload, "MEM_REGIONS")
    regions = []
    count = r.u8()
    for index in range(count):
        start = r.uint(address_size)
        length = r.uint(address_size)
        flags = r.u8()
        name = r.text8()
        if start + length > 1 << (8 * address_size):
            raise BadReply("MEM_REGIONS", f"region #{index} ({name!r}: {length:#x} bytes at "
                           f"{start:#x}) runs past the end of a {address_size}-byte address space")
        regions.append(MemRegion(start, length, bool(flags & 1), bool(flags & 2), name))
    r.done()
    return regions
