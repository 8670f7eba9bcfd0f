"""``socket://HOST:PORT``: a firmware over TCP (the POSIX build, QEMU's UART, a serial bridge).

The bytes are the same PC protocol frames as on a UART; pyserial's ``socket://`` handler
carries them.
"""

from __future__ import annotations

from ..target import Target
from . import OpenOptions
from .ports import open_port_target


def open(url: str, options: OpenOptions) -> Target:
    return open_port_target(url, options)
