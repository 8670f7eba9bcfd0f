"""The map file attaches regions and objects and detects a stale ELF/map pair; the cache is
used on a second load and invalidated when the file changes."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

from fixture_builds import get_build

from workbench.introspect import cache
from workbench.introspect.mapfile import parse_map_file
from workbench.introspect.program import Program


def test_map_regions_sections_and_objects(build_dir: Path) -> None:
    build = get_build("cortex-m3-dwarf4", build_dir)
    map_file = parse_map_file(build.map)
    assert {r.name for r in map_file.regions} >= {"FLASH", "RAM"}
    data = next(s for s in map_file.sections if s.name == ".data")
    assert data.load_address is not None and data.inputs
    program = Program.load(build.elf, map_path=build.map, use_cache=False)
    assert program.warnings == []
    robot = program.by_name["g_robot"]
    assert (robot.region, robot.section) == ("RAM", ".data")
    assert robot.input_object and robot.input_object.endswith(".o")
    table = program.by_name["g_const_table"]
    assert table.region == "FLASH" and table.read_only


def test_stale_map_is_reported(build_dir: Path) -> None:
    elf = get_build("cortex-m3-dwarf4", build_dir).elf
    other_map = get_build("cortex-m3-dwarf5", build_dir).map
    # Same source, but make the maps disagree as two different builds would.
    text = other_map.read_text().replace("0x20000000", "0x20000100")
    stale = build_dir / "stale.map"
    stale.write_text(text)
    program = Program.load(elf, map_path=stale, use_cache=False)
    assert any("different builds" in w for w in program.warnings)


def test_cache_is_used_and_invalidated(build_dir: Path, tmp_path: Path) -> None:
    elf = tmp_path / "fw.elf"
    shutil.copy(get_build("x86_64-dwarf5-O0", build_dir).elf, elf)
    first = Program.load(elf)
    second = Program.load(elf)
    assert not first.from_cache and second.from_cache
    assert [v.to_tuple() for v in first.variables] == [v.to_tuple() for v in second.variables]
    shutil.copy(get_build("x86_64-dwarf4-O2", build_dir).elf, elf)  # a different build
    third = Program.load(elf)
    assert not third.from_cache
    assert third.by_name["g_robot"].address is not None


class _Planted:
    """Unpickling this runs ``touch``: what a planted cache file would do to a pickle cache."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple:
        import os

        return (os.system, (f"touch {self.marker}",))


def _entry_for(elf: Path) -> Path:
    program = Program.load(elf, use_cache=False)
    return cache.entry_path(cache.cache_key(elf, program._content, program.build_id or None))


def test_a_planted_pickle_in_the_cache_runs_nothing(build_dir: Path, tmp_path: Path) -> None:
    elf = tmp_path / "fw.elf"
    shutil.copy(get_build("x86_64-dwarf5-O0", build_dir).elf, elf)
    entry = _entry_for(elf)
    entry.parent.mkdir(parents=True, exist_ok=True)
    marker = tmp_path / "pwned"
    planted = pickle.dumps({"format": cache.FORMAT_VERSION, "data": _Planted(marker)})
    entry.write_bytes(planted)
    entry.with_suffix(".pickle").write_bytes(planted)  # the old cache's file name, too
    program = Program.load(elf)
    assert not marker.exists()
    assert not program.from_cache
    assert len(program.warnings) == 1 and "damaged" in program.warnings[0]
    assert program.by_name["g_robot"].address is not None
    again = Program.load(elf)  # the miss rewrote the entry with good data
    assert again.from_cache and again.warnings == []


def test_a_damaged_cache_entry_is_a_miss_with_one_warning(build_dir: Path, tmp_path: Path) -> None:
    elf = tmp_path / "fw.elf"
    shutil.copy(get_build("x86_64-dwarf5-O0", build_dir).elf, elf)
    entry = _entry_for(elf)
    Program.load(elf)
    good = entry.read_text()
    reference = [v.to_tuple() for v in Program.load(elf, use_cache=False).variables]
    payload = json.loads(good)
    wrong_shape = dict(payload, data={"units": payload["data"]["units"],
                                      "variables": [["g_robot", 5]]})
    wrong_type = dict(payload, data={"units": ["x"], "variables": []})
    for damaged in (good[: len(good) // 2], b"\xff\xfe\x00garbage", json.dumps(wrong_shape),
                    json.dumps(wrong_type), "[]", json.dumps(dict(payload, key="other"))):
        if isinstance(damaged, bytes):
            entry.write_bytes(damaged)
        else:
            entry.write_text(damaged)
        program = Program.load(elf)
        assert not program.from_cache
        assert len(program.warnings) == 1 and "damaged" in program.warnings[0]
        assert [v.to_tuple() for v in program.variables] == reference
