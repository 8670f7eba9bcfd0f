"""The variable listing's fast paths keep its output exact: the cached type summaries of a warm
``vars --json``, its JSON writer, and the ELF reader on compressed debug sections."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

from fixture_builds import get_build
from test_gdb_oracle import run_vars

from workbench.cli.cmd_vars import json_text
from workbench.introspect.program import Program


def test_a_warm_listing_equals_the_cold_one_without_building_types(
        build_dir: Path, tmp_path: Path, capsys) -> None:
    elf = tmp_path / "fw.elf"
    shutil.copy(get_build("x86_64-dwarf5-O2", build_dir).elf, elf)
    cold = run_vars(capsys, str(elf), "--json")
    uncached = run_vars(capsys, str(elf), "--json", "--no-cache")
    warm_program = Program.load(elf)
    summaries = warm_program.type_summaries()
    assert warm_program.from_cache and warm_program._resolver is None  # no DIE was read
    assert run_vars(capsys, str(elf), "--json") == cold == uncached
    by_name = {r["name"]: r for r in cold}
    for var, (spelled, size, _read_only) in zip(warm_program.variables, summaries, strict=True):
        assert (by_name[var.name]["type"], by_name[var.name]["size"]) == (spelled, size)


def test_json_text_is_json_dumps_indent_2() -> None:
    cases = [
        [], [{}], [{"a": 1}],
        [{"name": 'x"y\\\u00fc\n}\u0001{', "address": None, "ro": True, "n": -3, "f": False}],
        [{"a": "}, {"}, {"b": 2, "c": "[1, 2]"}],
        [{"a": 1.5}], [{"a": [1, {"b": 2}]}],  # not flat: handed to the json module
    ]
    for records in cases:
        assert json_text(records) == json.dumps(records, indent=2)


def test_compressed_debug_sections_read_the_same(build_dir: Path, tmp_path: Path) -> None:
    original = get_build("x86_64-dwarf4-O0", build_dir).elf
    compressed = tmp_path / "compressed.elf"
    subprocess.run(["objcopy", "--compress-debug-sections=zlib", str(original),
                    str(compressed)], check=True)
    plain = Program.load(original, use_cache=False)
    packed = Program.load(compressed, use_cache=False)
    assert [v.to_tuple()[:4] for v in packed.variables] == [
        v.to_tuple()[:4] for v in plain.variables]
    node = packed.resolve("g_robot.legs[1].pid[0].kd")
    assert node.address == plain.resolve("g_robot.legs[1].pid[0].kd").address
    assert node.type.spell() == "double"
