"""A fresh simulated robot for one headless run: the library claimed, started, a body attached.

``headless_robot(library_path, seed)`` is what scenarios, tuning experiments and tests share:
it claims the process's simulated-firmware library (one holder at a time), starts the
firmware from its defaults, couples a MuJoCo body seeded with ``seed`` and yields the body and
a ``DirectLink`` for protocol requests at exact simulated times (``robot.library.path`` is
the ELF it runs); on leaving, the body is
detached and the library released, also when the run fails.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .direct import DirectLink
from .library import SimLibrary
from .robot import SimRobot


@contextmanager
def headless_robot(library_path: Path | None = None,
                   seed: int = 0) -> Iterator[tuple[SimRobot, DirectLink]]:
    with SimLibrary.claim(library_path) as library:
        library.init(None)
        robot = SimRobot(library, seed=seed)
        try:
            yield robot, DirectLink(library)
        finally:
            robot.close()
