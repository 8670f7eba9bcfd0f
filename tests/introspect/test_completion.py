"""Completion of a path being typed (``workbench.introspect.completion``): the parts after a
separator, and matches of a plain word at any depth, top-level names first."""

from __future__ import annotations

import pytest
from fixture_builds import get_build

from workbench.introspect.completion import complete, completions
from workbench.introspect.program import Program


@pytest.fixture(scope="module")
def program(tmp_path_factory: pytest.TempPathFactory) -> Program:
    out = tmp_path_factory.mktemp("completion")
    return Program.load(get_build("x86_64-dwarf5-O0", out).elf, use_cache=False)


def test_after_a_dot_the_members_are_offered(program: Program) -> None:
    members = [m.path for m in program.children(program.resolve("g_robot.legs[0]"))]
    assert completions(program, "g_robot.legs[0].") == members
    assert completions(program, "g_robot.legs[0].pi") == ["g_robot.legs[0].pid"]
    assert completions(program, "G_ROBOT.LEGS[0].PI") == ["g_robot.legs[0].pid"]


def test_after_a_bracket_the_elements_are_offered(program: Program) -> None:
    assert completions(program, "g_robot.legs[")[:2] == ["g_robot.legs[0]", "g_robot.legs[1]"]
    assert completions(program, "g_robot.legs[1") == ["g_robot.legs[1]"]


def test_a_word_finds_members_at_any_depth_after_the_top_level_names(program: Program) -> None:
    found = completions(program, "kp")
    assert "g_robot.legs[0].pid[0].kp" in found and "g_robot.legs[1].pid[1].kp" in found
    top = [name for name in found if "." not in name and "[" not in name]
    assert found[:len(top)] == top  # variables first
    assert len(completions(program, "kp", limit=3)) == 3
    assert completions(program, "g_i8") == ["g_i8"]


def test_nothing_typed_or_nothing_there(program: Program) -> None:
    assert completions(program, "  ") == []
    assert completions(program, "no_such_thing_anywhere") == []
    assert completions(program, "no_such_var.member") == []


def test_a_deep_search_cut_by_its_budget_says_so_and_a_second_pass_finds_more(program) -> None:
    cut = complete(program, "kp", budget_s=0.0)
    whole = complete(program, "kp", budget_s=5.0)
    assert not cut.finished and whole.finished
    assert len(cut.paths) < len(whole.paths) and whole.paths[:len(cut.paths)] == cut.paths
    assert completions(program, "kp", budget_s=5.0) == whole.paths
