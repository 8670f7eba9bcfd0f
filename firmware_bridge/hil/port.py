"""``hil://`` as a pyserial port: the lockstep board's PC UART, with its body as ``robot``.

Opening the port starts the whole run: the Cortex-M image (``elf=PATH``, else the humanoid's,
built incrementally), QEMU in lockstep with a fresh MuJoCo body (:class:`~.robot.HilRobot`),
the thread that keeps them going and serves the board's PC UART on a local TCP port
(:class:`~.serve.PcServer`), and the connection to that port, whose bytes this port carries
(it is pyserial's ``socket://`` port underneath). Like the ``sim://`` port it then offers the
body as ``robot`` (push, reset_standing, lay, ground_truth, geom_poses) and the image's
``elf_path`` and ``map_path``; closing it stops the board. URL options: ``elf=PATH``,
``seed=N`` (the body's sensor noise), ``shift=N`` (QEMU ``-icount shift``). ``socket_url``
is the served port's own ``socket://`` URL, which a second program could open while this one
is not connected.
"""

from __future__ import annotations

import contextlib
import urllib.parse
from pathlib import Path

from serial.serialutil import SerialException
from serial.urlhandler import protocol_socket

from ..errors import LinkError
from ..qemu import QemuError, build_image
from .board import DEFAULT_SHIFT
from .robot import HilError, HilRobot
from .serve import PcServer

USAGE = 'expected "hil://[?elf=PATH][&seed=N][&shift=N]"'


def parse_url(url: str) -> tuple[Path | None, int, int]:
    """(elf, seed, shift) of a ``hil://`` URL; ``ValueError`` naming the problem."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme.lower() != "hil":
        raise ValueError(f"{USAGE}: not starting with hil:// ({url!r})")
    if parts.netloc or parts.path not in ("", "/"):
        raise ValueError(f"{USAGE}: unexpected {parts.netloc}{parts.path!r}")
    elf: Path | None = None
    seed, shift = 0, DEFAULT_SHIFT
    for option, values in urllib.parse.parse_qs(parts.query, True).items():
        value = values[-1]
        if option == "elf":
            elf = Path(value).expanduser() if value else None
        elif option in ("seed", "shift"):
            try:
                number = int(value)
            except ValueError:
                raise ValueError(f"{USAGE}: {option}={value!r} is not a number") from None
            if number < 0 or (option == "shift" and number > 10):
                raise ValueError(f"{USAGE}: {option}={value!r} is out of range")
            if option == "seed":
                seed = number
            else:
                shift = number
        else:
            raise ValueError(f"{USAGE}: unknown option {option!r}")
    return elf, seed, shift


def hil_url(elf: Path | None = None, seed: int = 0, shift: int = DEFAULT_SHIFT) -> str:
    """The ``hil://`` URL of these settings, with only what differs from the defaults."""
    query = {}
    if elf is not None:
        query["elf"] = str(elf)
    if seed:
        query["seed"] = str(seed)
    if shift != DEFAULT_SHIFT:
        query["shift"] = str(shift)
    return "hil://" + (f"?{urllib.parse.urlencode(query, safe='/')}" if query else "")


class Serial(protocol_socket.Serial):
    """The board's PC UART; see the module docstring."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        self.robot: HilRobot | None = None
        self.server: PcServer | None = None
        self.elf_path: Path | None = None
        self.map_path: Path | None = None
        super().__init__(*args, **kwargs)

    @property
    def socket_url(self) -> str | None:
        return self.server.url if self.server is not None else None

    def open(self) -> None:
        if self.is_open:
            raise SerialException("port is already open")
        if self._port is None:
            raise SerialException("port must be configured before it can be used")
        try:
            elf, seed, shift = parse_url(str(self._port))
            image_elf = elf if elf is not None else build_image().elf
            if not image_elf.is_file():
                raise SerialException(f"no ELF at {image_elf}")
            robot = HilRobot(image_elf, seed=seed, shift=shift)
        except (ValueError, QemuError, HilError, LinkError, OSError) as exc:
            raise SerialException(str(exc)) from exc
        server = PcServer(robot).start()
        self.robot, self.server = robot, server
        self.elf_path = image_elf.absolute()
        map_path = image_elf.with_suffix(".map")
        self.map_path = map_path.absolute() if map_path.is_file() else None
        try:
            super().open()
        except BaseException:
            self._stop_board()
            raise

    def from_url(self, url: str) -> tuple[str, int]:
        """Where the socket port underneath connects: the served PC UART."""
        if self.server is None:
            raise SerialException("the board is not running")
        return self.server.host, int(self.server.server.getsockname()[1])

    def read(self, size: int = 1) -> bytes:
        server = self.server
        if server is not None and server.failure is not None:
            # A dead lockstep thread sends nothing more: say why instead of timing out.
            raise SerialException(f"the lockstep run stopped: {server.failure}")
        return bytes(super().read(size))

    def close(self) -> None:
        try:
            super().close()
        finally:
            self._stop_board()

    def _stop_board(self) -> None:
        server, robot = self.server, self.robot
        self.server = self.robot = None
        if server is not None:
            with contextlib.suppress(Exception):
                server.close()
        if robot is not None:
            robot.close()
