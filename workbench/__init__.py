"""Firmware Workbench: a debugger and tuning workbench for robot firmware.

The Qt-free layers are ``workbench.introspect`` (ELF/DWARF and map files to typed variables) and
the separate ``firmware_bridge`` package (links and targets); the command line lives in
``workbench.cli`` and the desktop application builds on both.
"""

__version__ = "0.1.0"
