"""Run the firmware on an emulated Cortex-M board under QEMU, and build that image.

``QemuBoard.start(elf)`` launches ``qemu-system-arm`` with the PC UART on a local TCP socket
(``-serial tcp:127.0.0.1:PORT,server=on,wait=on,nodelay=on``: the guest waits for its first
client, so no early output is lost) and ``-icount`` for deterministic timing, optionally with
the gdbstub on another port and the two servo UARTs on sockets of their own (see
``firmware_bridge.servo_bridge``). It returns once QEMU says it is waiting for the connection;
``url`` is then the ``socket://`` URL to open with ``firmware_bridge.schemes.open_target``, and
``gdb_url`` the ``gdb://`` URL of the stub. A board is a context manager and ``stop()`` ends
QEMU (terminate, then kill). ``build_image`` runs the CMake cross build of the humanoid
(toolchain file ``firmware/platform/cortex_m/arm-none-eabi.cmake``) and ``build_example`` that
of an example in ``firmware/examples/`` (the agent alone on the same board, no servo buses);
``build_named`` picks one of them by name (``BUNDLED_IMAGES``).
"""

from __future__ import annotations

import contextlib
import shutil
import socket
import subprocess
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from .errors import LinkError

QEMU_BINARY = "qemu-system-arm"
DEFAULT_BOARD = "mps2-an385"
# One emulated instruction per nanosecond of virtual time while the CPU runs; while it sleeps in
# WFI, virtual time follows the host clock, so the firmware's 10 ms cycle keeps real time and
# instruction counts per cycle stay exact.
DEFAULT_ICOUNT = "shift=0,align=off,sleep=on"
ELF_NAME = "humanoid_cortex_m.elf"
MAP_NAME = "humanoid_cortex_m.map"
READY_TEXT = "waiting for connection"
START_TIMEOUT_S = 20.0
PORT_ATTEMPTS = 5
SERVO_BUSES = 2  # UART1 and UART2 carry the two servo buses

T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parent.parent
FIRMWARE_DIR = REPO_ROOT / "firmware"
TOOLCHAIN_FILE = FIRMWARE_DIR / "platform" / "cortex_m" / "arm-none-eabi.cmake"
DEFAULT_BUILD_DIR = REPO_ROOT / "build" / "cortex_m"
EXAMPLES_DIR = FIRMWARE_DIR / "examples"
# The images the repository can build by name: the humanoid, and the examples of the agent.
HUMANOID_IMAGE = "humanoid"
BUNDLED_IMAGES = (HUMANOID_IMAGE, "minimal")

# The boards the firmware is built for; the image is linked for one of them only.
SUPPORTED_BOARDS = ("mps2-an385",)


class QemuError(LinkError):
    """QEMU is missing, would not start, or the cross build failed."""


@dataclass(frozen=True)
class CortexMImage:
    """A built Cortex-M firmware: the ELF and its GNU ld map file."""

    elf: Path
    map: Path


def build_image(build_dir: str | Path = DEFAULT_BUILD_DIR, *, jobs: int = 2) -> CortexMImage:
    """Configure (first time) and build the humanoid's Cortex-M image; return its ELF and map."""
    return _cmake_build(
        FIRMWARE_DIR, Path(build_dir), ELF_NAME, MAP_NAME, jobs,
        ["-DFW_PLATFORM=cortex_m", "-DCMAKE_BUILD_TYPE=RelWithDebInfo"],
    )


def build_example(
    name: str = "minimal", build_dir: str | Path | None = None, *, jobs: int = 2
) -> CortexMImage:
    """Configure (first time) and build ``firmware/examples/NAME`` (default build directory
    ``build/NAME``); its CMakeLists links ``NAME.elf`` and ``NAME.map``."""
    source = EXAMPLES_DIR / name
    if not (source / "CMakeLists.txt").is_file():
        raise QemuError(f"no example {name!r} in {EXAMPLES_DIR}")
    directory = Path(build_dir) if build_dir is not None else REPO_ROOT / "build" / name
    return _cmake_build(source, directory, f"{name}.elf", f"{name}.map", jobs, [])


def build_named(name: str, build_dir: str | Path | None = None, *, jobs: int = 2) -> CortexMImage:
    """Build one of ``BUNDLED_IMAGES`` by name."""
    if name not in BUNDLED_IMAGES:
        raise QemuError(f"unknown image {name!r}: one of {', '.join(BUNDLED_IMAGES)}")
    if name == HUMANOID_IMAGE:
        return build_image(build_dir if build_dir is not None else DEFAULT_BUILD_DIR, jobs=jobs)
    return build_example(name, build_dir, jobs=jobs)


def _cmake_build(
    source: Path, build_dir: Path, elf_name: str, map_name: str, jobs: int, options: list[str]
) -> CortexMImage:
    for tool in ("cmake", "arm-none-eabi-gcc"):
        if shutil.which(tool) is None:
            raise QemuError(
                f"{tool} not found: install cmake, gcc-arm-none-eabi and libnewlib-arm-none-eabi"
            )
    steps: list[list[str]] = []
    if not (build_dir / "CMakeCache.txt").is_file():
        steps.append([
            "cmake", "-S", str(source), "-B", str(build_dir),
            f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN_FILE}", *options,
        ])
    steps.append(["cmake", "--build", str(build_dir), f"-j{jobs}"])
    for command in steps:
        result = subprocess.run(command, capture_output=True, text=True, check=False)
        if result.returncode != 0:
            tail = "\n".join((result.stdout + result.stderr).strip().splitlines()[-20:])
            raise QemuError(f"Cortex-M build failed ({' '.join(command[:2])}):\n{tail}")
    image = CortexMImage(build_dir / elf_name, build_dir / map_name)
    if not image.elf.is_file():
        raise QemuError(f"the build finished but {image.elf} is missing")
    return image


def default_image() -> CortexMImage | None:
    """The image in the default build directory, if it has been built."""
    elf = DEFAULT_BUILD_DIR / ELF_NAME
    return CortexMImage(elf, DEFAULT_BUILD_DIR / MAP_NAME) if elf.is_file() else None


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that was free a moment ago (QEMU binds it; a lost race is retried)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


class QemuBoard:
    """One running ``qemu-system-arm``; see the module docstring."""

    def __init__(
        self,
        process: subprocess.Popen[str],
        *,
        elf: Path,
        board: str,
        host: str,
        port: int,
        gdb_port: int | None,
        command: Sequence[str],
        stderr_lines: list[str],
    ) -> None:
        self.process = process
        self.elf = elf
        self.board = board
        self.host = host
        self.port = port
        self.gdb_port = gdb_port
        self.command = list(command)
        self._stderr_lines = stderr_lines
        self._stderr_pump: threading.Thread | None = None
        map_candidate = elf.with_suffix(".map")
        self.map_path: Path | None = map_candidate if map_candidate.is_file() else None

    @property
    def url(self) -> str:
        return f"socket://{self.host}:{self.port}"

    @property
    def gdb_url(self) -> str | None:
        return None if self.gdb_port is None else f"gdb://{self.host}:{self.gdb_port}"

    @property
    def alive(self) -> bool:
        return self.process.poll() is None

    @property
    def stderr_text(self) -> str:
        return "".join(self._stderr_lines)

    @classmethod
    def start(
        cls,
        elf: str | Path,
        *,
        board: str = DEFAULT_BOARD,
        host: str = "127.0.0.1",
        port: int = 0,
        gdb: bool = False,
        gdb_port: int = 0,
        servo: str | Sequence[str | None] | None = None,
        icount: str | None = DEFAULT_ICOUNT,
        serial_wait: bool = True,
        extra_args: Sequence[str] = (),
        timeout: float = START_TIMEOUT_S,
    ) -> QemuBoard:
        """Start QEMU on ``elf``; ports 0 pick free ones.

        ``servo`` is the QEMU chardev of servo bus 0's UART (e.g. ``tcp:127.0.0.1:5001`` to reach
        a servo emulator), or a sequence of them for buses 0 and 1 (see
        ``firmware_bridge.servo_bridge``); a bus without one is unconnected (``null``). With
        ``serial_wait`` the guest starts only when a client connects to the PC UART; note that
        QEMU opens the gdbstub only after that, so a session that only uses ``gdb://`` passes
        False.
        """
        elf = Path(elf)
        if not elf.is_file():
            raise QemuError(f"firmware ELF {elf} not found")
        if board not in SUPPORTED_BOARDS:
            raise QemuError(
                f"board {board!r} is not supported; the image is linked for "
                f"{', '.join(SUPPORTED_BOARDS)}"
            )
        binary = shutil.which(QEMU_BINARY)
        if binary is None:
            raise QemuError(f"{QEMU_BINARY} not found: install the Debian package qemu-system-arm")
        last_error: QemuError | None = None
        # A port picked here may be taken before QEMU binds it; only then try another.
        attempts = PORT_ATTEMPTS if port == 0 or (gdb and gdb_port == 0) else 1
        for _ in range(attempts):
            serial_port = port or free_port(host)
            stub_port = (gdb_port or free_port(host)) if gdb else None
            command = [
                binary, "-M", board, "-kernel", str(elf),
                "-nodefaults", "-display", "none", "-monitor", "none",
                # nodelay: QEMU writes the UART's bytes one by one, and with Nagle's algorithm
                # against the client's delayed ACK every reply would wait about 40 ms.
                "-serial", f"tcp:{host}:{serial_port},server=on,"
                f"wait={'on' if serial_wait else 'off'},nodelay=on",
                *servo_serial_args(servo),
            ]
            if icount:
                command += ["-icount", icount]
            if stub_port is not None:
                command += ["-gdb", f"tcp:{host}:{stub_port}"]
            command += list(extra_args)
            try:
                return cls._launch(command, elf=elf, board=board, host=host, port=serial_port,
                                   gdb_port=stub_port, timeout=timeout, wait=serial_wait)
            except QemuError as exc:
                last_error = exc
                if "ddress already in use" not in str(exc):
                    raise
        assert last_error is not None
        raise last_error

    @classmethod
    def _launch(
        cls, command: list[str], *, elf: Path, board: str, host: str, port: int,
        gdb_port: int | None, timeout: float, wait: bool,
    ) -> QemuBoard:
        process = subprocess.Popen(
            command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True, start_new_session=True,
        )
        lines: list[str] = []
        ready = threading.Event()

        def pump() -> None:
            # Drains stderr for QEMU's whole life so that it never blocks on a full pipe.
            assert process.stderr is not None
            for line in process.stderr:
                lines.append(line)
                if READY_TEXT in line:
                    ready.set()
            ready.set()  # EOF: QEMU has exited; the caller looks at its return code

        pump_thread = threading.Thread(target=pump, name="qemu-stderr", daemon=True)
        pump_thread.start()
        board_obj = cls(process, elf=elf, board=board, host=host, port=port, gdb_port=gdb_port,
                        command=command, stderr_lines=lines)
        board_obj._stderr_pump = pump_thread
        if not wait:
            # No "waiting" message without wait=on: QEMU is up once its gdbstub accepts.
            probe_port = gdb_port if gdb_port is not None else None
            ready.clear()
            threading.Thread(
                target=_probe_until_up, args=(host, probe_port, process, ready, timeout),
                daemon=True,
            ).start()
        if not ready.wait(timeout) or process.poll() is not None:
            board_obj.stop()
            detail = "".join(lines).strip() or "no output"
            raise QemuError(f"QEMU did not start ({' '.join(command)}): {detail}")
        return board_obj

    def stop(self, timeout: float = 5.0) -> int | None:
        """End QEMU (SIGTERM, then SIGKILL); returns its exit code."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout)
        self._release_pipe()
        return self.process.returncode

    def _release_pipe(self) -> None:
        # The pump reaches EOF once QEMU is gone; then the pipe can be closed without a race.
        if self._stderr_pump is not None:
            self._stderr_pump.join(timeout=2.0)
        if self.process.stderr is not None and (
            self._stderr_pump is None or not self._stderr_pump.is_alive()
        ):
            self.process.stderr.close()

    def kill(self) -> None:
        """Kill QEMU at once, as a crash would (for testing the link's failure path)."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._release_pipe()

    def __enter__(self) -> QemuBoard:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            if self.process.poll() is None:
                self.process.kill()


def servo_serial_args(servo: str | Sequence[str | None] | None) -> list[str]:
    """The ``-serial`` arguments of the servo UARTs (UART1 = bus 0, UART2 = bus 1)."""
    chardevs: list[str | None] = [servo] if isinstance(servo, str) else list(servo or [])
    if len(chardevs) > SERVO_BUSES:
        raise QemuError(f"the board has {SERVO_BUSES} servo UARTs, not {len(chardevs)}")
    chardevs += [None] * (SERVO_BUSES - len(chardevs))
    args: list[str] = []
    for chardev in chardevs:
        args += ["-serial", chardev or "null"]
    return args


def _probe_until_up(
    host: str, port: int | None, process: subprocess.Popen[str], ready: threading.Event,
    timeout: float,
) -> None:
    """Set ``ready`` once ``port`` accepts a connection (at once if there is none to probe)."""
    deadline = time.monotonic() + timeout
    while port is not None and process.poll() is None and time.monotonic() < deadline:
        try:
            with socket.create_connection((host, port), timeout=0.5):
                break
        except OSError:
            time.sleep(0.05)
    ready.set()


def connect_when_up(
    url: str, open_func: Callable[..., T], timeout: float = 10.0, **kwargs: Any
) -> T:
    """Call ``open_func(url, **kwargs)`` until it stops raising ``LinkError`` or time is up.

    QEMU's server socket exists once it reported it is waiting, but a refused first attempt
    on a busy machine is not an error worth failing for.
    """
    deadline = time.monotonic() + timeout
    while True:
        try:
            return open_func(url, **kwargs)
        except LinkError:
            if time.monotonic() >= deadline:
                raise
            time.sleep(0.05)


def qemu_available() -> bool:
    return shutil.which(QEMU_BINARY) is not None
