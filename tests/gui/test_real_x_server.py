"""The window in a real X server: ``xserver/x_cases.py`` run under Xvfb with real mouse and
key events (the window within the screen, drag and drop, an editor under the live refresh,
a drop-down), in a child pytest.

The suite runs on Qt's offscreen platform, which cannot be changed once the application
exists, so this test starts Xvfb (Debian's ``xvfb``; ``scripts/bootstrap.sh --with-tests``
installs it) on a free display and runs pytest on the cases in a child process with the xcb
platform there. Skipped, saying why, only where Xvfb is not installed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
SCREEN = "1366x768x24"
CASES_TIMEOUT_S = 300


@pytest.fixture
def xvfb(tmp_path: Path) -> Iterator[str]:
    """A running Xvfb; yields its display (``:N``)."""
    executable = shutil.which("Xvfb")
    if executable is None:
        pytest.skip("Xvfb is not installed (Debian package xvfb, installed by "
                    "scripts/bootstrap.sh --with-tests): no real X server to test in")
    read_end, write_end = os.pipe()
    log = tmp_path / "xvfb.log"
    with open(log, "wb") as err:
        server = subprocess.Popen(
            [executable, "-displayfd", str(write_end), "-screen", "0", SCREEN, "-nolisten",
             "tcp"], pass_fds=(write_end,), stdout=subprocess.DEVNULL, stderr=err)
    os.close(write_end)
    with os.fdopen(read_end) as announced:
        number = announced.readline().strip()  # Xvfb writes it once it accepts clients
    try:
        if not number:
            pytest.fail(f"Xvfb did not start: {log.read_text(errors='replace')}")
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


def test_the_window_works_with_real_input_in_an_x_server(xvfb: str, tmp_path: Path) -> None:
    env = dict(os.environ, WORKBENCH_X_DISPLAY=xvfb, DISPLAY=xvfb, QT_QPA_PLATFORM="xcb")
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "--junitxml", str(tmp_path / "x.xml"), str(HERE / "xserver" / "x_cases.py")],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=CASES_TIMEOUT_S)
    report = result.stdout[-6000:] + result.stderr[-2000:]
    assert result.returncode == 0, report
    assert "4 passed" in result.stdout, report
