"""``sim://`` for pyserial: the in-process simulated robot behind a serial-port interface.

URL options (query string): ``realtime=0`` runs as fast as possible instead of following
the wall clock; ``speed=F`` scales real time (``speed=2`` runs twice as fast);
``storage=PATH`` chooses the parameter file (``storage=none`` runs without one; the default
is a per-user state file, so tuned parameters survive a restart of the workbench);
``body=0`` runs the firmware alone, with silent servo buses and no IMU, instead of on the
simulated MuJoCo body (the default); ``seed=N`` fixes the body's random sensor noise. The port
also tells where the ELF and the linker map of the running firmware are (``elf_path``,
``map_path``) and offers the body as ``robot`` (a :class:`~firmware_bridge.sim.robot.SimRobot`:
push, reset_standing, lay, ground_truth; ``None`` without a body), which a target opened through
the registry (``firmware_bridge.schemes``) offers as ``target.body``. One ``sim://`` port can
be open per process.
"""

from __future__ import annotations

import os
import urllib.parse
from pathlib import Path

from serial.serialutil import PortNotOpenError, SerialBase, SerialException, to_bytes

from ..native import SIM_LIBRARY, SIM_MAP, NativeBuildMissing, native_path
from ..sim.library import SimLibrary, SimLibraryError
from ..sim.robot import SimRobot
from ..sim.runner import CYCLE_US, SimRunner, SimRunnerError

_USAGE = (
    'expected "sim://[?realtime=0|1][&speed=F][&storage=PATH|none][&body=0|1][&seed=N]"'
)


def default_storage_path() -> Path:
    """Per-user parameter file of the simulated robot (XDG state directory)."""
    state = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(state) / "firmware-workbench" / "sim-params.bin"


def _parse_bool(option: str, text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise ValueError(f"option {option}={text!r} is not a boolean")


class Serial(SerialBase):
    """The simulated robot's UART as a pyserial port."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        self._library: SimLibrary | None = None
        self._runner: SimRunner | None = None
        self.realtime = True
        self.speed = 1.0
        self.storage_path: Path | None = default_storage_path()
        self.body = True
        self.seed = 0
        self.robot: SimRobot | None = None
        self.elf_path: Path | None = None
        self.map_path: Path | None = None
        super().__init__(*args, **kwargs)

    def from_url(self, url: str) -> None:
        parts = urllib.parse.urlsplit(url)
        if parts.scheme != "sim":
            raise SerialException(f"{_USAGE}: not starting with sim:// ({url!r})")
        if parts.netloc or parts.path not in ("", "/"):
            raise SerialException(f"{_USAGE}: unexpected {parts.netloc}{parts.path!r}")
        try:
            for option, values in urllib.parse.parse_qs(parts.query, True).items():
                value = values[-1]
                if option == "realtime":
                    self.realtime = _parse_bool(option, value)
                elif option == "speed":
                    self.speed = float(value)
                    if not self.speed > 0:
                        raise ValueError(f"speed must be positive, got {value!r}")
                elif option == "body":
                    self.body = _parse_bool(option, value)
                elif option == "seed":
                    self.seed = int(value)
                    if self.seed < 0:
                        raise ValueError(f"seed must be non-negative, got {value!r}")
                elif option == "storage":
                    none = value.strip().lower() in ("", "none")
                    self.storage_path = None if none else Path(value).expanduser()
                else:
                    raise ValueError(f"unknown option {option!r}")
        except ValueError as exc:
            raise SerialException(f"{_USAGE}: {exc}") from exc

    def open(self) -> None:
        if self.is_open:
            raise SerialException("port is already open")
        if self._port is None:
            raise SerialException("port must be configured before it can be used")
        self.from_url(self.port)
        try:
            library_path = native_path(SIM_LIBRARY)
            library = SimLibrary.claim(library_path)
        except (NativeBuildMissing, SimLibraryError) as exc:
            raise SerialException(str(exc)) from exc
        try:
            if self.storage_path is not None:
                self.storage_path.parent.mkdir(parents=True, exist_ok=True)
            library.init(None if self.storage_path is None else str(self.storage_path))
            robot = SimRobot(library, seed=self.seed) if self.body else None
            # As fast as possible: whole control cycles per step, the least overhead per cycle.
            step_us = 1000 if self.realtime else CYCLE_US
            runner = SimRunner(library, realtime=self.realtime, speed=self.speed, body=robot,
                               step_us=step_us)
            runner.start()
        except (OSError, SimLibraryError, ValueError, RuntimeError) as exc:
            library.release()
            raise SerialException(f"cannot start the simulated robot: {exc}") from exc
        self._library = library
        self._runner = runner
        self.robot = robot
        self.elf_path = library_path.absolute()
        try:
            self.map_path = native_path(SIM_MAP).absolute()
        except NativeBuildMissing:
            self.map_path = None
        self.is_open = True

    def close(self) -> None:
        runner, library, robot = self._runner, self._library, self.robot
        self._runner = self._library = None
        self.robot = None
        self.is_open = False
        if runner is not None:
            runner.stop()
        if robot is not None:
            robot.close()
        if library is not None:
            library.release()

    def _reconfigure_port(self, *args: object) -> None:
        """Baud rate and framing mean nothing to an in-process UART."""

    def _live_runner(self) -> SimRunner:
        if not self.is_open or self._runner is None:
            raise PortNotOpenError()
        return self._runner

    @property
    def in_waiting(self) -> int:
        return self._live_runner().in_waiting

    @property
    def out_waiting(self) -> int:
        return self._live_runner().out_waiting

    def read(self, size: int = 1) -> bytes:
        runner = self._live_runner()
        try:
            return runner.read(size, self._timeout)
        except SimRunnerError as exc:
            raise SerialException(str(exc)) from exc

    def write(self, data: bytes) -> int:
        runner = self._live_runner()
        try:
            return runner.write(to_bytes(data))
        except SimRunnerError as exc:
            raise SerialException(str(exc)) from exc

    def flush(self) -> None:
        self._live_runner()

    def reset_input_buffer(self) -> None:
        self._live_runner().discard_input()

    def reset_output_buffer(self) -> None:
        self._live_runner().discard_output()

    def _update_break_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        return True

    @property
    def dsr(self) -> bool:
        return True

    @property
    def ri(self) -> bool:
        return False

    @property
    def cd(self) -> bool:
        return True
