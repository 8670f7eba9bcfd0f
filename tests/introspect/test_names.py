"""Names of variables that share an identifier: a global keeps the plain name, the file static
that shares it gets ``file.c::name``, two statics both get their file; names do not depend on
the order of the units, and a declared-only global survives a static of the same name."""

from __future__ import annotations

import subprocess
from pathlib import Path

from fixture_builds import FIXTURES, SOURCES, get_build

from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session
from workbench.introspect.dwarf_scan import RawVariable, ScanResult, UnitInfo
from workbench.introspect.program import Program
from workbench.introspect.symbols import Section, build_variables


def test_global_keeps_its_name_and_the_static_is_qualified(build_dir: Path) -> None:
    build = get_build("x86_64-dwarf3-O0", build_dir)  # at -O0 both statics keep storage
    with open_target(f"elf://{build.elf}") as target:
        program = Program.load(target.elf_path)
        names = set(program.by_name)
        assert {"shared_name", "other.c::shared_name"} <= names
        assert "kitchen.c::shared_name" not in names
        assert program.by_name["shared_name"].unit.endswith("kitchen.c")
        assert program.by_name["shared_name"].external
        # Two statics and no global: both are qualified.
        assert {"kitchen.c::dup_static", "other.c::dup_static"} <= names and "dup_static" \
            not in names
        session = Session(program, target)
        assert (session.read("shared_name"), session.read("other.c::shared_name")) == (33, 44)
        assert (session.read("kitchen.c::dup_static"), session.read("other.c::dup_static")) == \
            (11, 22)


def test_names_do_not_depend_on_the_order_of_units(build_dir: Path) -> None:
    reversed_elf = build_dir / "x86_64-reversed"
    done = subprocess.run(
        ["gcc", "-gdwarf-5", "-O0", "-Wl,--defsym=linker_var=g_i32",
         "-Wl,--defsym=linker_opaque=g_opaque", *map(str, reversed(SOURCES)), "-o",
         str(reversed_elf)], capture_output=True, text=True, timeout=120, cwd=FIXTURES)
    assert done.returncode == 0, done.stderr
    forward = Program.load(get_build("x86_64-dwarf5-O0", build_dir).elf, use_cache=False)
    backward = Program.load(reversed_elf, use_cache=False)
    assert sorted(forward.by_name) == sorted(backward.by_name)
    assert backward.by_name["shared_name"].unit.endswith("kitchen.c")


def _raw(offset: int, unit: int, name: str, address: int | None, external: bool,
         declaration: bool = False) -> RawVariable:
    storage = "static" if address is not None else "none"
    return RawVariable(offset, unit, name, None, address, storage, external, declaration,
                       None, None, None)


def test_name_rules_on_synthetic_scans() -> None:
    units = [UnitInfo(0, 5, 4, "src/a.c"), UnitInfo(100, 5, 4, "src/b.c"),
             UnitInfo(200, 5, 4, "lib/b.c")]
    scan = ScanResult(units=units)
    scan.variables = [
        _raw(10, 0, "x", 0x1000, True),  # global x in a.c
        _raw(110, 1, "x", 0x1004, False),  # static x in src/b.c
        _raw(210, 2, "x", 0x1008, False),  # static x in lib/b.c: same basename
        _raw(20, 0, "y", None, True, declaration=True),  # extern y, defined without debug info
        _raw(120, 1, "y", 0x100C, False),  # static y in src/b.c
        _raw(130, 1, "z", 0x1010, True),  # two globals z (a duplicate definition)
        _raw(220, 2, "z", 0x1014, True),
    ]
    scan.declarations[20] = ("y", None, True)
    sections = [Section(".data", 0x1000, 0x100, True, False, 0)]
    variables = build_variables(scan, sections, {"y": 0x1020}, lambda _o: (None, None))
    names = {(v.name, v.address) for v in variables}
    assert names == {
        ("x", 0x1000),
        ("src/b.c::x", 0x1004),  # b.c::x twice, so the full unit path decides
        ("lib/b.c::x", 0x1008),
        ("y", 0x1020),  # the declared global keeps its name and its symbol's address
        ("b.c::y", 0x100C),
        ("src/b.c::z", 0x1010),  # two globals: neither may take the plain name
        ("lib/b.c::z", 0x1014),
    }
