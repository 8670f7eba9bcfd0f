"""Fixtures of the connection tests: a ``Connection`` stopped after the test, with its events
recorded, and the POSIX firmware on a port that survives a restart (for the reconnect).

No Qt here: these tests run the headless connection exactly as a script would.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "gui"))

from connection_support import Recorder
from gui_helpers import PosixProcess, free_port

from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP
from workbench.model.connection import Connection


@pytest.fixture
def connection() -> Iterator[tuple[Connection, Recorder]]:
    link = Connection(retry_interval=0.3)
    events = Recorder()
    link.subscribe(events)
    yield link, events
    link.stop()


@pytest.fixture
def posix_process(tmp_path: Path, native_file) -> Iterator[Callable[[], PosixProcess]]:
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
def posix_images(native_file) -> tuple[str, str]:
    return str(native_file(POSIX_EXECUTABLE)), str(native_file(POSIX_MAP))
