"""Helpers of the window tests: waiting for the link, a request on it, a free port, a
restartable firmware, and the fixtures that start it (also used by tests/model)."""

from __future__ import annotations

import socket
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP
from workbench.model.link_worker import LinkState

START_DEADLINE_S = 10.0
CONNECT_TIMEOUT_MS = 15_000


def wait_connected(qtbot, win, timeout: int = CONNECT_TIMEOUT_MS) -> None:
    qtbot.waitUntil(lambda: win.bridge.state is LinkState.CONNECTED
                    and win.bridge.info is not None, timeout=timeout)
    # The command bar builds its groups one per event-loop turn: what it offers, once built.
    qtbot.waitUntil(lambda: not win.commands.building(), timeout=timeout)


def ask(qtbot, win, method: Callable[..., None], *args: Any, timeout: int = 5000) -> Any:
    """Call one of the window's ``Connection`` methods (``win.connection.get_param`` ...) with
    ``args`` and wait for its result, delivered in the GUI thread as the panels get theirs."""
    box: dict[str, Any] = {}
    method(*args, lambda result, error: box.update(result=result, error=error))
    qtbot.waitUntil(lambda: "result" in box, timeout=timeout)
    assert box["error"] is None, box["error"]
    return box["result"]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class PosixProcess:
    def __init__(self, executable: Path, port: int, storage: Path, log_dir: Path) -> None:
        self.executable = executable
        self.port = port
        self.storage = storage
        self.log_dir = log_dir
        self.process: subprocess.Popen[bytes] | None = None
        self.starts = 0

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.port}"

    def start(self) -> None:
        self.starts += 1
        out_path = self.log_dir / f"stdout-{self.starts}"
        with open(out_path, "wb") as out, open(self.log_dir / f"stderr-{self.starts}", "wb") as err:
            self.process = subprocess.Popen(
                [str(self.executable), "--listen", f"127.0.0.1:{self.port}",
                 "--storage", str(self.storage)], stdout=out, stderr=err)
        deadline = time.monotonic() + START_DEADLINE_S
        while "listening" not in out_path.read_text(errors="replace"):
            if self.process.poll() is not None or time.monotonic() > deadline:
                err_text = (self.log_dir / f"stderr-{self.starts}").read_text(errors="replace")
                pytest.fail(f"humanoid_posix did not start on port {self.port}: {err_text}")
            time.sleep(0.01)

    def kill(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait(timeout=5)


@pytest.fixture
def posix_on_port(tmp_path: Path, native_file) -> Iterator[Callable[[], PosixProcess]]:
    """Factory of ``humanoid_posix`` processes, each on a port of its own that a restart
    keeps (so a test can kill one and start it again); all are killed after the test."""
    started: list[PosixProcess] = []

    def make() -> PosixProcess:
        proc = PosixProcess(native_file(POSIX_EXECUTABLE), free_port(),
                            tmp_path / "posix-params.bin", tmp_path)
        started.append(proc)
        proc.start()
        return proc

    yield make
    for proc in started:
        proc.kill()


@pytest.fixture
def posix_files(native_file) -> tuple[str, str]:
    """The POSIX firmware's ELF and map file."""
    return str(native_file(POSIX_EXECUTABLE)), str(native_file(POSIX_MAP))
