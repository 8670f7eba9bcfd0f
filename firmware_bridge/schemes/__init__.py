"""The one URL registry: ``open_target(url)`` finds the module of the URL's scheme and opens it.

Like pyserial's URL handlers, a scheme ``NAME`` is served by a module ``scheme_NAME`` in one of
the packages listed in ``SCHEME_PACKAGES`` (searched in order, this package last), so another
package adds its own schemes with ``register_package("its.schemes")`` and may even replace one
of ours by registering first. A URL without ``://`` is a serial device (``/dev/ttyUSB0``,
``COM3``) and goes to ``scheme_serial``. Each scheme module offers
``open(url: str, options: OpenOptions) -> api.LinkTarget``. Here: ``sim://`` (the in-process
simulated robot), ``hil://`` (the Cortex-M build under QEMU driving that body),
``socket://HOST:PORT``, serial devices, ``gdb://HOST:PORT`` (memory through a GDB server) and
``elf://PATH`` (an ELF image offline). Whatever goes wrong (an empty or bad
URL, an unknown scheme, a port that will not open, a peer that does not answer) comes back as
one ``LinkError`` naming the URL.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from ..api import LinkTarget
from ..errors import LinkError
from ..links import DEFAULT_BAUDRATE
from ..messages import Notification

SCHEME_PACKAGES: list[str] = [__name__]
SERIAL_SCHEME = "serial"  # what a URL without a scheme (a device path) is opened with
_SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.-]*)://")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")

#: Applied to the pyserial port before the request engine sees it (e.g. to tap its frames).
PortWrapper = Callable[[Any], Any]


@dataclass(frozen=True)
class OpenOptions:
    """Everything ``open_target`` passes to a scheme; a scheme ignores what it has no use for."""

    timeout: float = 1.0  # seconds to wait for each reply
    retries: int = 2
    baudrate: int = DEFAULT_BAUDRATE
    elf: Path | None = None  # the ELF of the running firmware (gdb:// learns its layout from it)
    map_path: Path | None = None
    on_message: Callable[[Notification], None] | None = None
    wrap_port: PortWrapper | None = None


def register_package(package: str, *, first: bool = True) -> None:
    """Search ``package`` for ``scheme_NAME`` modules too (before ours unless ``first=False``)."""
    if package in SCHEME_PACKAGES:
        return
    if first:
        SCHEME_PACKAGES.insert(0, package)
    else:
        SCHEME_PACKAGES.append(package)


def unregister_package(package: str) -> None:
    if package != __name__ and package in SCHEME_PACKAGES:
        SCHEME_PACKAGES.remove(package)


def scheme_of(url: str) -> str:
    """The scheme that serves ``url``: its ``NAME://`` lower-cased, or serial for a device."""
    match = _SCHEME.match(url)
    return match.group(1).lower() if match else SERIAL_SCHEME


def find_scheme(name: str) -> ModuleType | None:
    """The module serving scheme ``name``, or ``None`` if no registered package has one."""
    if not _NAME.match(name):
        return None
    for package in list(SCHEME_PACKAGES):
        module_name = f"{package}.scheme_{name}"
        try:
            return importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name not in (module_name, package):
                raise  # the scheme module exists but needs something missing: say so
    return None


def known_schemes() -> list[str]:
    """Names of the schemes the registered packages serve (for messages and help)."""
    import pkgutil

    names: list[str] = []
    for package in SCHEME_PACKAGES:
        try:
            paths = importlib.import_module(package).__path__
        except (ModuleNotFoundError, AttributeError):
            continue
        for info in pkgutil.iter_modules(paths):
            if info.name.startswith("scheme_") and info.name[7:] not in names:
                names.append(info.name[7:])
    return names


def open_target(
    url: str,
    *,
    timeout: float = 1.0,
    retries: int = 2,
    baudrate: int = DEFAULT_BAUDRATE,
    elf: str | Path | None = None,
    map_path: str | Path | None = None,
    on_message: Callable[[Notification], None] | None = None,
    wrap_port: PortWrapper | None = None,
) -> LinkTarget:
    """Open ``url`` and return its target (a context manager); ``LinkError`` if it cannot.

    ``on_message`` receives every LOG and STATUS message from the first byte on (on the
    reader thread), including those sent before the handshake completes; ``wrap_port`` is
    applied to the pyserial port of a port-based scheme before the request engine sees it.
    """
    url = (url or "").strip()
    if not url:
        raise LinkError("empty link URL (try sim://, socket://HOST:PORT, a serial device, "
                        "gdb://HOST:PORT or elf://PATH)")
    name = scheme_of(url)
    module = find_scheme(name)
    if module is None:
        known = ", ".join(f"{n}://" for n in known_schemes() if n != SERIAL_SCHEME)
        raise LinkError(f"cannot open {url}: unknown scheme {name}:// "
                        f"(known: {known} or a serial device)")
    options = OpenOptions(
        timeout=timeout, retries=retries, baudrate=baudrate,
        elf=Path(elf) if elf is not None else None,
        map_path=Path(map_path) if map_path is not None else None,
        on_message=on_message, wrap_port=wrap_port,
    )
    try:
        target = module.open(url, options)
    except LinkError as exc:
        if url in str(exc):
            raise
        raise LinkError(f"cannot open {url}: {exc}") from exc
    except (OSError, ValueError) as exc:
        raise LinkError(f"cannot open {url}: {exc}") from exc
    return target
