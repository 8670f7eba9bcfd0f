"""Fixtures of the simulated-robot tests: the library path, and sim:// links with their body.

``sim_link`` opens ``sim://`` (body on, no parameter file) as a pyserial port and a Target on
it, so a test can talk the PC protocol to the firmware and reach the MuJoCo body through
``port.robot``; ``session`` reads and writes the firmware's globals by access path, from its ELF
(``address`` gives the run-time address of one).
Both are closed when the test ends, whatever happens.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from firmware_bridge.links import close_link, open_link
from firmware_bridge.native import SIM_LIBRARY
from firmware_bridge.target import Target
from workbench.acquire.session import Session
from workbench.introspect.program import Program


@dataclass
class SimLink:
    port: object  # firmware_bridge.urlhandlers.protocol_sim.Serial
    target: Target
    session: Session

    def address(self, path: str) -> int:
        """Where the object at ``path`` lives in the running firmware."""
        return self.session.runtime_address(self.session.resolve(path))


@pytest.fixture
def sim_library(native_file: Callable[[str], Path]) -> Path:
    return native_file(SIM_LIBRARY)


@pytest.fixture
def sim_link(sim_library: Path) -> Iterator[Callable[..., SimLink]]:
    opened: list[SimLink] = []

    def open_sim(**options: str) -> SimLink:
        query = "&".join(f"{k}={v}" for k, v in {"storage": "none", **options}.items())
        port = open_link(f"sim://?{query}", timeout=0.05)
        try:
            target = Target(port, url=f"sim://?{query}", timeout=2.0)
        except BaseException:
            close_link(port)
            raise
        link = SimLink(port, target, Session(Program.load(sim_library), target))
        opened.append(link)
        return link

    yield open_sim
    for link in opened:
        link.target.close()
