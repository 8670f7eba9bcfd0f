"""Every call the workbench's connection makes into a ``Target``, in one place.

The link thread (``link_worker``) opens, describes, watches and closes targets through the
functions here, and the ``Connection`` builds its jobs from them; nothing else in the model
(and nothing in the GUI) touches a target's methods. When the bridge's target interface
changes, this module is the one to adapt. Each function takes the live target (and, where
it needs them, the ``LinkInfo`` of the connection: its session and simulated body) and
returns plain records; none keeps state. A memory-only target (``gdb://``) has no handshake,
no frame counters and no STATUS: the accessors below say so with ``None`` instead of failing.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from firmware_bridge.errors import LinkError, TargetError
from firmware_bridge.gdbremote import open_gdb_target
from firmware_bridge.links import open_link
from firmware_bridge.protocol import (
    Capability,
    HeadPath,
    Hello,
    LogLevel,
    MotionModule,
    MotionState,
    ParamInfo,
    StatusRecord,
)
from firmware_bridge.target import LinkStats, Target
from workbench.acquire.session import Session
from workbench.introspect.program import Program
from workbench.tuning import live
from workbench.tuning.experiments import Spec

from .frame_tap import FrameCallback, TappedPort

if TYPE_CHECKING:
    from .link_worker import LinkInfo, LinkSettings

ParamKey = int | str
ParamValue = bool | int | float


# ----- opening, describing, watching, closing (the link thread) -----
def open_target(settings: LinkSettings, on_frame: FrameCallback,
                on_message: Callable[[Any], None]) -> tuple[Any, Any]:
    """The target behind ``settings.url`` and the simulated body behind it (``None`` unless
    sim://). A refused or unreachable link raises ``TargetError``."""
    if settings.url.startswith("gdb://"):
        if settings.elf is None:
            raise TargetError(f"{settings.url}: a gdb:// target needs an ELF (--elf): a GDB "
                              "server cannot tell which firmware it runs")
        try:
            return open_gdb_target(settings.url, timeout=max(settings.timeout, 2.0),
                                   elf=settings.elf), None
        except OSError as exc:
            raise LinkError(f"cannot open {settings.url}: {exc}") from exc
    port = open_link(settings.url, baudrate=settings.baudrate)
    wrapped: Any = TappedPort(port, on_frame)
    try:
        target = Target(wrapped, url=settings.url, timeout=settings.timeout,
                        on_message=on_message)
    except BaseException:
        with contextlib.suppress(Exception):  # already broken: closing is best effort
            port.close()
        raise
    return target, getattr(port, "robot", None)


def hello_of(target: Any) -> Hello | None:
    """The target's HELLO; ``None`` for a memory-only link (no handshake)."""
    return target.hello


def capabilities_of(target: Any) -> Capability:
    hello = target.hello
    return Capability(hello.capabilities if hello is not None
                      else getattr(target, "capabilities", Capability.MEMORY))


def image_paths(target: Any) -> tuple[str | None, str | None]:
    """The ELF and map file the target names itself (sim://), else ``None``s."""
    elf = getattr(target, "elf_path", None)
    map_path = getattr(target, "map_path", None)
    return (str(elf) if elf else None), (str(map_path) if map_path else None)


def new_session(program: Program, target: Any) -> Session:
    """The introspection session over ``target`` (``IntrospectError`` if they do not fit)."""
    return Session(program, target, force=True)


def is_alive(target: Any) -> bool:
    return bool(target.alive)


def link_stats(target: Any) -> tuple[LinkStats | None, StatusRecord | None]:
    # A memory-only target keeps no frame counters and gets no STATUS.
    return getattr(target, "stats", None), getattr(target, "last_status", None)


def close(target: Any) -> None:
    target.close()


# ----- memory and variables -----
def read_ranges(target: Any, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
    return target.read_many(list(ranges))


def read_limits(target: Any) -> tuple[int, int]:
    """The largest reply payload and the address size: what a read plan is shaped by."""
    return int(target.max_payload), int(target.address_size)


def read_path(info: LinkInfo, path: str) -> Any:
    return _session(info).read(path)


def write_path(info: LinkInfo, path: str, text: str) -> Any:
    return _session(info).write(path, text)


def follow(info: LinkInfo, node: Any, index: int = 0) -> Any:
    return _session(info).follow(node, index)


def _session(info: LinkInfo) -> Session:
    if info.session is None:
        raise ValueError("no ELF loaded: variables cannot be read by path")
    return info.session


# ----- parameters -----
def param_list(target: Any) -> list[ParamInfo]:
    return target.param_list()


def param_get(target: Any, key: ParamKey) -> ParamValue:
    return target.param_get(key)


def param_set(target: Any, key: ParamKey, value: ParamValue) -> ParamValue:
    return target.param_set(key, value)


def param_set_many(target: Any, values: Mapping[str, float]) -> dict[str, float]:
    return {name: float(target.param_set(name, value)) for name, value in values.items()}


def param_save(target: Any) -> None:
    target.param_save()


def param_load(target: Any) -> None:
    target.param_load()


def param_defaults(target: Any) -> None:
    target.param_defaults()


# ----- firmware -----
def status(target: Any) -> StatusRecord:
    return target.status()


def set_log_level(target: Any, level: LogLevel) -> None:
    target.set_log_level(level)


def set_status_period(target: Any, period_ms: int) -> int:
    return target.set_status_period(period_ms)


# ----- the humanoid's motion -----
def select_module(target: Any, module: MotionModule) -> tuple[int, int]:
    return target.select_module(module)


def walk(target: Any, vx: float, vy: float, vyaw: float) -> tuple[float, float, float]:
    return target.walk(vx, vy, vyaw)


def stop_motion(target: Any) -> tuple[int, int]:
    return target.stop_motion()


def special_action_names(target: Any) -> list[str]:
    """The names of the firmware's built-in actions, in ID order, asked from the firmware."""
    first = target.special_action_info(0)
    names = [first.name]
    names.extend(target.special_action_info(i).name for i in range(1, first.count))
    return names


def special_action(target: Any, action: int | str) -> int:
    return target.special_action(action)


def head_path(target: Any, path: HeadPath, pan_deg: float, tilt_deg: float,
              time_ms: int) -> Any:
    return target.head_path(path, pan_deg, tilt_deg, time_ms)


def set_torque(target: Any, on: bool) -> bool:
    return target.set_torque(on)


def calibrate_gyro(target: Any, cycles: int) -> None:
    target.calibrate_gyro(cycles)


def emergency_stop(target: Any) -> None:
    target.emergency_stop()


def motion_state(target: Any) -> MotionState:
    return target.motion_state()


# ----- live experiments -----
def start_live_run(target: Any, info: LinkInfo, spec: Spec, *,
                   controllers: Sequence[Any], gains: Mapping[str, float] | None,
                   cancel: Any,
                   finished: Callable[[Any, BaseException | None], None]) -> None:
    """Start ``spec`` on a thread of its own and return at once; ``finished(run, error)``
    follows when it is over. The run lasts seconds: the link thread goes on serving other
    requests meanwhile (the target takes requests from several threads; stream records
    reach every listener)."""

    def experiment() -> None:
        try:
            run = live.run_live(spec, target, info.session, controllers=controllers,
                                robot=info.robot, gains=gains, cancel=cancel)
        except Exception as exc:  # reported to the caller, as any failed request is
            finished(None, exc)
        else:
            finished(run, None)

    threading.Thread(target=experiment, daemon=True, name="tuning-experiment").start()
