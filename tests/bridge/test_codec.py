"""Frame codec: shared vectors, hypothesis properties, and a fuzz run of 100,000 frames.

The decoder must give back exactly the frames that were sent intact, drop every damaged one,
and never lose sync: whatever precedes a good frame (garbage, a truncated frame, a bit-flipped
frame), that frame comes through.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_bridge.codec import (
    ESC,
    SOF,
    Frame,
    FrameDecoder,
    crc16,
    encode_frame,
)

VECTORS = Path(__file__).resolve().parents[1] / "vectors" / "frames.txt"


def _vectors(kind: str) -> list[list[str]]:
    rows = []
    for line in VECTORS.read_text().splitlines():
        fields = line.split()
        if fields and fields[0] == kind:
            rows.append(fields[1:])
    return rows


def _hex(text: str) -> bytes:
    return b"" if text == "-" else bytes.fromhex(text)


def feed_bytewise(decoder: FrameDecoder, wire: bytes) -> list[Frame]:
    out: list[Frame] = []
    for i in range(len(wire)):
        out += decoder.feed(wire[i : i + 1])
    return out


@pytest.mark.parametrize("ascii_hex,crc_hex", _vectors("crc"))
def test_crc_vectors(ascii_hex: str, crc_hex: str) -> None:
    assert crc16(_hex(ascii_hex)) == int(crc_hex, 16)


@pytest.mark.parametrize("cmd,seq,data,wire", _vectors("frame"))
def test_frame_vectors_encode_and_decode(cmd: str, seq: str, data: str, wire: str) -> None:
    expected = Frame(int(cmd, 16), int(seq, 16), _hex(data))
    assert encode_frame(expected.cmd, expected.seq, expected.data) == _hex(wire)
    assert FrameDecoder().feed(_hex(wire)) == [expected]
    assert feed_bytewise(FrameDecoder(), _hex(wire)) == [expected]


@pytest.mark.parametrize("reason,wire", _vectors("bad"))
def test_bad_vector_then_good_frame_yields_only_the_good_one(reason: str, wire: str) -> None:
    cmd, seq, data, good = _vectors("frame")[0]
    decoder = FrameDecoder()
    frames = decoder.feed(_hex(wire) + _hex(good))
    assert frames == [Frame(int(cmd, 16), int(seq, 16), _hex(data))]
    dropped = decoder.stats.crc_errors if reason == "crc" else decoder.stats.bad_frames
    assert dropped == 1
    assert decoder.stats.frames == 1


frames_st = st.builds(
    Frame,
    st.integers(0, 255),
    st.integers(0, 255),
    st.binary(max_size=300) | st.lists(st.sampled_from([SOF, ESC, 0x5E, 0x5D])).map(bytes),
)


# No per-example deadline: the machine is shared, and slowness is not what these tests check.
@given(st.lists(frames_st, max_size=8), st.integers(1, 64))
@settings(deadline=None)
def test_round_trip_in_any_chunking(frames: list[Frame], chunk: int) -> None:
    wire = b"".join(encode_frame(f.cmd, f.seq, f.data) for f in frames)
    decoder = FrameDecoder()
    out: list[Frame] = []
    for i in range(0, len(wire), chunk):
        out += decoder.feed(wire[i : i + chunk])
    assert out == frames
    assert decoder.stats.frames == len(frames)
    assert decoder.stats.garbage_bytes == decoder.stats.bad_frames == 0


@given(frames_st)
@settings(deadline=None)
def test_stuffing_leaves_exactly_one_sof(frame: Frame) -> None:
    wire = encode_frame(frame.cmd, frame.seq, frame.data)
    assert wire[0] == SOF
    assert SOF not in wire[1:]
    # every escape is followed by a valid escaped byte
    for i, b in enumerate(wire):
        if b == ESC:
            assert wire[i + 1] in (0x5E, 0x5D)


@given(st.binary(max_size=200), frames_st)
@settings(deadline=None)
def test_resync_after_garbage(garbage: bytes, frame: Frame) -> None:
    decoder = FrameDecoder()
    out = decoder.feed(garbage + encode_frame(frame.cmd, frame.seq, frame.data))
    assert out[-1] == frame
    # Garbage may happen to contain a valid frame only if it contains an SOF.
    assert len(out) == 1 or SOF in garbage


@given(frames_st, frames_st, st.data())
@settings(deadline=None)
def test_truncated_frame_is_dropped_and_next_survives(
    first: Frame, second: Frame, data: st.DataObject
) -> None:
    wire = encode_frame(first.cmd, first.seq, first.data)
    # From 2 bytes: a lone SOF followed by the next SOF is idle fill, not a frame (as in C).
    cut = data.draw(st.integers(2, len(wire) - 1))
    decoder = FrameDecoder()
    out = decoder.feed(wire[:cut] + encode_frame(second.cmd, second.seq, second.data))
    assert out == [second]
    assert decoder.stats.bad_frames == 1
    assert decoder.stats.crc_errors == 0


def _flip(content: bytes, positions: list[int]) -> bytes:
    damaged = bytearray(content)
    for bit in positions:
        damaged[bit // 8] ^= 1 << (bit % 8)
    return bytes(damaged)


@given(frames_st, st.data())
@settings(max_examples=300, deadline=None)
def test_one_to_three_bit_flips_are_always_rejected(frame: Frame, data: st.DataObject) -> None:
    wire = encode_frame(frame.cmd, frame.seq, frame.data)
    content = _unstuff(wire)
    bits = data.draw(
        st.lists(st.integers(0, len(content) * 8 - 1), min_size=1, max_size=3, unique=True)
    )
    damaged = _stuff(_flip(content, bits))
    decoder = FrameDecoder()
    assert decoder.feed(damaged) == []
    good = Frame(1, 2, b"ok")
    assert decoder.feed(encode_frame(good.cmd, good.seq, good.data)) == [good]


def _unstuff(wire: bytes) -> bytes:
    return wire[1:].replace(b"\x7d\x5e", b"\x7e").replace(b"\x7d\x5d", b"\x7d")


def _stuff(content: bytes) -> bytes:
    return b"\x7e" + content.replace(b"\x7d", b"\x7d\x5d").replace(b"\x7e", b"\x7d\x5e")


def test_idle_sof_fill_is_not_a_bad_frame() -> None:
    # As the C decoder: a SOF right after a SOF carries no frame (a link may idle with them).
    decoder = FrameDecoder()
    good = encode_frame(0x81, 7, b"ok")
    assert decoder.feed(b"\x7e\x7e\x7e" + good + b"\x7e\x7e") == [Frame(0x81, 7, b"ok")]
    assert decoder.stats.bad_frames == 0
    # A frame cut short by the next SOF still is one.
    assert decoder.feed(good[:5] + good) == [Frame(0x81, 7, b"ok")]
    assert decoder.stats.bad_frames == 1


def test_oversized_length_is_dropped_at_once() -> None:
    decoder = FrameDecoder(max_payload=128)
    big = encode_frame(0x81, 0, bytes(129))
    good = encode_frame(0x81, 1, bytes(128))
    assert decoder.feed(big + good) == [Frame(0x81, 1, bytes(128))]
    assert decoder.stats.bad_frames == 1


def test_encode_rejects_out_of_range_fields() -> None:
    with pytest.raises(ValueError):
        encode_frame(256, 0)
    with pytest.raises(ValueError):
        encode_frame(1, -1)


def test_fuzz_100k_random_and_corrupted_frames() -> None:
    """100,000 frames, about a third damaged (content bit flips, wire bit flips, truncation,
    garbage): every intact frame is decoded in order and nothing else is."""
    rng = random.Random(20261213)
    wire = bytearray()
    intact: list[Frame] = []
    damaged_count = 0
    for _ in range(100_000):
        n = rng.choice((0, 1, 4, 9, 30, 100, 250))
        data = bytes(rng.choice((SOF, ESC, rng.randrange(256))) for _ in range(n))
        frame = Frame(rng.randrange(256), rng.randrange(256), data)
        encoded = encode_frame(frame.cmd, frame.seq, frame.data)
        kind = rng.random()
        if kind < 0.66:
            wire += encoded
            intact.append(frame)
            continue
        damaged_count += 1
        if kind < 0.80:
            content = _unstuff(encoded)
            bits = rng.sample(range(len(content) * 8), rng.randint(1, 3))
            wire += _stuff(_flip(content, bits))
        elif kind < 0.90:
            # Flips in the stuffed bytes may break escapes or forge an SOF: still no frame.
            bits = rng.sample(range(8, len(encoded) * 8), rng.randint(1, 3))
            wire += _flip(encoded, bits)
        elif kind < 0.95:
            wire += encoded[: rng.randrange(1, len(encoded))]
        else:
            wire += bytes(rng.randrange(256) for _ in range(rng.randint(1, 40))).replace(
                b"\x7e", b""
            )
    decoder = FrameDecoder(max_payload=256)
    out: list[Frame] = []
    pos = 0
    while pos < len(wire):
        step = rng.randint(1, 4096)
        out += decoder.feed(bytes(wire[pos : pos + step]))
        pos += step
    assert out == intact
    assert damaged_count > 30_000
    stats = decoder.stats
    assert stats.frames == len(intact)
    assert stats.crc_errors > 0 and stats.bad_frames > 0 and stats.garbage_bytes > 0
