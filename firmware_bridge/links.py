"""The pyserial port under a port-based scheme: ``sim://``, ``socket://HOST:PORT``, a device.

All of them come back as pyserial ports (``serial.serial_for_url``), so the request engine
sees one interface. Whatever goes wrong while opening (refused connection, missing device,
simulated robot busy) is turned into one ``LinkError`` that names the URL. Targets are opened
through the URL registry (``firmware_bridge.schemes.open_target``), which uses this; a caller
needs the bare port only to run something other than the request engine over it. A serial
device is opened exclusively (pyserial's ``exclusive``), so a second program cannot open it.
"""

from __future__ import annotations

import contextlib

import serial

import firmware_bridge  # noqa: F401  (registers the sim:// handler with pyserial)

from .errors import LinkError

DEFAULT_BAUDRATE = 1_000_000


def open_link(
    url: str, *, baudrate: int = DEFAULT_BAUDRATE, timeout: float | None = 0.05
) -> serial.SerialBase:
    """Open ``url`` and return the pyserial port; raise ``LinkError`` if it cannot be opened.

    ``timeout`` is the port's read timeout (pyserial semantics); the target's reader thread
    keeps it short so that it notices a close promptly.
    """
    if not url or not url.strip():
        raise LinkError("empty link URL (try sim://, socket://HOST:PORT or a serial device)")
    url = url.strip()
    # A device is locked for us alone: two programs reading one port would each get some of
    # its bytes, and both would see a corrupt stream. URL schemes have no such lock.
    extra = {} if "://" in url else {"exclusive": True}
    try:
        return serial.serial_for_url(url, baudrate=baudrate, timeout=timeout, **extra)
    except ValueError as exc:
        # pyserial reports an unknown scheme (and bad settings) as ValueError.
        raise LinkError(f"cannot open {url}: {exc}") from exc
    except (serial.SerialException, OSError) as exc:
        if "exclusively lock" in str(exc):
            raise LinkError(f"cannot open {url}: busy: another program has the port open "
                            "(it is opened exclusively)") from exc
        raise LinkError(f"cannot open {url}: {_short(exc)}") from exc


def _short(exc: BaseException) -> str:
    text = str(exc).strip()
    return text or type(exc).__name__


def close_link(port: serial.SerialBase) -> None:
    """Close a port, never raising; also closes a ``socket://`` port's socket when the peer
    is already gone (pyserial 3.5 skips the close when ``shutdown`` fails on a dead socket,
    leaking the file descriptor)."""
    sock = getattr(port, "_socket", None)
    with contextlib.suppress(Exception):
        port.close()
    if sock is not None:
        with contextlib.suppress(OSError):
            sock.close()
