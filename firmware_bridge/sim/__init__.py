"""The in-process simulated robot: the firmware's host build loaded as a shared library.

``library`` wraps the library's small C API with ctypes; ``runner`` paces it in real time (or
as fast as possible) on a background thread and moves the UART bytes in and out. The
``sim://`` URL handler puts the two behind a pyserial port, and a headless driver (physics,
batch runs) can use them directly.
"""
