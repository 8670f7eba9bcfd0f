"""Malformed inputs give a clear ``IntrospectError`` (or a map warning) in bounded time.

A fuzz loop truncates and bit-flips a real fixture ELF many times (seeded, so a failure is
reproducible) and loads each result completely, types and leaves included; plus the empty file,
not-an-ELF, an ELF without debug info and garbage map files.
"""

from __future__ import annotations

import random
import subprocess
import time
from pathlib import Path

import pytest
from fixture_builds import get_build

from workbench.introspect.mapfile import MapFileError, parse_map_text
from workbench.introspect.program import IntrospectError, Program

PER_INPUT_SECONDS = 5.0


def load_fully(path: Path, map_path: Path | None = None) -> Program:
    program = Program.load(path, map_path=map_path, use_cache=False)
    for var in program.variables:
        for _leaf in program.leaves(program.node(var), 4):
            pass
    return program


def check(path: Path) -> str:
    start = time.monotonic()
    try:
        load_fully(path)
        outcome = "loaded"
    except IntrospectError as exc:
        assert str(exc), "an error must say what is wrong"
        outcome = "error"
    assert time.monotonic() - start < PER_INPUT_SECONDS
    return outcome


def fuzz_outcomes(original: bytes, victim: Path, *, seed: int, count: int) -> dict[str, int]:
    """Load ``count`` mutants of ``original`` (every fifth truncated, the others with 1, 4 or
    32 bits flipped) and count how each ended: loaded, or a clean error (``check``)."""
    rng = random.Random(seed)
    outcomes = {"loaded": 0, "error": 0}
    for i in range(count):
        data = bytearray(original)
        if i % 5 == 0:
            data = data[: rng.randrange(len(data))]
        else:
            for _ in range(rng.choice((1, 4, 32))):
                data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        victim.write_bytes(bytes(data))
        outcomes[check(victim)] += 1
    return outcomes


@pytest.mark.timeout(240)
@pytest.mark.parametrize("name", ["cortex-m3-dwarf4", "x86_64-dwarf5-O2", "sh-be-dwarf3"])
def test_fuzzed_elves_fail_cleanly(name: str, build_dir: Path, tmp_path: Path) -> None:
    original = get_build(name, build_dir).elf.read_bytes()
    outcomes = fuzz_outcomes(original, tmp_path / "mutant.elf", seed=1234, count=150)
    assert outcomes["error"] > 0  # truncations must be detected, not silently accepted


def test_empty_not_elf_and_no_debug_info(build_dir: Path, tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.write_bytes(b"")
    with pytest.raises(IntrospectError, match="not a usable ELF"):
        Program.load(empty, use_cache=False)
    text = tmp_path / "text.elf"
    text.write_text("hello, I am not an ELF file\n" * 10)
    with pytest.raises(IntrospectError, match="not a usable ELF"):
        Program.load(text, use_cache=False)
    with pytest.raises(IntrospectError, match="cannot read"):
        Program.load(tmp_path / "missing.elf", use_cache=False)
    stripped = tmp_path / "stripped.elf"
    subprocess.run(["objcopy", "--strip-debug", str(get_build("x86_64-dwarf5-O2", build_dir).elf),
                    str(stripped)], check=True)
    with pytest.raises(IntrospectError, match="no DWARF debug info"):
        Program.load(stripped, use_cache=False)


def test_garbage_map_files_warn_and_the_elf_still_works(build_dir: Path, tmp_path: Path) -> None:
    build = get_build("cortex-m3-dwarf4", build_dir)
    real_map = build.map.read_text()
    rng = random.Random(99)
    for i in range(40):
        garbage = tmp_path / f"garbage{i}.map"
        if i == 0:
            garbage.write_bytes(bytes(rng.randrange(256) for _ in range(5000)))
        else:
            chars = list(real_map)
            for _ in range(50):
                chars[rng.randrange(len(chars))] = chr(rng.randrange(32, 127))
            garbage.write_text("".join(chars[: rng.randrange(len(chars))]))
        start = time.monotonic()
        program = load_fully(build.elf, garbage)
        assert time.monotonic() - start < PER_INPUT_SECONDS
        assert program.by_name["g_robot"].address is not None
    program = Program.load(build.elf, map_path=tmp_path / "garbage0.map", use_cache=False)
    assert any("map file ignored" in w for w in program.warnings)
    with pytest.raises(MapFileError):
        parse_map_text("just some text\n")
