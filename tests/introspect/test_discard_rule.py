"""When a variable counts as discarded: only where the linker really dropped it.

A DWARF address is a variable's storage unless it is a linker's tombstone (0) with no symbol of
the variable there (``test_gdb_oracle``'s ``gc_victim``), or lies outside every loadable
segment and every memory region the map file names with no symbol there. The fixture
(``regions.c`` on a Cortex-M3, linked by ``regions.ld``) has a memory-mapped register in the
map's IO region at the AVR-style 0x800020 and one outside every region, both with their
symbols stripped and in sections that are not allocated, and a third one outside every region
whose symbol is kept.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
from pathlib import Path

import pytest
from fixture_builds import FIXTURES, _run

from workbench.cli import cmd_vars
from workbench.introspect.program import Program


@pytest.fixture(scope="module")
def regions(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    out = tmp_path_factory.mktemp("regions")
    elf = out / "regions.elf"
    _run(["arm-none-eabi-gcc", "-mcpu=cortex-m3", "-mthumb", "-g", "-O1", "-ffreestanding",
          "-nostdlib", "-T", str(FIXTURES / "regions.ld"), f"-Wl,-Map={elf}.map",
          str(FIXTURES / "regions.c"), "-o", str(elf)], out)
    _run(["arm-none-eabi-objcopy", "--strip-symbol=io_port", "--strip-symbol=nowhere_reg",
          str(elf)], out)
    return elf, Path(f"{elf}.map")


def listing(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, dict]:
    parser = argparse.ArgumentParser()
    cmd_vars.register(parser.add_subparsers())
    args = parser.parse_args(["vars", *argv, "--json"])
    assert args.func(args) == 0
    return {r["name"]: r for r in json.loads(capsys.readouterr().out)}


def test_a_register_in_a_map_region_is_real(regions: tuple[Path, Path], capsys) -> None:
    elf, map_path = regions
    by_name = listing(capsys, str(elf), "--map", str(map_path))
    assert by_name["io_port"]["storage"] == "static"
    assert by_name["io_port"]["address"] == 0x800020
    assert by_name["io_port"]["region"] == "IO" and by_name["io_port"]["section"] == ".iomem"
    assert by_name["nowhere_reg"]["storage"] == "discarded"
    assert by_name["nowhere_reg"]["address"] is None and by_name["nowhere_reg"]["section"] is None
    assert by_name["named_reg"]["storage"] == "static"
    assert by_name["named_reg"]["address"] == 0x70000004
    assert by_name["counter"]["address"] == 0x20000000 and by_name["counter"]["region"] == "RAM"


def test_without_the_map_only_a_symbol_vouches(regions: tuple[Path, Path], capsys) -> None:
    elf, _ = regions
    by_name = listing(capsys, str(elf))
    assert by_name["io_port"]["storage"] == "discarded" and by_name["io_port"]["address"] is None
    assert by_name["nowhere_reg"]["storage"] == "discarded"
    assert by_name["named_reg"]["storage"] == "static"  # its symbol is there
    assert by_name["counter"]["storage"] == "static"


def test_the_rule_holds_whichever_load_filled_the_cache(regions: tuple[Path, Path]) -> None:
    """The map is not part of the cached listing, so the rule is applied at every load."""
    elf, map_path = regions
    Program.load(elf)  # fills the cache without the map
    with_map = Program.load(elf, map_path)
    assert with_map.from_cache
    assert with_map.by_name["io_port"].storage == "static"
    assert with_map.by_name["io_port"].address == 0x800020
    again = Program.load(elf)
    assert again.from_cache and again.by_name["io_port"].storage == "discarded"


def test_load_segments_are_the_program_headers(regions: tuple[Path, Path]) -> None:
    elf, _ = regions
    text = subprocess.run(["arm-none-eabi-readelf", "-lW", str(elf)], capture_output=True,
                          text=True, check=True, timeout=60).stdout
    expected = [(int(m.group(1), 16), int(m.group(2), 16)) for m in re.finditer(
        r"^\s*LOAD\s+\S+\s+(0x[0-9a-f]+)\s+\S+\s+\S+\s+(0x[0-9a-f]+)", text, re.M)]
    assert expected
    program = Program.load(elf, use_cache=False)
    assert program._elf.load_segments == [(a, n) for a, n in expected if n]
