"""A serial device (``/dev/ttyUSB0``, ``COM3``): a firmware on a UART at ``baudrate``.

The registry sends every URL without a scheme here; pyserial opens the device.
"""

from __future__ import annotations

from ..target import Target
from . import OpenOptions
from .ports import open_port_target


def open(url: str, options: OpenOptions) -> Target:
    return open_port_target(url, options)
