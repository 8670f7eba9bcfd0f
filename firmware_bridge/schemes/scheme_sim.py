"""``sim://[?options]``: the bundled firmware and its simulated body, in this process.

The port is the pyserial ``sim://`` handler (``firmware_bridge.urlhandlers.protocol_sim``, which
documents the options: ``realtime``, ``speed``, ``storage``, ``body``, ``seed``). The target it
gives names the ELF and map of the running library (``elf_path``, ``map_path``) and offers the
simulated body as ``body`` (a ``SimRobot``; ``None`` with ``body=0``). One ``sim://`` can be open
per process.
"""

from __future__ import annotations

from ..links import open_link
from ..target import READER_POLL_S, Target
from . import OpenOptions
from .ports import open_port_target


def open(url: str, options: OpenOptions) -> Target:
    port = open_link(url, baudrate=options.baudrate, timeout=READER_POLL_S)
    # Taken from the raw port: a wrapper (wrap_port) need not forward them.
    return open_port_target(url, options, port=port, body=port.robot, elf_path=port.elf_path,
                            map_path=port.map_path)
