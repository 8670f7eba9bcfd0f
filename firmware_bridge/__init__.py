"""Qt-free bridge between the workbench and a firmware: frames, links by URL, targets, simulation.

Targets are opened by URL through one registry, ``firmware_bridge.schemes.open_target``, and
offer the typed interface of ``firmware_bridge.api``. Importing the package also registers
the ``sim://`` URL scheme with pyserial, so that ``serial.serial_for_url("sim://")`` returns
the in-process simulated robot as if it were a serial port.
"""

from __future__ import annotations

import serial

_HANDLER_PACKAGE = "firmware_bridge.urlhandlers"
if _HANDLER_PACKAGE not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append(_HANDLER_PACKAGE)
