"""Shared fixtures: where the firmware build is, and the POSIX firmware as a child process.

The firmware artefacts are found as ``firmware_bridge.native`` finds them: the build that
``pip install -e .`` made of the current sources (``scripts/test`` runs it every time), or the
directory ``FIRMWARE_BRIDGE_NATIVE`` names. A developer build lying around (``build/dev``) is
not picked up by itself: it goes stale the moment the C sources change. A test that needs a
missing artefact fails and says how to build it: a missing build is not a reason to pass.
``posix_firmware`` starts ``humanoid_posix`` on TCP or a pty, waits (with a deadline) for its
"listening" line, and stops every process it started when the test ends.

Every test runs offscreen with private Qt settings, last-session file and introspection cache
(a temporary directory), so no test needs a display or touches the user's files; ``window`` is
a real ``MainWindow`` (shut down after the test, which also closes its link) and ``sim_url``
gives the simulated robot a parameter file of the test's own.
"""

from __future__ import annotations

import gc
import os
import signal
import subprocess
import sys
import tempfile
import time
import urllib.parse
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from firmware_bridge.native import POSIX_EXECUTABLE, NativeBuildMissing, native_path

REPO = Path(__file__).resolve().parents[1]

_PRIVATE = Path(tempfile.mkdtemp(prefix="workbench-tests-"))
os.environ["QT_QPA_PLATFORM"] = "offscreen"
for _name in ("XDG_CONFIG_HOME", "XDG_STATE_HOME", "XDG_CACHE_HOME"):
    os.environ[_name] = str(_PRIVATE / _name.lower())

START_DEADLINE_S = 10.0


@pytest.fixture(scope="session")
def native_file() -> Callable[[str], Path]:
    """``native_file(name)``: the path of a firmware artefact, or a failed test saying why."""

    def find(name: str) -> Path:
        try:
            return native_path(name)
        except NativeBuildMissing as exc:
            pytest.fail(
                f"{exc}; build it with `.venv/bin/pip install -e .`, or point "
                "FIRMWARE_BRIDGE_NATIVE at a developer build's native/ directory"
            )

    return find


@dataclass
class PosixFirmware:
    """One running ``humanoid_posix``; ``url`` is what ``open_target`` takes."""

    process: subprocess.Popen[bytes]
    url: str
    storage: Path
    log_dir: Path

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=5)

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(timeout=5)


@pytest.fixture
def posix_firmware(
    tmp_path: Path, native_file: Callable[[str], Path]
) -> Iterator[Callable[..., PosixFirmware]]:
    """Factory: ``posix_firmware("tcp" | "pty", storage=PATH, listen=HOST:PORT)`` starts one
    firmware process (``listen``: a given port, e.g. to start it again where it was)."""
    started: list[PosixFirmware] = []

    def start(mode: str = "tcp", storage: Path | None = None,
              listen: str = "127.0.0.1:0") -> PosixFirmware:
        executable = native_file(POSIX_EXECUTABLE)
        storage = storage or tmp_path / "posix-params.bin"
        log_dir = tmp_path / f"posix-{len(started)}"
        log_dir.mkdir()
        where = ["--listen", listen] if mode == "tcp" else ["--pty"]
        out_path = log_dir / "stdout"
        with open(out_path, "wb") as out, open(log_dir / "stderr", "wb") as err:
            process = subprocess.Popen(
                [str(executable), *where, "--storage", str(storage)], stdout=out, stderr=err
            )
        firmware = PosixFirmware(process, "", storage, log_dir)
        started.append(firmware)
        deadline = time.monotonic() + START_DEADLINE_S
        while True:
            text = out_path.read_text(errors="replace")
            if "\n" in text:
                break
            if process.poll() is not None or time.monotonic() > deadline:
                stderr = (log_dir / "stderr").read_text(errors="replace")
                pytest.fail(f"humanoid_posix did not start (exit {process.poll()}): {stderr}")
            time.sleep(0.01)
        words = text.splitlines()[0].split()
        assert words[:2] in (["listening", "tcp"], ["listening", "pty"]), text
        firmware.url = f"socket://{words[2]}" if words[1] == "tcp" else words[2]
        return firmware

    yield start
    for firmware in started:
        firmware.stop()


@pytest.fixture(autouse=True)
def _garbage_collected_in_the_main_thread() -> Iterator[None]:
    """While Qt is loaded, collect cycles in the main thread only (see workbench/gui/gc_guard.py).

    Otherwise a worker thread of one test (a link worker, the simulated robot) may collect the
    widgets an earlier test left in reference cycles, run their Qt destructors and deadlock with
    the main thread.
    """
    if "PySide6.QtCore" not in sys.modules:
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.collect()


@pytest.fixture(autouse=True)
def _qt_waits_count_the_time_given(request: pytest.FixtureRequest) -> None:
    """A test's ``qtbot.waitUntil`` times out after its timeout of the time the window's
    threads were given (``load_support.wait_given``), not of wall time: on a 2-core machine
    shared with a CPU-bound job, waiting for a CPU is not the window being slow."""
    if "qtbot" not in request.fixturenames:
        return
    from load_support import wait_given

    qtbot = request.getfixturevalue("qtbot")
    qtbot.waitUntil = lambda callback, *, timeout=5000: wait_given(qtbot, callback,
                                                                   timeout=timeout)


@pytest.fixture
def sim_url(tmp_path: Path) -> str:
    return "sim://?" + urllib.parse.urlencode({"storage": str(tmp_path / "sim-params.bin")})


@pytest.fixture
def window(qtbot) -> Iterator[object]:
    from workbench.gui.main_window import MainWindow  # Qt only for the tests that ask

    win = MainWindow(retry_interval=0.3)
    qtbot.addWidget(win)
    win.show()
    yield win
    win.shutdown()
