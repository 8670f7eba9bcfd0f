"""The in-process simulated robot: the firmware's host build loaded as a shared library.

``library`` wraps the library's small C API with ctypes; ``robot`` couples it to the MuJoCo
body (``firmware_bridge.simbody``) in lockstep, bus bytes and ADC samples crossing between
them; ``runner`` paces either in real time (or as fast as possible) on a background thread
and moves the UART bytes in and out. The ``sim://`` URL handler puts these behind a pyserial
port. For scripted runs, ``headless`` gives each run a fresh robot and ``direct`` sends
protocol requests at exact simulated times; the scenarios that use them live above the bridge,
in ``workbench.sim``.
"""
