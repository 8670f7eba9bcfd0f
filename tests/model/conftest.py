"""Fixtures of the connection tests: a ``Connection`` stopped after the test, with its events
recorded, and the POSIX firmware on a port that survives a restart (for the reconnect).

No Qt here: these tests run the headless connection exactly as a script would.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "gui"))

from connection_support import Recorder
from gui_helpers import posix_files, posix_on_port

from workbench.model.connection import Connection

__all__ = ["posix_files", "posix_on_port"]  # the window tests' fixtures, shared


@pytest.fixture
def connection() -> Iterator[tuple[Connection, Recorder]]:
    link = Connection(retry_interval=0.3)
    events = Recorder()
    link.subscribe(events)
    yield link, events
    link.stop()
