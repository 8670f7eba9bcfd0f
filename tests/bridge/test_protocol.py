"""Payload encoders and decoders against hand-made byte strings from docs/protocol.md."""

from __future__ import annotations

import math
import struct

import pytest

from firmware_bridge.errors import ProtocolError
from firmware_bridge.params import ParamInfo, ParamType, ParamValue
from firmware_bridge.protocol import (
    Capability,
    Hello,
    LogLevel,
    LogMessage,
    StatusRecord,
    decode_mem_regions,
    encode_masked_write,
    encode_read_many,
    encode_read_mem,
    encode_write_mem,
    parse_reply,
)


def _text(s: str) -> bytes:
    raw = s.encode()
    return bytes([len(raw)]) + raw


HELLO = (
    struct.pack("<HHBBIIQ", 1, 1024, 1, 4, 10000, 0b1_0011_1111, 0x20001234)
    + bytes([3, 0xAA, 0xBB, 0xCC])
    + _text("humanoid-core")
    + _text("0.1.0")
    + _text("fw_identity")
)


def test_hello_decodes_every_field() -> None:
    hello = Hello.decode(HELLO)
    assert hello.protocol_version == 1
    assert hello.max_payload == 1024
    assert hello.byte_order == "big"
    assert hello.address_size == 4
    assert hello.cycle_period_us == 10000
    assert Capability.PARAMETERS in hello.capabilities
    assert Capability.STREAMING not in hello.capabilities
    assert Capability.SIMULATED_BODY in hello.capabilities
    assert hello.anchor_address == 0x20001234
    assert hello.build_id == bytes.fromhex("aabbcc")
    assert (hello.firmware_name, hello.firmware_version) == ("humanoid-core", "0.1.0")
    assert hello.anchor_symbol == "fw_identity"


@pytest.mark.parametrize("cut", [0, 5, 23, len(HELLO) - 1])
def test_short_hello_is_a_protocol_error(cut: int) -> None:
    with pytest.raises(ProtocolError, match="HELLO"):
        Hello.decode(HELLO[:cut])


def test_hello_with_bad_address_size_is_rejected() -> None:
    bad = HELLO[:5] + bytes([3]) + HELLO[6:]
    with pytest.raises(ProtocolError, match="address size"):
        Hello.decode(bad)


def test_status_keeps_known_fields_and_extras() -> None:
    record = StatusRecord.decode(struct.pack("<13I", *range(100, 113)))
    assert record.cycle_counter == 100
    assert record.overruns == 103
    assert record.uptime_ms == 111
    assert record.extra == (112,)
    with pytest.raises(ProtocolError):
        StatusRecord.decode(struct.pack("<11I", *range(11)))
    with pytest.raises(ProtocolError):
        StatusRecord.decode(b"\x00" * 49)


def test_reply_head_and_error_reply() -> None:
    reply = parse_reply(0x82, bytes([0x7E, 0]) + b"\x01\x02")
    assert (reply.cmd, reply.reqseq, reply.status, reply.payload) == (0x02, 0x7E, 0, b"\x01\x02")
    err = parse_reply(0xFF, bytes([5, 1, 0x99]))
    assert (err.cmd, err.reqseq, err.status) == (0x99, 5, 1)
    with pytest.raises(ProtocolError):
        parse_reply(0x82, b"\x01")


def test_memory_request_encoders_match_the_worked_example() -> None:
    assert encode_read_mem(0x00007F3A1234567E, 4, 8) == bytes.fromhex("7e5634123a7f00000400")
    assert encode_write_mem(0x1000, b"\xab", 2) == bytes.fromhex("0010ab")
    assert encode_read_many([(0x20000000, 4), (0x2000007E, 8)], 4) == bytes.fromhex(
        "020000002004007e0000200800"
    )
    assert encode_masked_write(0x10, b"\x01\x00", b"\x0f\x00", 4) == bytes.fromhex(
        "10000000020100" "0f00"
    )
    with pytest.raises(ValueError):
        encode_read_mem(1 << 32, 4, 4)
    with pytest.raises(ValueError):
        encode_masked_write(0, b"\x00" * 9, b"\x00" * 9, 4)
    with pytest.raises(ValueError):
        encode_read_many([], 4)


def test_mem_regions() -> None:
    payload = (
        bytes([2])
        + struct.pack("<IIB", 0x1000, 0x200, 1) + _text("rodata")
        + struct.pack("<IIB", 0x2000, 0x100, 3) + _text("data")
    )
    regions = decode_mem_regions(payload, 4)
    assert [(r.name, r.readable, r.writable) for r in regions] == [
        ("rodata", True, False),
        ("data", True, True),
    ]
    assert regions[1].contains(0x20FC, 4) and not regions[1].contains(0x20FD, 4)
    with pytest.raises(ProtocolError):
        decode_mem_regions(payload[:-1], 4)


def test_param_info_and_value() -> None:
    payload = (
        struct.pack("<HBB", 7, ParamType.F32, 0b10)
        + struct.pack("<4f", 1.5, 0.0, 10.0, 2.0)
        + _text("balance.ankle_pitch.kp")
        + _text("")
        + _text("proportional gain")
    )
    info = ParamInfo.decode(payload)
    assert info.id == 7 and info.type is ParamType.F32
    assert (info.value, info.minimum, info.maximum, info.default) == (1.5, 0.0, 10.0, 2.0)
    assert info.persistent and not info.read_only
    assert info.name == "balance.ankle_pitch.kp" and info.unit == ""
    value = ParamValue.decode(struct.pack("<HBh", 3, ParamType.I16, -5))
    assert (value.id, value.type, value.value) == (3, ParamType.I16, -5)
    with pytest.raises(ProtocolError, match="type"):
        ParamValue.decode(struct.pack("<HBh", 3, 42, -5))


@pytest.mark.parametrize(
    "ptype,good,bad",
    [
        (ParamType.U8, 255, 256),
        (ParamType.I8, -128, -129),
        (ParamType.U16, 65535, -1),
        (ParamType.I32, -(2**31), 2**31),
        (ParamType.BOOL, True, 2),
        (ParamType.F32, 1e38, math.nan),
    ],
)
def test_param_type_encoding_limits(ptype: ParamType, good: float, bad: float) -> None:
    assert ptype.decode(ptype.encode(good)) == pytest.approx(good, rel=1e-6)
    with pytest.raises(ValueError):
        ptype.encode(bad)


def test_log_message_and_level_parsing() -> None:
    msg = LogMessage.decode(bytes([2]) + struct.pack("<I", 1234) + "walk: ✓".encode())
    assert (msg.level, msg.cycle, msg.text) == (LogLevel.WARNING, 1234, "walk: ✓")
    assert LogLevel.parse("Warn") is LogLevel.WARNING
    assert LogLevel.parse("3") is LogLevel.ERROR
    with pytest.raises(ValueError, match="unknown log level"):
        LogLevel.parse("loud")
