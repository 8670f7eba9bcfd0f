"""What the port-based schemes (sim, socket, serial) share: a pyserial port under a ``Target``.

``open_port_target`` opens the port (``links.open_link``), lets ``OpenOptions.wrap_port`` wrap
it, and shakes hands through a ``Target`` over it, closing the port again if that fails. The
scheme says what else the port tells: the ELF, the map and the simulated body of ``sim://``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..links import close_link, open_link
from ..target import READER_POLL_S, Target
from . import OpenOptions


def open_port_target(
    url: str,
    options: OpenOptions,
    *,
    port: Any = None,
    body: Any = None,
    elf_path: Path | None = None,
    map_path: Path | None = None,
) -> Target:
    """A ``Target`` over ``port`` (opened from ``url`` unless given); see the module docstring."""
    if port is None:
        port = open_link(url, baudrate=options.baudrate, timeout=READER_POLL_S)
    try:
        wire = options.wrap_port(port) if options.wrap_port is not None else port
        return Target(wire, url=url, timeout=options.timeout, retries=options.retries,
                      on_message=options.on_message, body=body, elf_path=elf_path,
                      map_path=map_path)
    except BaseException:
        close_link(port)
        raise
