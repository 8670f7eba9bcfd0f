"""The cases run in a real X server (``x_cases.py``), started by ``test_real_x_server.py``.

That test runs pytest on ``x_cases.py`` in a child process with ``WORKBENCH_X_DISPLAY`` set
to the display of the Xvfb it started; the suite's conftest has set the offscreen platform
by then, so the platform is switched back to xcb here, before the first ``QApplication``.
Without the variable (the ordinary suite walking past this directory) nothing changes.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

_DISPLAY = os.environ.get("WORKBENCH_X_DISPLAY")
if _DISPLAY:
    os.environ["DISPLAY"] = _DISPLAY
    os.environ["QT_QPA_PLATFORM"] = "xcb"
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/gui: the helpers
