"""Fixtures of the plot tests: offscreen Qt with private settings, a window, the sim URL.

Qt runs offscreen and the settings, the last-session file and the introspection cache go to
a temporary directory, as in the window tests, so nothing touches the user's files.
"""

from __future__ import annotations

import os
import tempfile
import urllib.parse
from collections.abc import Iterator
from pathlib import Path

import pytest

_PRIVATE = Path(tempfile.mkdtemp(prefix="workbench-plot-tests-"))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
for name in ("XDG_CONFIG_HOME", "XDG_STATE_HOME", "XDG_CACHE_HOME"):
    os.environ.setdefault(name, str(_PRIVATE / name.lower()))


@pytest.fixture
def sim_url(tmp_path: Path) -> str:
    return "sim://?" + urllib.parse.urlencode({"storage": str(tmp_path / "sim-params.bin")})


@pytest.fixture
def window(qtbot) -> Iterator[object]:
    from workbench.gui.main_window import MainWindow

    win = MainWindow(retry_interval=0.3)
    qtbot.addWidget(win)
    win.show()
    yield win
    win.shutdown()
