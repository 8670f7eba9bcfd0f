"""Fixtures for the agent's tests: the minimal example, built and served by ``workbench qemu``.

The example is built once per session with its own CMake cross build (set MINIMAL_ELF to use a
prebuilt ELF instead), then one ``workbench qemu --elf minimal --no-gui`` per module serves it
(the image chosen by name, or the prebuilt ELF by path); the
tests attach to the URL it prints, as a user would. Like the Cortex-M tests they need
qemu-system-arm and the arm-none-eabi toolchain, and fail with the package to install when one
is missing rather than skip.
"""

from __future__ import annotations

import os
import queue
import shutil
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from firmware_bridge.qemu import CortexMImage, build_example

REPO = Path(__file__).resolve().parents[2]
START_TIMEOUT_S = 60.0


def _require(tool: str, package: str) -> None:
    if shutil.which(tool) is None:
        pytest.fail(f"{tool} is missing: install the Debian package {package}")


@pytest.fixture(scope="session")
def minimal_image() -> CortexMImage:
    prebuilt = os.environ.get("MINIMAL_ELF")
    if prebuilt:
        elf = Path(prebuilt)
        return CortexMImage(elf, elf.with_suffix(".map"))
    _require("arm-none-eabi-gcc", "gcc-arm-none-eabi")
    return build_example("minimal")


@dataclass
class Served:
    """A running ``workbench qemu --no-gui`` and what it printed."""

    url: str
    elf: Path
    map: Path
    lines: list[str]


def _pump(stream, out: queue.Queue) -> None:  # type: ignore[no-untyped-def]
    for line in stream:
        out.put(line.rstrip("\n"))
    out.put(None)


@pytest.fixture(scope="module")
def served(minimal_image: CortexMImage) -> Iterator[Served]:
    _require("qemu-system-arm", "qemu-system-arm")
    choice = os.environ.get("MINIMAL_ELF") or "minimal"  # built already: the name reuses it
    command = [sys.executable, "-m", "workbench.cli.cmd_qemu", "--elf", choice, "--no-gui"]
    proc = subprocess.Popen(command, cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=_pump, args=(proc.stdout, lines), daemon=True).start()
    printed: list[str] = []
    try:
        while len(printed) < 2:
            try:
                line = lines.get(timeout=START_TIMEOUT_S)
            except queue.Empty:
                pytest.fail(f"workbench qemu printed nothing within {START_TIMEOUT_S} s")
            if line is None:
                detail = proc.stderr.read() if proc.stderr else ""
                pytest.fail(f"workbench qemu ended early: {detail}")
            printed.append(line)
        yield Served(printed[0], minimal_image.elf, minimal_image.map, printed)
    finally:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
