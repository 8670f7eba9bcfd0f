"""Fixtures of the window tests: the POSIX firmware on a port of the test's choosing.

(``window`` and ``sim_url`` are the suite's, in ``tests/conftest.py``.) ``posix_on_port``
starts ``humanoid_posix`` listening on a given TCP port, so a test can kill it and start it
again on the same port.
"""

from __future__ import annotations

from gui_helpers import posix_files, posix_on_port

__all__ = ["posix_files", "posix_on_port"]  # the fixtures live with the helpers they use
