"""Fixtures of the bridge tests: one firmware link per transport (sim://, TCP, pty).

``link`` is parametrised over the three ways of reaching the firmware, each with its own
parameter file in the test's temporary directory, so a test written once runs against the
in-process simulated robot and the POSIX firmware over a real socket and a real pty.
``link.restart()`` restarts the firmware (for persistence tests) and returns the new URL.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
from bridge_support import sim_url

from firmware_bridge.native import POSIX_EXECUTABLE, SIM_LIBRARY


@dataclass
class Link:
    kind: str  # "sim", "tcp" or "pty"
    url: str
    elf: Path
    restart: Callable[[], str]
    firmware: object | None = None  # the PosixFirmware, for tcp and pty


@pytest.fixture(params=["sim", "tcp", "pty"])
def link(request, tmp_path: Path, native_file, posix_firmware) -> Link:
    if request.param == "sim":
        url = sim_url(tmp_path / "sim-params.bin")
        return Link("sim", url, native_file(SIM_LIBRARY), restart=lambda: url)

    storage = tmp_path / "posix-params.bin"
    current = posix_firmware(request.param, storage=storage)
    result = Link(request.param, current.url, native_file(POSIX_EXECUTABLE), restart=lambda: "")

    def restart() -> str:
        result.firmware.stop()
        result.firmware = posix_firmware(request.param, storage=storage)
        result.url = result.firmware.url
        return result.url

    result.restart = restart
    result.firmware = current
    return result
