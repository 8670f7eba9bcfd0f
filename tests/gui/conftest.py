"""Fixtures of the window tests: offscreen Qt, private settings, windows, the POSIX firmware.

Qt runs offscreen and the Qt settings, the last-session file and the introspection cache go
to a temporary directory, so the tests neither need a display nor touch the user's files.
``window`` is a real ``MainWindow`` (shut down after the test, which also closes its link);
``sim_url`` gives the simulated robot a parameter file of its own. ``posix_on_port`` starts
``humanoid_posix`` listening on a given TCP port, so a test can kill it and start it again on
the same port.
"""

from __future__ import annotations

import os
import tempfile
import urllib.parse
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

_PRIVATE = Path(tempfile.mkdtemp(prefix="workbench-gui-tests-"))
os.environ["QT_QPA_PLATFORM"] = "offscreen"
for name in ("XDG_CONFIG_HOME", "XDG_STATE_HOME", "XDG_CACHE_HOME"):
    os.environ[name] = str(_PRIVATE / name.lower())

from gui_helpers import PosixProcess, free_port  # noqa: E402

from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP  # noqa: E402
from workbench.gui.main_window import MainWindow  # noqa: E402


@pytest.fixture
def sim_url(tmp_path: Path) -> str:
    return "sim://?" + urllib.parse.urlencode({"storage": str(tmp_path / "sim-params.bin")})


@pytest.fixture
def window(qtbot) -> Iterator[MainWindow]:
    win = MainWindow(retry_interval=0.3)
    qtbot.addWidget(win)
    win.show()
    yield win
    win.shutdown()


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
