"""Pointer following and incomplete types, with gdb as the oracle.

Through ``elf://`` on every fixture build (the image's initial pointer values are link-time
addresses, which gdb reads from the file just the same): paths with ``->``, unary ``*``,
``(*p).x`` and pointer indexing land where gdb says, bitfields behind pointers included; the
struct ``kitchen.c`` only declares is completed from ``other.c``'s definition, both behind a
pointer and as the type of a declared-only variable. Then values, writes (a pointee's own
section and constness decide), clear errors for NULL, wild, ``void *`` and function pointers,
the ``follow`` API a tree uses, and ``sim://``, where pointers hold run-time addresses.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest
from fixture_builds import BUILD_NAMES, get_build
from gdb_query import ask

from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session, WriteRefused
from workbench.cli import cmd_read
from workbench.cli.common import UserError
from workbench.introspect.program import IntrospectError, Node, Program

POINTER_PATHS = [
    "*g_int_ptr",
    "**g_int_ptr_ptr",
    "(*g_int_ptr_ptr)[0]",
    "g_row_ptr[3]",
    "g_robot_ptr->legs[1].pid[0].kd",
    "(*g_robot_ptr).pos.y",
    "g_robot_ptr->word",  # a member of an anonymous union, behind a pointer
    "g_robot_ptr->legs[0].mode",
    "g_robot_const_ptr->pos.x",
    "*g_string_ptr",
    "g_string_ptr[2]",
    "g_const_ptr[1]",
    "g_opaque_ptr->b",  # struct opaque is incomplete in kitchen.c, complete in other.c
    "g_opaque_ptr->next->next->a",
    "linker_opaque.b",  # declared only, with the incomplete type
    "g_linker_opaque_ptr->next",
]
BITFIELDS = [("g_flags_ptr", "delta"), ("g_flags_ptr", "wide"), ("g_flags_ptr", "big")]
EXPANDED = ["g_robot_ptr", "g_opaque_ptr", "g_flags_ptr"]  # every leaf of *p against gdb


@pytest.fixture
def elf_session(request: pytest.FixtureRequest, build_dir: Path) -> Any:
    build = get_build(getattr(request, "param", "x86_64-dwarf5-O0"), build_dir)
    with open_target(f"elf://{build.elf}") as target:
        yield build, Session(Program.load(target.elf_path), target)


def _record(node: Node) -> dict:
    return {"address": node.address, "size": node.size, "type": node.type.spell(),
            "bit_offset": node.bit_offset, "bit_size": node.bit_size}


@pytest.mark.parametrize("elf_session", BUILD_NAMES, indirect=True)
def test_followed_paths_agree_with_gdb(elf_session: Any, tmp_path: Path) -> None:
    build, session = elf_session
    ours: list[dict] = []
    query: list[dict] = []
    for path in POINTER_PATHS:
        ours.append(_record(session.resolve(path)))
        query.append({"expr": path})
    for pointer, member in BITFIELDS:
        ours.append(_record(session.resolve(f"{pointer}->{member}")))
        query.append({"expr": f"{pointer}->{member}", "parent": f"(*{pointer})",
                      "member": member})
    leaves = [leaf for name in EXPANDED
              for leaf in session.program.leaves(session.follow(session.resolve(name)))]
    for leaf in leaves:
        ours.append(_record(leaf))
        if leaf.is_bitfield:
            parent, _, member = leaf.path.rpartition(".")
            query.append({"expr": leaf.path, "parent": parent, "member": member})
        else:
            query.append({"expr": leaf.path})
    answers = ask(build, query, tmp_path)
    mismatches = [(q["expr"], mine, theirs) for q, mine, theirs in zip(query, ours, answers,
                                                                        strict=True)
                  if mine != theirs]
    assert not mismatches, mismatches[:5]
    assert len(leaves) > 30  # the robot alone has more: a lost expansion fails here


def test_values_and_writes_through_pointers(elf_session: Any) -> None:
    _, session = elf_session
    assert session.read("**g_int_ptr_ptr") == -320000
    assert session.read("g_row_ptr[3]") == 8  # g_matrix[1][3]
    assert session.read("g_opaque_ptr->next->next->a") == 7
    assert session.read("*g_opaque_ptr") == {"a": 7, "b": 0.5,
                                             "next": session.read("g_opaque_ptr")}
    assert session.read("*g_string_ptr") == ord("h")
    assert session.format("g_robot_ptr->legs[0].mode",
                          session.read("g_robot_ptr->legs[0].mode")) == "MODE_WALK"
    # A masked write of a bitfield behind a pointer; its neighbours keep their values.
    assert session.write("g_flags_ptr->level", "6") == 6
    assert (session.read("g_flags.level"), session.read("g_flags.delta")) == (6, -7)
    # The pointer is const, the robot it points to is not.
    assert session.write("g_robot_const_ptr->pos.x", "-100") == -100
    assert session.read("g_robot.pos.x") == -100
    assert session.write("g_row_ptr[3]", "0x55") == 0x55
    assert session.read("g_matrix[1][3]") == 0x55


@pytest.mark.parametrize(
    ("path", "why"),
    [
        ("g_const_ptr[1]", "read-only"),  # const uint32_t in .rodata
        ("*g_string_ptr", "read-only"),  # a const char of a string literal
    ],
)
def test_writes_to_const_pointees_are_refused(elf_session: Any, path: str, why: str) -> None:
    _, session = elf_session
    before = session.read(path)
    with pytest.raises(WriteRefused, match=why):
        session.write(path, "1")
    assert session.read(path) == before


@pytest.mark.parametrize(
    ("path", "why"),
    [
        ("*g_null_ptr", "g_null_ptr is NULL"),
        ("g_null_ptr->version", "g_null_ptr is NULL"),
        ("*g_wild_ptr", "points to 0x7ffff000, which the target cannot read"),
        ("*g_void_ptr", r"void \*: what it points to has no type"),
        ("*g_func_ptr", "function pointer"),
        ("g_i32->x", "not a pointer"),
        ("*g_i32", "not a pointer"),
        ("g_robot_ptr->nope", "no member 'nope'"),
        ("g_robot_ptr.version", "not a struct or union"),
        ("(*g_robot_ptr.version", r"missing '\)'"),
        ("g_robot_ptr->", "member name must follow"),
        ("*nope", "no variable named 'nope'"),
    ],
)
def test_bad_pointer_paths_are_clear_errors(elf_session: Any, path: str, why: str) -> None:
    _, session = elf_session
    with pytest.raises(IntrospectError, match=why):
        session.read(path)


def test_paths_through_pointers_need_a_target(elf_session: Any) -> None:
    _, session = elf_session
    with pytest.raises(IntrospectError, match="needs a target"):
        session.program.resolve("g_robot_ptr->version")
    # Paths without pointers resolve statically as before, with every spelling of an index.
    assert session.program.resolve("g_matrix[0x2][ 3 ]").address == \
        session.program.resolve("g_matrix[2][3]").address


def test_follow_api_for_a_tree(elf_session: Any) -> None:
    _, session = elf_session
    program = session.program
    pointer = session.resolve("g_robot_ptr")
    assert program.followable(pointer)
    assert not program.followable(session.resolve("g_void_ptr"))
    assert not program.followable(session.resolve("g_func_ptr"))
    assert not program.followable(session.resolve("g_i32"))
    robot = session.follow(pointer)
    assert robot.path == "(*g_robot_ptr)" and robot.through_pointer
    assert robot.address == program.by_name["g_robot"].address
    children = program.children(robot)
    assert children[0].path == "(*g_robot_ptr).version"
    assert session.read_node(children[0]) == 7
    # Every child path is itself a path the session resolves to the same place.
    assert all(session.resolve(c.path).address == c.address for c in children)
    third = session.follow(session.resolve("g_row_ptr"), 3)
    assert third.path == "g_row_ptr[3]" and session.read_node(third) == 8
    assert session.write_node(third, "9") == 9
    assert session.read("g_matrix[1][3]") == 9


def test_incomplete_struct_is_completed_lazily(build_dir: Path) -> None:
    build = get_build("cortex-m3-dwarf4", build_dir)
    with open_target(f"elf://{build.elf}") as target:
        program = Program.load(target.elf_path)
        pointer = program.node(program.by_name["g_opaque_ptr"])
        declared = pointer.type.strip().target
        assert declared is not None and declared.incomplete  # nothing looked it up yet
        assert program.resolver._definitions is None
        assert program.followable(pointer)  # completes it from other.c's definition
        assert not declared.incomplete and declared.byte_size == 24
        assert [m.name for m in declared.members] == ["a", "b", "next"]
        opaque = program.node(program.by_name["linker_opaque"])
        assert opaque.size == 24 and opaque.address == program.by_name["g_opaque"].address


def test_type_index_is_cached(build_dir: Path, tmp_path: Path) -> None:
    import shutil

    from workbench.introspect.program import Program

    elf = tmp_path / "fw.elf"
    shutil.copy(get_build("x86_64-dwarf4-O2", build_dir).elf, elf)
    first = Program.load(elf)
    assert first.node(first.by_name["linker_opaque"]).size == 24
    second = Program.load(elf)
    assert second.from_cache
    # Program imports the scanner when it first needs it, from its own module.
    import workbench.introspect.dwarf_type_index as program_module

    def no_scan(_sections: object) -> None:
        raise AssertionError("the type index must come from the cache")

    original = program_module.scan_type_definitions
    program_module.scan_type_definitions = no_scan  # type: ignore[assignment]
    try:
        assert second.node(second.by_name["linker_opaque"]).size == 24
    finally:
        program_module.scan_type_definitions = original


def _cli(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    cmd_read.register(parser.add_subparsers())
    return parser.parse_args(list(argv))


def test_cli_reads_through_pointers(build_dir: Path, capsys) -> None:
    build = get_build("sh-be-dwarf5", build_dir)
    args = _cli("read", f"elf://{build.elf}", "g_robot_ptr->legs[1].pid[0].kd",
                "g_robot_ptr->legs[0].mode", "**g_int_ptr_ptr")
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "g_robot_ptr->legs[1].pid[0].kd = 0.125" in out
    assert "g_robot_ptr->legs[0].mode = MODE_WALK" in out and "**g_int_ptr_ptr = -320000" in out
    args = _cli("read", f"elf://{build.elf}", "g_null_ptr->version")
    with pytest.raises(UserError, match="NULL"):
        args.func(args)


@pytest.fixture
def sim_session() -> Any:
    from firmware_bridge.native import SIM_LIBRARY, NativeBuildMissing, native_path

    try:
        native_path(SIM_LIBRARY)
    except NativeBuildMissing as exc:
        pytest.fail(str(exc))  # the bundled robot is part of the product: missing is a failure
    with open_target("sim://", timeout=2.0) as target:
        from workbench.introspect.program import Program

        yield Session(Program.load(target.elf_path, map_path=target.map_path), target)


def test_sim_pointers_hold_run_time_addresses(sim_session: Session) -> None:
    session = sim_session
    program = session.program
    assert session.bias != 0
    # The ring's buffer pointer holds the run-time address of its static storage: followed,
    # it lands on that variable's ELF address (the bias is not added a second time).
    value = session.pointer_value(session.resolve("sim_tx.buf"))
    storage = next(v for v in program.variables if v.c_name == "sim_tx_storage")
    assert value == storage.address + session.bias
    assert session.resolve("*sim_tx.buf").address == storage.address
    assert session.resolve("sim_tx.buf[5]").address == storage.address + 5
    # A parameter's definition, through the registry's table of pointers.
    definition = session.read("*param_table[0]")
    assert isinstance(definition, dict) and definition["name"] != 0
    name = "".join(chr(session.read(f"param_table[0]->name[{i}]")) for i in range(3))
    assert name.isprintable() and len(name) == 3
    with pytest.raises(WriteRefused, match="read-only"):
        session.write("param_table[0]->flags", "0")  # a const param_def_t
    with pytest.raises(IntrospectError, match="no type"):
        session.read("*param_table[0]->ptr")  # void *


def test_cli_reads_a_member_behind_a_pointer_on_sim(capsys) -> None:
    args = _cli("read", "sim://", "fw_platform_in_use", "*sim_tx.buf")
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "fw_platform_in_use = 0x" in out and "*sim_tx.buf = " in out


def test_cli_writes_through_pointers(build_dir: Path, capsys) -> None:
    from workbench.cli import cmd_write

    build = get_build("cortex-m3-dwarf5", build_dir)
    parser = argparse.ArgumentParser()
    cmd_write.register(parser.add_subparsers())
    url = f"elf://{build.elf}"
    args = parser.parse_args(["write", url, "g_robot_ptr->version=9", "g_flags_ptr->delta=-3"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "g_robot_ptr->version = 9" in out and "g_flags_ptr->delta = -3" in out
    args = parser.parse_args(["write", url, "g_robot_ptr->version=70000"])
    with pytest.raises(UserError, match="out of range"):
        args.func(args)
    args = parser.parse_args(["write", url, "g_const_ptr[1]=2"])
    with pytest.raises(UserError, match="read-only"):
        args.func(args)
