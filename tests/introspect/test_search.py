"""Search at any depth (``workbench.introspect.search``) and ``workbench vars --filter``: members
and elements match by name or path without the whole node tree being built."""

from __future__ import annotations

from pathlib import Path

import pytest
from cpp_builds import get_cpp_build
from fixture_builds import get_build
from test_gdb_oracle import run_vars

from workbench.introspect.program import Program
from workbench.introspect.search import search


@pytest.fixture(scope="module")
def program(tmp_path_factory: pytest.TempPathFactory) -> Program:
    out = tmp_path_factory.mktemp("search")
    return Program.load(get_build("x86_64-dwarf5-O0", out).elf, use_cache=False)


def test_a_member_name_finds_every_instance_at_any_depth(program: Program) -> None:
    found = [node.path for node in search(program, "kp")]
    assert found[:4] == ["g_robot.legs[0].pid[0].kp", "g_robot.legs[0].pid[1].kp",
                         "g_robot.legs[1].pid[0].kp", "g_robot.legs[1].pid[1].kp"]
    assert all(path.endswith(".kp") for path in found)
    first = next(iter(search(program, "kp")))
    assert first.address == program.resolve("g_robot.legs[0].pid[0].kp").address


def test_path_patterns_and_globs(program: Program) -> None:
    assert [n.path for n in search(program, "legs[1].pid[0]")][:1] == ["g_robot.legs[1].pid[0]"]
    assert [n.path for n in search(program, "g_robot.legs*.id")] == [
        "g_robot.legs[0].id", "g_robot.legs[1].id"]
    assert [n.path for n in search(program, "g_i8")] == ["g_i8"]
    assert list(search(program, "   ")) == []
    assert list(search(program, "no_such_member_anywhere")) == []


def test_search_is_lazy_and_skips_types_without_a_match(program: Program,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[str] = []
    original = program.children

    def counting(node, max_elements=256):
        calls.append(node.path)
        return original(node, max_elements)

    monkeypatch.setattr(program, "children", counting)
    results = search(program, "kp")
    assert calls == []  # a generator: nothing is expanded before the first result is asked for
    next(results)
    list(results)
    # Only the objects whose type can hold a "kp" are expanded: g_robot and its legs and pids,
    # never the 100,000 elements of g_big_array nor any scalar array.
    assert "g_big_array" not in calls
    assert all(path.startswith(("g_robot", "(*")) or "robot" in path for path in calls), calls
    assert len(calls) < 20


def test_cpp_bases_and_namespaces_are_searched(tmp_path: Path) -> None:
    program = Program.load(get_cpp_build("g++-x86_64-dwarf5-O0", tmp_path).elf, use_cache=False)
    assert [n.path for n in search(program, "other_d")] == ["g_multi.other_d"]
    assert [n.path for n in search(program, "base_x")] == [
        "g_single.base_x", "g_multi.base_x", "g_robot.body.base_x"]
    assert [n.path for n in search(program, "ns::origin.y")] == ["ns::origin.y"]


def test_vars_filter_lists_members_and_elements(program: Program, capsys) -> None:
    records = run_vars(capsys, str(program.path), "--json", "--no-cache", "--filter", "kd")
    paths = [r.get("path") for r in records]
    assert "g_robot.legs[1].pid[0].kd" in paths
    kd = next(r for r in records if r.get("path") == "g_robot.legs[1].pid[0].kd")
    assert kd["address"] == program.resolve("g_robot.legs[1].pid[0].kd").address
    assert kd["type"] == "double"
    # A variable whose name matches is still listed as a variable, as before.
    names = [r["name"] for r in run_vars(capsys, str(program.path), "--json", "--no-cache",
                                          "--filter", "g_robot")]
    assert "g_robot" in names
    flat = run_vars(capsys, str(program.path), "--json", "--flat", "--no-cache",
                    "--filter", "pid")
    assert {r["path"] for r in flat} >= {"g_robot.legs[0].pid[0].kp", "g_robot.legs[1].pid[1].kd"}
    assert len(flat) == len({r["path"] for r in flat})  # nothing listed twice


def test_program_search_is_the_module_search(program: Program) -> None:
    assert [n.path for n in program.search("kd")] == [n.path for n in search(program, "kd")]
    assert [n.path for n in program.search("pid", descend_into_matches=False)][:2] == [
        "g_robot.legs[0].pid", "g_robot.legs[1].pid"]
