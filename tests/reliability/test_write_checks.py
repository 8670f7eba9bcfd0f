"""The checks of a write (issue 17, item 7): non-finite floats, enums, inexact values, parameters.

On the bundled POSIX firmware's ELF as an offline target (``elf://``: the same types and
parameter tables as the running build), through ``Session.write`` as the window uses it and
through ``workbench write``, whose refusals are one line each and a non-zero exit; and once
against the running POSIX firmware, whose memory must be left as it was by a refusal.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from firmware_bridge.native import POSIX_EXECUTABLE, SIM_LIBRARY
from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session, WriteRefused
from workbench.cli import main
from workbench.introspect.program import Program

pytestmark = pytest.mark.timeout(60)

FLOAT_PARAM_VAR = "walk_hip_height_mm"  # backs walk.hip_height (walk.c's table)
PLAIN_FLOAT = "walk_state.cmd_vx"  # a float no parameter is backed by
ENUM = "proto_link.decoder.state"  # frame_state_t: FRAME_HUNT, FRAME_CONTENT, FRAME_DISCARD


@pytest.fixture
def posix_elf(native_file: Callable[[str], Path]) -> Path:
    return native_file(POSIX_EXECUTABLE)


@pytest.fixture
def session(posix_elf: Path) -> Iterator[Session]:
    with open_target(f"elf://{posix_elf}") as target:
        yield Session(Program.load(posix_elf), target)


@pytest.mark.parametrize("text", ["nan", "NaN", "inf", "-inf", "+Infinity", "1e400"])
def test_non_finite_floats_are_refused_unless_allowed(session: Session, text: str) -> None:
    before = session.read(PLAIN_FLOAT)
    with pytest.raises(WriteRefused, match="--allow-nonfinite"):
        session.write(PLAIN_FLOAT, text)
    assert session.read(PLAIN_FLOAT) == before
    back = session.write(PLAIN_FLOAT, text, allow_nonfinite=True)
    assert back != back or abs(back) == float("inf")  # NaN, or the infinity asked for


def test_an_overflowing_literal_says_out_of_range_not_nan(session: Session) -> None:
    with pytest.raises(WriteRefused, match="1e400 is out of range for float"):
        session.write(PLAIN_FLOAT, "1e400")


def test_enum_values_outside_the_enumeration_are_refused_unless_forced(session: Session) -> None:
    with pytest.raises(WriteRefused, match=r"99 is not a value of .*FRAME_HUNT"):
        session.write(ENUM, "99")
    assert session.read(ENUM) == 0
    assert session.write(ENUM, "99", force=True) == 99
    assert session.write(ENUM, "FRAME_DISCARD") == 2
    assert session.write(ENUM, "1") == 1  # a number that names an enumerator is fine


@pytest.mark.parametrize(
    ("text", "stored", "why"),
    [
        ("1e-50", "0.0", "underflows float"),
        ("1e-40", "9.99994610111476e-41", "below the normal range"),
        ("16777217", "16777216.0", "integer float cannot hold exactly"),
    ],
)
def test_values_a_float_cannot_hold_exactly_warn_with_the_stored_value(
    session: Session, text: str, stored: str, why: str
) -> None:
    back = session.write(PLAIN_FLOAT, text)
    assert repr(back) == stored
    assert len(session.last_warnings) == 1
    assert why in session.last_warnings[0] and f"stored as {stored}" in session.last_warnings[0]


@pytest.mark.parametrize("text", ["0.1", "16777216", "-2.5", "1e30", "3.4e38", "0"])
def test_values_a_float_holds_as_well_as_it_can_do_not_warn(session: Session, text: str) -> None:
    session.write(PLAIN_FLOAT, text)
    assert session.last_warnings == []


def test_a_write_into_a_parameter_variable_warns_and_names_it(session: Session) -> None:
    assert session.write(FLOAT_PARAM_VAR, "200") == 200.0
    assert len(session.last_warnings) == 1
    assert "registered parameter walk.hip_height" in session.last_warnings[0]
    session.write("walk_set_x.step_length", "10")  # a member of a struct the table points into
    assert "walk.x.step_length" in session.last_warnings[0]
    session.write("walk_set_x.step_width", "10")
    assert "walk.x.step_width" in session.last_warnings[0]
    assert "step_length" not in session.last_warnings[0]


def test_parameter_variables_are_found_in_a_shared_object_too(
    native_file: Callable[[str], Path],
) -> None:
    # The simulated robot's library: its tables' pointers are relocated at load time.
    library = native_file(SIM_LIBRARY)
    with open_target(f"elf://{library}") as target:
        session = Session(Program.load(library), target)
        found = {p.name for p in session.backing_parameters(session.resolve(FLOAT_PARAM_VAR))}
        assert found == {"walk.hip_height"}
        assert session.backing_parameters(session.resolve(PLAIN_FLOAT)) == []


def test_cli_refuses_each_problem_in_one_line_and_writes_nothing(
    posix_elf: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    url = f"elf://{posix_elf}"
    code = main(["write", url, f"{PLAIN_FLOAT}=1", f"{PLAIN_FLOAT}=nan", f"{ENUM}=99"])
    out, err = capsys.readouterr()
    assert code == 1
    assert out == ""  # nothing was written
    lines = err.splitlines()
    assert len(lines) == 2, err
    assert "nan is not a finite number" in lines[0] and "--allow-nonfinite" in lines[0]
    assert "99 is not a value of" in lines[1] and "--force" in lines[1]
    assert "Traceback" not in err


def test_cli_warns_in_one_line_and_writes(posix_elf: Path, capsys) -> None:
    url = f"elf://{posix_elf}"
    code = main(["write", url, "--allow-nonfinite", "--force", f"{FLOAT_PARAM_VAR}=1e-50",
                 f"{ENUM}=99", f"{PLAIN_FLOAT}=inf"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert f"{FLOAT_PARAM_VAR} = 0.0" in out and f"{ENUM} = 99 (no enumerator)" in out
    assert f"{PLAIN_FLOAT} = inf" in out
    lines = err.splitlines()
    assert len(lines) == 2, err
    assert "walk.hip_height" in lines[0]
    assert "underflows float: it is stored as 0.0" in lines[1]


def test_cli_refusal_leaves_the_running_firmware_unchanged(posix_firmware, posix_elf: Path,
                                                           capsys) -> None:
    firmware = posix_firmware("tcp")
    assert main(["read", firmware.url, "--elf", str(posix_elf), FLOAT_PARAM_VAR]) == 0
    before = capsys.readouterr().out
    code = main(["write", firmware.url, "--elf", str(posix_elf), f"{FLOAT_PARAM_VAR}=-inf"])
    _, err = capsys.readouterr()
    assert code == 1 and "not a finite number" in err and len(err.splitlines()) == 1
    assert main(["read", firmware.url, "--elf", str(posix_elf), FLOAT_PARAM_VAR]) == 0
    assert capsys.readouterr().out == before
