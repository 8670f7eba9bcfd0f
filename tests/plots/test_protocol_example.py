"""The streaming worked example of docs/protocol.md, byte for byte, through the Python side."""

from __future__ import annotations

import math
import re
from pathlib import Path

from firmware_bridge.stream import FRAME_OVERHEAD, HEADER, encode_config

DOC = (Path(__file__).resolve().parents[2] / "docs" / "protocol.md").read_text()


def _hex_after(label: str) -> bytes:
    match = re.search(re.escape(label) + r"\s+((?:[0-9A-F]{2}\s*)+)", DOC)
    assert match, f"{label} not in docs/protocol.md"
    return bytes.fromhex(match.group(1))


def test_config_request_matches_the_doc() -> None:
    assert encode_config(0, 7, [(0x20000100, 4)], 1, 2, 4) == _hex_after("request DATA:")


def test_config_reply_cost_matches_the_formula() -> None:
    reply = _hex_after("reply DATA:")
    assert reply[:2] == bytes([5, 0])
    sample, record, cost, used, budget = (int.from_bytes(reply[2:4], "little"),
                                          int.from_bytes(reply[4:6], "little"),
                                          int.from_bytes(reply[6:10], "little"),
                                          int.from_bytes(reply[10:14], "little"),
                                          int.from_bytes(reply[14:18], "little"))
    assert (sample, record) == (4, HEADER.size + 2 * 4)
    assert cost == used == math.ceil((FRAME_OVERHEAD + record) * 1e6 / (10_000 * 1 * 2))
    assert budget == 80_000


def test_record_matches_the_doc() -> None:
    data = _hex_after("STREAM_DATA DATA:")
    stream, tag, count, seq, cycle = HEADER.unpack_from(data)
    assert (stream, tag, count, seq, cycle) == (0, 7, 2, 0, 101)
    body = data[HEADER.size :]
    assert len(body) == 2 * 4
    import struct

    assert struct.unpack("<2f", body) == (1.0, 2.0)
