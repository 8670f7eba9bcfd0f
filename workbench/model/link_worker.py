"""The link thread under the ``Connection``: one target, run on its own thread, reconnecting.

``LinkWorker`` holds the target and the introspection ``Session`` and runs every request on
its worker thread, so no caller ever waits on the link: the ``Connection`` ``submit``s a job
(a function of the live ``LinkInfo`` and the target, built from ``target_calls``) and gets
the result or the error later through its ``LinkListener`` methods. Jobs with the same key
coalesce (a periodic refresh never piles up behind a slow target). The state machine is
disconnected → connecting → connected, and from connected, when the link dies (a job raises
``LinkError`` or the reader thread reports the port gone), to reconnecting, where it reopens
the same URL every ``retry_interval`` seconds until it succeeds or ``disconnect`` is called.
Connecting elsewhere while connected opens the new target first and keeps the old link when
that fails (the state stays connected, its message says why).
The ELF and map are loaded once per path and kept across reconnects; a missing ELF, an
unreadable map or a build-id mismatch becomes a warning, never an exception. Frames, firmware
messages and the worker's own events go into a ``LogBuffer``. A ``gdb://`` URL opens a
memory-only target through a GDB server (it needs the ELF): its ``LinkInfo`` has no HELLO,
and its capabilities say that parameters, logs, status and streams are not there. Behind
``sim://`` the info also carries the simulated body (``robot``).
"""

from __future__ import annotations

import enum
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from firmware_bridge.codec import Frame
from firmware_bridge.engine import LinkStats
from firmware_bridge.errors import LinkError, TargetError
from firmware_bridge.links import DEFAULT_BAUDRATE
from firmware_bridge.protocol import Capability, Hello, LogLevel, LogMessage, StatusRecord
from workbench.acquire.session import Session
from workbench.introspect.program import IntrospectError, Program

from . import target_calls as calls
from .frame_tap import describe_frame
from .log_buffer import KIND_EVENT, KIND_FIRMWARE, KIND_FRAME, LogBuffer

HEARTBEAT_S = 0.2  # how often the worker checks that the link is still alive
DEFAULT_RETRY_S = 1.0


class LinkState(enum.Enum):
    DISCONNECTED = "disconnected"
    CONNECTING = "connecting"
    CONNECTED = "connected"
    RECONNECTING = "reconnecting"


@dataclass(frozen=True)
class LinkSettings:
    """Where to connect and which image describes the firmware there."""

    url: str
    elf: str | None = None  # None: the ELF the target names itself (sim://)
    map_path: str | None = None
    baudrate: int = DEFAULT_BAUDRATE
    timeout: float = 1.0


@dataclass
class LinkInfo:
    """What a successful connection yields; handed to every job."""

    url: str
    hello: Hello | None  # None for a memory-only link (gdb://): no handshake
    program: Program | None
    session: Session | None
    elf_path: str | None
    map_path: str | None
    warnings: list[str] = field(default_factory=list)
    build_mismatch: bool = False
    capabilities: Capability = Capability.MEMORY
    robot: Any = None  # the simulated body (a SimRobot) behind sim://, else None

    @property
    def memory_only(self) -> bool:
        """A link that reads and writes memory only: no parameters, logs, status, streams."""
        return self.hello is None


class LinkListener(Protocol):
    """Receives the worker's events, on the worker's (or the link reader's) thread."""

    def link_state(self, state: LinkState, message: str) -> None: ...

    def link_connected(self, info: LinkInfo) -> None: ...

    def job_done(self, token: object, result: Any, error: BaseException | None) -> None: ...


JobFunction = Callable[[LinkInfo, Any], Any]  # (info, the live target) -> result


@dataclass
class _Job:
    key: str | None
    fn: JobFunction
    token: object


ProgramLoader = Callable[[str, str | None], Program]


def _load_program(elf: str, map_path: str | None) -> Program:
    return Program.load(elf, map_path=map_path)


class LinkWorker:
    """See the module docstring. All public methods return at once, from any thread."""

    def __init__(
        self,
        listener: LinkListener,
        log: LogBuffer | None = None,
        *,
        retry_interval: float = DEFAULT_RETRY_S,
        load_program: ProgramLoader = _load_program,
        log_frames: bool = True,
    ) -> None:
        self.listener = listener
        self.log = log if log is not None else LogBuffer()
        self.retry_interval = retry_interval
        self.log_frames = log_frames
        self._load_program = load_program
        self._cond = threading.Condition()
        self._commands: deque[tuple[str, Any]] = deque()
        self._stopping = False
        self._state = LinkState.DISCONNECTED
        self._settings: LinkSettings | None = None
        self._target: Any = None  # a Target, or a GdbRemoteTarget for gdb://
        self._info: LinkInfo | None = None
        self._programs: dict[tuple[str, str | None], Program] = {}
        self._next_retry = 0.0
        self._thread = threading.Thread(target=self._run, name="link-worker", daemon=True)
        self._thread.start()

    # ----- public interface -----
    @property
    def state(self) -> LinkState:
        return self._state

    @property
    def settings(self) -> LinkSettings | None:
        return self._settings

    @property
    def info(self) -> LinkInfo | None:
        return self._info

    def connect(self, settings: LinkSettings) -> None:
        self._post("connect", settings)

    def disconnect(self) -> None:
        self._post("disconnect", None)

    def submit(self, fn: JobFunction, token: object = None, key: str | None = None) -> None:
        """Run ``fn(info, target)`` on the worker; a pending job with the same key is replaced."""
        job = _Job(key, fn, token)
        with self._cond:
            if key is not None:
                for index, (kind, queued) in enumerate(self._commands):
                    if kind == "job" and queued.key == key:
                        self._commands[index] = ("job", job)
                        self._cond.notify()
                        return
            self._commands.append(("job", job))
            self._cond.notify()

    def stats(self) -> tuple[LinkStats | None, StatusRecord | None]:
        """The live link's counters and the firmware's last STATUS (or ``None``s)."""
        target = self._target
        if target is None:
            return None, None
        return calls.link_stats(target)

    def stop(self, timeout: float = 5.0) -> None:
        with self._cond:
            self._stopping = True
            self._cond.notify()
        self._thread.join(timeout)

    # ----- worker thread -----
    def _post(self, kind: str, value: Any) -> None:
        with self._cond:
            self._commands.append((kind, value))
            self._cond.notify()

    def _run(self) -> None:
        while True:
            with self._cond:
                if not self._commands and not self._stopping:
                    self._cond.wait(HEARTBEAT_S)
                if self._stopping:
                    break
                command = self._commands.popleft() if self._commands else None
            try:
                if command is not None:
                    self._handle(*command)
                self._heartbeat()
            except Exception as exc:  # a bug here must not kill the thread the window relies on
                self.log.append(KIND_EVENT, LogLevel.ERROR, f"internal error: {exc!r}")
        self._close_target()
        self._set_state(LinkState.DISCONNECTED, "stopped")

    def _handle(self, kind: str, value: Any) -> None:
        if kind == "connect":
            if self._keeps_old_link(value):
                return
            self._close_target()
            self._settings = value
            self._open(first=True)
        elif kind == "disconnect":
            self._settings = None
            self._close_target()
            self._set_state(LinkState.DISCONNECTED, "disconnected")
        elif kind == "job":
            self._run_job(value)

    def _keeps_old_link(self, settings: LinkSettings) -> bool:
        """Open ``settings``' target while the current link stays up; True when it failed and
        the current link was kept (a mistyped URL must not end a running session). The same
        URL again, or one simulation for another, replaces the old link first instead: both
        cannot be open at once."""
        old, old_settings = self._target, self._settings
        if old is None or old_settings is None or self._state is not LinkState.CONNECTED \
                or settings.url == old_settings.url \
                or (settings.url.startswith("sim:") and old_settings.url.startswith("sim:")):
            return False
        self.log.append(KIND_EVENT, LogLevel.INFO, f"opening {settings.url}; "
                                                   f"{old_settings.url} stays up meanwhile")
        try:
            target, robot = calls.open_target(settings, self._on_frame, self._on_message)
        except TargetError as exc:
            message = f"cannot connect to {settings.url}: {exc}; still on {old_settings.url}"
            self.log.append(KIND_EVENT, LogLevel.ERROR, message)
            self._set_state(LinkState.CONNECTED, message)
            return True
        self._close_target()
        self._settings = settings
        self._install(settings, target, robot)
        return True

    def _run_job(self, job: _Job) -> None:
        target, info = self._target, self._info
        if target is None or info is None or self._state is not LinkState.CONNECTED:
            error = LinkError(f"not connected ({self._state.value})")
            self.listener.job_done(job.token, None, error)
            return
        try:
            result = job.fn(info, target)
        except LinkError as exc:
            self.listener.job_done(job.token, None, exc)
            self._lost(str(exc))
            return
        except (TargetError, IntrospectError, ValueError, OSError) as exc:
            self.listener.job_done(job.token, None, exc)
            return
        except Exception as exc:  # reported like any failure: the caller shows it
            self.listener.job_done(job.token, None, exc)
            return
        self.listener.job_done(job.token, result, None)

    def _heartbeat(self) -> None:
        if self._state is LinkState.CONNECTED and self._target is not None:
            if not calls.is_alive(self._target):
                self._lost("the link went down")
        elif self._state is LinkState.RECONNECTING and time.monotonic() >= self._next_retry:
            self._open(first=False)

    def _lost(self, reason: str) -> None:
        self._close_target()
        self.log.append(KIND_EVENT, LogLevel.WARNING, f"link lost: {reason}; reconnecting")
        self._next_retry = time.monotonic() + self.retry_interval
        self._set_state(LinkState.RECONNECTING, reason)

    def _open(self, *, first: bool) -> None:
        settings = self._settings
        if settings is None:
            return
        self._set_state(
            LinkState.CONNECTING if first else LinkState.RECONNECTING, f"opening {settings.url}"
        )
        try:
            target, robot = calls.open_target(settings, self._on_frame, self._on_message)
        except TargetError as exc:
            if first:
                self.log.append(KIND_EVENT, LogLevel.ERROR, str(exc))
                self._settings = None
                self._set_state(LinkState.DISCONNECTED, str(exc))
            else:
                self._next_retry = time.monotonic() + self.retry_interval
                self._set_state(LinkState.RECONNECTING, f"{exc}; retrying")
            return
        self._install(settings, target, robot)

    def _install(self, settings: LinkSettings, target: Any, robot: Any) -> None:
        info = self._describe(settings, target)
        info.robot = robot
        if robot is not None:  # the body is there whether or not the firmware announces it
            info.capabilities |= Capability.SIMULATED_BODY
        self._target, self._info = target, info
        hello = info.hello
        if hello is None:
            self.log.append(KIND_EVENT, LogLevel.INFO,
                            f"connected to {settings.url}: memory access only (no parameters, "
                            "firmware log, status or streaming over this link)")
        else:
            self.log.append(
                KIND_EVENT,
                LogLevel.INFO,
                f"connected to {settings.url}: {hello.firmware_name} {hello.firmware_version}, "
                f"build {hello.build_id.hex() or 'unknown'}",
            )
        for warning in info.warnings:
            self.log.append(KIND_EVENT, LogLevel.WARNING, warning)
        self.listener.link_connected(info)
        self._set_state(LinkState.CONNECTED, settings.url)

    def _describe(self, settings: LinkSettings, target: Any) -> LinkInfo:
        warnings: list[str] = []
        own_elf, own_map = calls.image_paths(target)
        elf = settings.elf or own_elf
        map_path = settings.map_path or (own_map if not settings.elf else None)
        program = None
        if elf is None:
            warnings.append("no ELF given: variables cannot be browsed (File → Open ELF)")
        else:
            program = self._program(elf, map_path, warnings)
        session = None
        mismatch = False
        hello = calls.hello_of(target)
        if program is not None:
            running = hello.build_id if hello is not None else b""
            if running and program.build_id and running != program.build_id:
                mismatch = True
                warnings.append(
                    f"build-id mismatch: the target runs {running.hex()}, the ELF {elf} is "
                    f"{program.build_id.hex()}; values shown may be wrong"
                )
            try:
                session = calls.new_session(program, target)
            except IntrospectError as exc:
                warnings.append(f"cannot use {elf} with this target: {exc}")
        return LinkInfo(settings.url, hello, program, session, elf, map_path, warnings,
                        mismatch, calls.capabilities_of(target))

    def _program(self, elf: str, map_path: str | None, warnings: list[str]) -> Program | None:
        key = (elf, map_path)
        if key in self._programs:
            return self._programs[key]
        if map_path is not None and not Path(map_path).is_file():
            warnings.append(f"map file {map_path} not found; loading the ELF without it")
            map_path = None
        try:
            program = self._load_program(elf, map_path)
        except (IntrospectError, OSError) as exc:
            warnings.append(f"cannot load ELF: {exc}")
            return None
        warnings.extend(program.warnings)
        self._programs[key] = program
        return program

    def _close_target(self) -> None:
        target, self._target, self._info = self._target, None, None
        if target is not None:
            calls.close(target)

    def _set_state(self, state: LinkState, message: str) -> None:
        self._state = state
        self.listener.link_state(state, message)

    # ----- link reader thread -----
    def _on_message(self, item: LogMessage | StatusRecord) -> None:
        if isinstance(item, LogMessage):
            self.log.append(KIND_FIRMWARE, item.level, item.text, item.cycle)

    def _on_frame(self, direction: str, frame: Frame) -> None:
        if self.log_frames:
            self.log.append(KIND_FRAME, LogLevel.DEBUG, describe_frame(direction, frame))
