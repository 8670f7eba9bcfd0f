"""The window on the lockstep board: ``hil://``, what ``workbench qemu --body`` opens.

One window attached to the board (the Cortex-M build driving the body over its PC UART) must
show the robot view drawing that body as the board's firmware runs its cycles, and carry the
command bar whose body controls act on it. ``workbench qemu --body`` must end in the same
``hil://`` window, and with ``--no-gui`` print a ``socket://`` URL the CLI can open.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from typing import Any

import pytest

from firmware_bridge.errors import LinkError
from firmware_bridge.hil import HilRobot
from firmware_bridge.hil.port import hil_url
from firmware_bridge.qemu import CortexMImage
from firmware_bridge.schemes import open_target
from workbench.cli import cmd_qemu
from workbench.model.link_worker import LinkSettings, LinkState

CONNECT_MS = 90_000  # QEMU's start, the first cycles and the handshake, in lockstep
BOARD_MS = 60_000  # the board runs at 0.02-0.05x real time here


def test_the_window_draws_the_body_the_board_drives(qtbot: Any, window: Any,
                                                    hil_image: CortexMImage) -> None:
    url = hil_url(hil_image.elf)
    window.connect_to(LinkSettings(url))
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.CONNECTED
                    and window.bridge.info is not None, timeout=CONNECT_MS)
    info = window.bridge.info
    robot = info.robot
    assert isinstance(robot, HilRobot)
    assert info.hello.firmware_name == "humanoid-core"
    assert info.elf_path == str(hil_image.elf.absolute())  # the board's image, not given
    assert window.target_label.text().strip().startswith(url)

    view = window.robot_view
    assert view.views.isVisible() and not view.note.isVisible()
    qtbot.waitUntil(lambda: view.truth is not None and view.front.frames_painted > 0,
                    timeout=BOARD_MS)
    body_s, cycles = view.truth.time_s, robot.cycles
    # The body's clock is the board's: it moves on only as the firmware runs its cycles.
    qtbot.waitUntil(lambda: view.truth.time_s >= body_s + 0.1, timeout=BOARD_MS)
    moved_s, ran = view.truth.time_s - body_s, robot.cycles - cycles
    # (Both ends are snapshots, up to a sampler period old; physics leads by a step.)
    assert 8 <= ran <= 13, (moved_s, ran)
    assert abs(moved_s - ran * 0.010) < 0.03, (moved_s, ran)
    assert not view.truth.fallen and "upright" in view.truth_label.text()

    # The command bar is there, its body controls acting on the board's body.
    bar = window.commands
    for label in ("Status now", "Stand", "Walk", "Push", "Reset standing", "Lay on back"):
        assert label in bar.buttons and bar.buttons[label].isEnabled(), label
    bar.buttons["Lay on back"].click()
    qtbot.waitUntil(lambda: view.truth.fallen and view.truth.pitch_deg < -60, timeout=BOARD_MS)
    qtbot.waitUntil(lambda: "FALLEN" in view.truth_label.text(), timeout=5000)
    bar.push_strength.setValue(5.0)
    bar.buttons["Push"].click()
    qtbot.waitUntil(lambda: robot.world.active_push is not None, timeout=BOARD_MS)
    # The firmware answers over the board's PC UART meanwhile.
    messages: list[str] = []
    bar.message.connect(messages.append)
    bar.buttons["Status now"].click()
    qtbot.waitUntil(lambda: any(m.startswith("status: cycle") for m in messages),
                    timeout=BOARD_MS)


def test_a_hil_target_waits_for_the_slow_board(hil_image: CortexMImage) -> None:
    """A reply due after a few ms of board time can take a second here: a 1 s timeout would
    give the link up, and the window's reconnect would start a new board and body."""
    with open_target(hil_url(hil_image.elf), timeout=1.0) as target:
        assert target.timeout >= 10.0
        assert isinstance(target.body, HilRobot) and target.body.cycles > 0
        assert target.elf_path == hil_image.elf.absolute()


def test_a_bad_hil_url_is_refused_naming_it() -> None:
    with pytest.raises(LinkError, match=r"hil://\?colour=red.*unknown option 'colour'"):
        open_target("hil://?colour=red")
    with pytest.raises(LinkError, match="seed='-1' is out of range"):
        open_target("hil://?seed=-1")


def test_qemu_body_opens_the_window_on_hil(hil_image: CortexMImage, monkeypatch: Any,
                                           capsys: pytest.CaptureFixture) -> None:
    """``workbench qemu --body`` hands the window the same ``hil://`` as ``workbench gui``."""
    opened: list[dict[str, Any]] = []
    monkeypatch.setattr(cmd_qemu, "_gui_runner",
                        lambda: lambda **options: opened.append(options) or 0)
    parser = argparse.ArgumentParser()
    cmd_qemu.add_arguments(parser)
    args = parser.parse_args(["--body", "--elf", str(hil_image.elf), "--seed", "3"])
    assert cmd_qemu.run(args) == 0
    url = f"hil://?elf={hil_image.elf.absolute()}&seed=3"
    assert [o["url"] for o in opened] == [url]
    assert capsys.readouterr().out.splitlines()[0] == url
    args = parser.parse_args(["--body"])
    assert cmd_qemu._body_url(args, hil_image) == "hil://"  # the default image: hil:// builds it


def test_qemu_body_without_the_window_prints_a_url_the_cli_opens(
        hil_image: CortexMImage) -> None:
    with subprocess.Popen(
            [sys.executable, "-m", "workbench.cli", "qemu", "--body", "--no-gui",
             "--elf", str(hil_image.elf)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env=dict(os.environ)) as process:
        try:
            assert process.stdout is not None
            url = process.stdout.readline().strip()
            assert url.startswith("socket://127.0.0.1:"), url
            with open_target(url, timeout=5.0) as target:
                assert target.hello.firmware_name == "humanoid-core"
                assert target.body is None  # a plain socket: the body stays with the board
        finally:
            process.send_signal(signal.SIGTERM)
            _, errors = process.communicate(timeout=30)
    # SIGTERM unwinds through the finally that stops the board: no traceback, QEMU gone.
    assert process.returncode == 128 + signal.SIGTERM, errors
    assert "Traceback" not in errors, errors
