"""Fixtures for the Cortex-M tests: the cross-built image, QEMU boards, targets on them.

The image is built once per session with the project's CMake cross build (set CORTEX_M_ELF to
use a prebuilt ELF instead). The tests need qemu-system-arm and the arm-none-eabi toolchain;
when one is missing they fail with a message naming the package, they do not skip.
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from firmware_bridge.qemu import CortexMImage, QemuBoard, build_image, connect_when_up
from firmware_bridge.schemes import open_target
from firmware_bridge.target import Target
from workbench.acquire.session import Session
from workbench.introspect.program import Program


def _require(tool: str, package: str) -> None:
    if shutil.which(tool) is None:
        pytest.fail(f"{tool} is missing: install the Debian package {package}")


@pytest.fixture(scope="session")
def image() -> CortexMImage:
    prebuilt = os.environ.get("CORTEX_M_ELF")
    if prebuilt:
        elf = Path(prebuilt)
        return CortexMImage(elf, elf.with_suffix(".map"))
    _require("arm-none-eabi-gcc", "gcc-arm-none-eabi")
    return build_image()


@pytest.fixture(scope="session")
def program(image: CortexMImage) -> Program:
    return Program.load(image.elf, image.map if image.map.is_file() else None)


@pytest.fixture
def board(image: CortexMImage) -> Iterator[QemuBoard]:
    _require("qemu-system-arm", "qemu-system-arm")
    with QemuBoard.start(image.elf, gdb=True) as qemu:
        yield qemu


START_UP_DEADLINE_S = 20.0


def wait_for_start_up(live: Target, program: Program) -> None:
    """Wait (with a deadline) until the board has finished booting: its robot layer calibrates
    the gyros for its first cycles, with ``fw_flags.calibrating`` set meanwhile."""
    session = Session(program, live)
    deadline = time.monotonic() + START_UP_DEADLINE_S
    while session.read("fw_flags.calibrating"):
        if time.monotonic() > deadline:
            pytest.fail("the board's start-up gyro calibration did not end")
        time.sleep(0.05)


@pytest.fixture
def target(board: QemuBoard, program: Program) -> Iterator[Target]:
    with connect_when_up(board.url, open_target, timeout=2.0) as live:
        wait_for_start_up(live, program)
        yield live


@pytest.fixture
def messages(board: QemuBoard) -> Iterator[tuple[Target, list]]:
    """A target whose every LOG/STATUS message, from the first byte on, lands in a list."""
    received: list = []
    with connect_when_up(board.url, open_target, timeout=2.0, on_message=received.append) as live:
        yield live, received
