"""Scanner constructs that gcc does not emit for the fixtures: ``DW_OP_addrx`` through
``.debug_addr`` (clang's DWARF 5 default) and thread-local variables, built byte by byte in
both byte orders, plus a unit that claims to run past the end of the section."""

from __future__ import annotations

import struct

import pytest

from workbench.introspect.dwarf_scan import DebugSections, DwarfFormatError, scan

# Abbreviations: 1 = compile unit (children) with DW_AT_addr_base (sec_offset);
# 2 = variable with DW_AT_name (string) and DW_AT_location (exprloc).
ABBREV = bytes([1, 0x11, 1, 0x73, 0x17, 0, 0, 2, 0x34, 0, 0x03, 0x08, 0x02, 0x18, 0, 0, 0])


def unit(order: str, dies: bytes) -> bytes:
    body = struct.pack(order + "HBBI", 5, 1, 4, 0) + dies
    return struct.pack(order + "I", len(body)) + body


def variable(name: str, expr: bytes) -> bytes:
    return bytes([2]) + name.encode() + b"\0" + bytes([len(expr)]) + expr


@pytest.mark.parametrize("order", ["<", ">"])
def test_addrx_and_tls_locations(order: str) -> None:
    addresses = struct.pack(order + "III", 0x1000, 0x20000010, 0xDEAD)
    addr = struct.pack(order + "IHBB", 4 + len(addresses), 5, 4, 0) + addresses
    dies = (
        bytes([1]) + struct.pack(order + "I", 8)  # addr_base: just after the .debug_addr header
        + variable("by_index", bytes([0xA1, 1]))  # DW_OP_addrx 1
        + variable("direct", bytes([0x03]) + struct.pack(order + "I", 0x20000020))
        + variable("per_thread", bytes([0x03]) + struct.pack(order + "I", 8) + bytes([0xE0]))
        + b"\0"
    )  # fmt: skip
    result = scan(DebugSections(unit(order, dies), ABBREV, addr=addr, little_endian=order == "<"))
    found = {v.name: (v.storage, v.address) for v in result.variables}
    assert found == {
        "by_index": ("static", 0x20000010),
        "direct": ("static", 0x20000020),
        "per_thread": ("tls", None),
    }


def test_bad_address_index_and_overlong_unit_are_errors() -> None:
    dies = bytes([1]) + struct.pack("<I", 8) + variable("lost", bytes([0xA1, 9])) + b"\0"
    with pytest.raises(DwarfFormatError, match=r"outside \.debug_addr"):
        scan(DebugSections(unit("<", dies), ABBREV, addr=b"\0" * 12))
    overlong = bytearray(unit("<", dies))
    overlong[0:4] = struct.pack("<I", 10_000)
    with pytest.raises(DwarfFormatError, match="past the end"):
        scan(DebugSections(bytes(overlong), ABBREV))
