"""Wide floating-point formats: x86-64's ``__float128`` (IEEE binary128) read and written
through ``elf://`` and checked against the bytes gcc itself put in the image, x87 ``long
double`` kept apart from it, and binary128 in both byte orders down to its edge cases."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import pytest
from fixture_builds import get_build

from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session
from workbench.introspect.program import Program
from workbench.introspect.types import ATE_FLOAT, CType
from workbench.introspect.values import Codec


@pytest.mark.parametrize("name", ["x86_64-dwarf5-O0", "x86_64-dwarf3-O2"])
def test_float128_matches_gcc_and_round_trips(name: str, build_dir: Path) -> None:
    build = get_build(name, build_dir)
    with open_target(f"elf://{build.elf}") as target:
        session = Session(Program.load(target.elf_path), target)
        node = session.resolve("g_quad")
        assert node.size == 16 and "128" in node.type.spell()
        image = target.read_memory(node.address, 16)  # as gcc encoded -1234.5Q
        assert session.codec.encode(node.type, -1234.5) == image
        assert session.read("g_quad") == -1234.5
        assert session.write("g_quad", "3.0e-300") == 3.0e-300
        assert session.read("g_ldouble") == 3.5  # long double stays x87 on the same target
        assert session.write("g_ldouble", "-0.75") == -0.75


QUAD = CType("base", name="_Float128", size=16, encoding=ATE_FLOAT)


@pytest.mark.parametrize("order", ["little", "big"])
@pytest.mark.parametrize(
    "value", [1.0, -2.5, 0.1, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
              -0.0, math.inf, -math.inf]
)
def test_binary128_round_trip(order: str, value: float) -> None:
    codec = Codec(order)
    data = codec.encode(QUAD, value)
    assert len(data) == 16
    back = codec.decode(QUAD, data)
    assert back == value and math.copysign(1, back) == math.copysign(1, value)
    # The top 64 bits hold sign, exponent and the double's first 48 fraction bits.
    if math.isfinite(value) and value != 0 and abs(value) >= 2.2250738585072014e-308:
        high = int.from_bytes(data, order) >> 64
        double_bits = struct.unpack(">Q", struct.pack(">d", value))[0]
        assert high >> 63 == double_bits >> 63
        assert (high >> 48 & 0x7FFF) - 16383 == (double_bits >> 52 & 0x7FF) - 1023
        assert high & ((1 << 48) - 1) == (double_bits & ((1 << 52) - 1)) >> 4


def test_binary128_nan() -> None:
    codec = Codec("little")
    assert math.isnan(codec.decode(QUAD, codec.encode(QUAD, math.nan)))


def test_unsupported_float_width_is_a_clear_error() -> None:
    odd = CType("base", name="_Float16x", size=2, encoding=ATE_FLOAT)
    with pytest.raises(ValueError, match="only 4-, 8- and 16-byte"):
        Codec("little").encode(odd, 1.0)
