"""Reads and writes by name through ``elf://`` (every fixture build, both byte orders) and
``sim://`` (the bundled simulated robot, when it is built): typed decoding, bitfields written by
masked write without touching their neighbours, enums by name, deep paths, refused values."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest
from fixture_builds import get_build

from firmware_bridge.schemes import open_target
from workbench.acquire.session import BuildMismatch, Session, WriteRefused
from workbench.cli import cmd_read, cmd_write
from workbench.cli.common import UserError
from workbench.introspect.program import IntrospectError, Program

READ_BUILDS = ["x86_64-dwarf5-O0", "x86_64-dwarf3-O2", "cortex-m3-dwarf4", "sh-be-dwarf5"]


@pytest.fixture(params=READ_BUILDS)
def session(request: pytest.FixtureRequest, build_dir: Path) -> Any:
    build = get_build(request.param, build_dir)
    target = open_target(f"elf://{build.elf}", map_path=build.map)
    with target:
        yield Session(Program.load(target.elf_path, map_path=target.map_path), target)


def test_reads_every_kind_of_value(session: Session) -> None:
    assert session.read("g_i8") == -8
    assert session.read("g_u64") == 18000000000000000000
    assert session.read("g_i64") == -6400000000
    assert session.read("g_bool") is True
    assert session.read("g_double") == 2.25
    assert session.read("g_ldouble") == 3.5
    assert session.read("g_float") == 1.5
    assert session.format("g_mode", session.read("g_mode")) == "MODE_WALK"
    assert session.read("g_robot.legs[1].pid[0].kd") == 0.125
    assert session.read("g_robot.word") == 0xA1B2C3D4  # member of an anonymous union
    assert session.read("g_matrix[2][3]") == 12
    assert session.read("g_name") == "humanoid"
    assert session.read("g_packed.value") == 0x22334455
    assert session.read("g_flags.delta") == -7
    assert session.read("g_flags.wide") == 99999
    assert session.read("g_flags.big") == 0x123456789A
    tree = session.read("g_robot")
    assert tree["legs"][0]["pid"][1]["kp"] == 2.0 and tree["pos"] == {"x": -3, "y": 4}


def test_writes_are_typed_verified_and_leave_neighbours_alone(session: Session) -> None:
    assert session.write("g_flags.level", "2") == 2
    assert (session.read("g_flags.ready"), session.read("g_flags.delta")) == (1, -7)
    assert session.read("g_flags.wide") == 99999
    assert session.write("g_flags.delta", "-16") == -16
    assert session.read("g_flags.level") == 2
    assert session.write("g_robot.legs[1].pid[0].kd", "-1.5e3") == -1500.0
    assert session.read("g_robot.legs[1].pid[1].kd") == 0.0625
    assert session.write("g_mode", "MODE_FALLEN") == -1
    assert session.write("g_u16", "0xBEEF") == 0xBEEF
    assert session.write("g_i8", "0b1111111") == 127
    assert session.write("g_bool", "false") is False
    assert session.write("g_name", '"robot"') == b"robot" + bytes(11)
    assert session.read("g_name") == "robot"


@pytest.mark.parametrize(
    ("path", "text", "why"),
    [
        ("g_u8", "256", "out of range"),
        ("g_i8", "-129", "out of range"),
        ("g_flags.level", "8", "out of range"),
        ("g_flags.delta", "16", "out of range"),
        ("g_mode", "MODE_RUN", "not an integer"),
        ("g_bool", "maybe", "not a bool"),
        ("g_double", "fast", "not a number"),
        ("g_name", "a name far too long for it", "does not fit"),
        ("g_robot", "1", "write one of its leaves"),
    ],
)
def test_bad_values_are_refused_and_nothing_changes(session: Session, path, text, why) -> None:
    before = session.read(path)
    with pytest.raises(WriteRefused, match=why):
        session.write(path, text)
    assert session.read(path) == before


def test_read_only_variables_are_refused_before_sending(build_dir: Path) -> None:
    build = get_build("x86_64-dwarf5-O0", build_dir)  # at -O0 the const table keeps storage
    with open_target(f"elf://{build.elf}") as target:
        session = Session(Program.load(target.elf_path), target)
        assert session.read("g_const_table[3]") == 40
        with pytest.raises(WriteRefused, match="read-only"):
            session.write("g_const_table[3]", "1")


def test_unknown_names_and_bad_paths_are_clear_errors(session: Session) -> None:
    with pytest.raises(IntrospectError, match="no variable named 'nope'"):
        session.read("nope")
    with pytest.raises(IntrospectError, match="no member 'zz'"):
        session.read("g_robot.zz")
    with pytest.raises(IntrospectError, match="out of range"):
        session.read("g_matrix[3][0]")
    with pytest.raises(IntrospectError, match="no storage"):
        session.read("gc_victim")


def test_build_id_mismatch_is_refused_unless_forced(build_dir: Path) -> None:
    build = get_build("x86_64-dwarf5-O0", build_dir)
    with open_target(f"elf://{build.elf}") as target:
        program = Program.load(target.elf_path)
        target.hello = argparse.Namespace(build_id=b"\x01\x02", anchor_symbol="g_i32",
                                          anchor_address=program.symbols["g_i32"] + 0x1000)
        with pytest.raises(BuildMismatch, match="--force"):
            Session(program, target)
        forced = Session(program, target, force=True)
        assert forced.bias == 0x1000


def _cli(module: Any, *argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    module.register(parser.add_subparsers())
    return parser.parse_args(list(argv))


def test_cli_read_and_write_through_elf_url(build_dir: Path, capsys) -> None:
    build = get_build("sh-be-dwarf5", build_dir)
    url = f"elf://{build.elf}"
    args = _cli(cmd_read, "read", url, "g_flags.wide", "g_mode", "g_robot.legs[1].pid[0].kd")
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "g_flags.wide = 99999" in out and "g_mode = MODE_WALK" in out and "= 0.125" in out
    args = _cli(cmd_write, "write", url, "g_flags.wide=7", "g_u8=300")
    with pytest.raises(UserError, match="out of range"):
        args.func(args)
    assert "g_flags.wide" not in capsys.readouterr().out  # checked first: nothing was written
    args = _cli(cmd_write, "write", url, "g_mode=MODE_IDLE")
    assert args.func(args) == 0
    assert "g_mode = MODE_IDLE" in capsys.readouterr().out


@pytest.fixture
def sim_session() -> Any:
    from firmware_bridge.native import SIM_LIBRARY, NativeBuildMissing, native_path

    try:
        native_path(SIM_LIBRARY)
    except NativeBuildMissing as exc:
        pytest.fail(str(exc))  # the bundled robot is part of the product: missing is a failure
    target = open_target("sim://", timeout=2.0)
    with target:
        from workbench.introspect.program import Program

        program = Program.load(target.elf_path, map_path=target.map_path)
        yield Session(program, target)


def test_sim_reads_and_writes_by_name(sim_session: Session) -> None:
    session = sim_session
    assert session.bias != 0  # the library is loaded somewhere: addresses are relocated
    identity = session.read("fw_identity")
    assert isinstance(identity, dict) and identity
    assert session.write("fw_cycle_warn_fraction", "0.75") == 0.75
    original = session.read("fw_flags.torque_on")
    assert session.write("fw_flags.torque_on", str(1 - original)) == 1 - original
    assert session.write("fw_flags.torque_on", str(original)) == original
    with pytest.raises(WriteRefused, match="out of range"):
        session.write("fw_led_on", "256")
    with pytest.raises(WriteRefused, match="read-only"):
        session.write("fw_params[0].min.u", "1")
