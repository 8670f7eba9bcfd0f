"""Fixtures of the window tests: the POSIX firmware on a port of the test's choosing.

(``window`` and ``sim_url`` are the suite's, in ``tests/conftest.py``.) ``posix_on_port``
starts ``humanoid_posix`` listening on a given TCP port, so a test can kill it and start it
again on the same port.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from gui_helpers import PosixProcess, free_port

from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP


@pytest.fixture
def posix_on_port(tmp_path: Path, native_file) -> Iterator[Callable[[], PosixProcess]]:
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
    return str(native_file(POSIX_EXECUTABLE)), str(native_file(POSIX_MAP))
