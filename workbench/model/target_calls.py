"""Every call the workbench's connection makes into a target, in one place.

The link thread (``link_worker``) opens, describes, watches and closes targets through the
functions here, and the ``Connection`` builds its jobs from them; nothing else in the model
(and nothing in the GUI) touches a target. Targets are the bridge's typed ``LinkTarget``s,
opened by URL through its scheme registry; a part the firmware does not offer (parameters,
log, status, streams on a memory-only ``gdb://`` or ``elf://`` link) is ``None`` there, and
the calls below turn that into one clear error. The humanoid's motion commands go through the
bridge's humanoid extension. Each function takes the live target (and, where it needs them,
the ``LinkInfo`` of the connection: its session and simulated body) and returns plain
records; none keeps state.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from firmware_bridge.api import LinkTarget, LogControl, Parameters, StatusControl
from firmware_bridge.engine import LinkStats
from firmware_bridge.errors import RemoteError, TargetError
from firmware_bridge.humanoid import (
    HeadPath,
    HumanoidMotion,
    MotionModule,
    MotionState,
    motion_for,
)
from firmware_bridge.params import ParamInfo
from firmware_bridge.protocol import Capability, Hello, LogLevel, StatusRecord
from firmware_bridge.schemes import open_target as open_url
from workbench.acquire.session import Session
from workbench.introspect.program import IntrospectError, Program
from workbench.tuning import live
from workbench.tuning.experiments import Spec

from .frame_tap import FrameCallback, TappedPort
from .value_undo import ValueWrite, value_text

if TYPE_CHECKING:
    from .link_worker import LinkInfo, LinkSettings

ParamKey = int | str
ParamValue = bool | int | float


# ----- opening, describing, watching, closing (the link thread) -----
def open_target(settings: LinkSettings, on_frame: FrameCallback,
                on_message: Callable[[Any], None]) -> tuple[LinkTarget, Any]:
    """The target behind ``settings.url`` and the simulated body behind it (``None`` unless
    sim://). A refused or unreachable link raises ``TargetError``."""
    target = open_url(settings.url, timeout=settings.timeout, baudrate=settings.baudrate,
                      elf=settings.elf, map_path=settings.map_path, on_message=on_message,
                      wrap_port=lambda port: TappedPort(port, on_frame))
    if target.hello is None and settings.elf is None and target.elf_path is None:
        # A memory-only link (a GDB server) cannot tell which firmware it runs.
        target.close()
        raise TargetError(f"{settings.url}: a memory-only target needs an ELF (--elf): it "
                          "cannot tell which firmware it runs")
    return target, target.body


def hello_of(target: LinkTarget) -> Hello | None:
    """The target's HELLO; ``None`` for a memory-only link (no handshake)."""
    return target.hello


def capabilities_of(target: LinkTarget) -> Capability:
    return Capability(target.capabilities)


def image_paths(target: LinkTarget) -> tuple[str | None, str | None]:
    """The ELF and map file the target names itself (sim://), else ``None``s."""
    elf, map_path = target.elf_path, target.map_path
    return (str(elf) if elf else None), (str(map_path) if map_path else None)


def new_session(program: Program, target: LinkTarget) -> Session:
    """The introspection session over ``target`` (``IntrospectError`` if they do not fit)."""
    return Session(program, target, force=True)


def is_alive(target: LinkTarget) -> bool:
    return bool(target.alive)


def link_stats(target: LinkTarget) -> tuple[LinkStats | None, StatusRecord | None]:
    # A memory-only target keeps no frame counters and gets no STATUS.
    return target.stats, (target.status.last if target.status is not None else None)


def close(target: LinkTarget) -> None:
    target.close()


def _params(target: LinkTarget) -> Parameters:
    if target.params is None:
        raise TargetError(f"{target.url}: this target has no parameter table")
    return target.params


def _status(target: LinkTarget) -> StatusControl:
    if target.status is None:
        raise TargetError(f"{target.url}: this target sends no STATUS")
    return target.status


def _log(target: LinkTarget) -> LogControl:
    if target.log is None:
        raise TargetError(f"{target.url}: this target has no firmware log")
    return target.log


def _motion(target: LinkTarget) -> HumanoidMotion:
    motion = motion_for(target)
    if motion is None:
        raise TargetError(f"{target.url}: this firmware takes no motion commands")
    return motion


# ----- memory and variables -----
def read_ranges(target: LinkTarget, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
    return target.read_many(list(ranges))


def read_limits(target: LinkTarget) -> tuple[int, int]:
    """The largest reply payload and the address size: what a read plan is shaped by."""
    return int(target.max_payload), int(target.address_size)


def read_path(info: LinkInfo, path: str) -> Any:
    return _session(info).read(path)


def write_path(info: LinkInfo, path: str, text: str) -> Any:
    return _session(info).write(path, text)


def write_path_recorded(info: LinkInfo, path: str, text: str
                        ) -> tuple[Any, ValueWrite | None]:
    """Read ``path``, write ``text`` into it, read it back: (value back, the step to undo,
    ``None`` when the value before could not be read: the write goes ahead, not undoable)."""
    session = _session(info)
    node = session.resolve(path)
    try:
        before: Any = session.read_node(node)
    except (RemoteError, IntrospectError):
        before = None
    after = session.write_node(node, text)
    if before is None:
        return after, None
    return after, ValueWrite(node.path, value_text(session.codec, node, before),
                             value_text(session.codec, node, after))


def restore_path(info: LinkInfo, path: str, text: str) -> Any:
    """Write back a value the variable held (an undo): NaN, or an enum value without an
    enumerator, is let through, as the target held it."""
    return _session(info).write(path, text, allow_nonfinite=True, force=True)


def follow(info: LinkInfo, node: Any, index: int = 0) -> Any:
    return _session(info).follow(node, index)


def _session(info: LinkInfo) -> Session:
    if info.session is None:
        raise ValueError("no ELF loaded: variables cannot be read by path")
    return info.session


# ----- parameters -----
def param_list(target: LinkTarget) -> list[ParamInfo]:
    return _params(target).list()


def param_get(target: LinkTarget, key: ParamKey) -> ParamValue:
    return _params(target).get(key)


def param_set(target: LinkTarget, key: ParamKey, value: ParamValue) -> ParamValue:
    return _params(target).set(key, value)


def param_set_many(target: LinkTarget, values: Mapping[str, float]) -> dict[str, float]:
    params = _params(target)
    return {name: float(params.set(name, value)) for name, value in values.items()}


def param_save(target: LinkTarget) -> None:
    _params(target).save()


def param_load(target: LinkTarget) -> None:
    _params(target).load()


def param_defaults(target: LinkTarget) -> None:
    _params(target).defaults()


# ----- firmware -----
def status(target: LinkTarget) -> StatusRecord:
    return _status(target).get()


def set_log_level(target: LinkTarget, level: LogLevel) -> None:
    _log(target).set_level(level)


def set_status_period(target: LinkTarget, period_ms: int) -> int:
    return _status(target).set_period(period_ms)


# ----- the humanoid's motion -----
def select_module(target: LinkTarget, module: MotionModule) -> tuple[int, int]:
    return _motion(target).select(module)


def walk(target: LinkTarget, vx: float, vy: float, vyaw: float) -> tuple[float, float, float]:
    return _motion(target).walk(vx, vy, vyaw)


def stop_motion(target: LinkTarget) -> tuple[int, int]:
    return _motion(target).stop()


def special_action_names(target: LinkTarget) -> list[str]:
    """The names of the firmware's built-in actions, in ID order, asked from the firmware."""
    motion = _motion(target)
    first = motion.special_action_info(0)
    names = [first.name]
    names.extend(motion.special_action_info(i).name for i in range(1, first.count))
    return names


def special_action(target: LinkTarget, action: int | str) -> int:
    return _motion(target).special_action(action)


def head_path(target: LinkTarget, path: HeadPath, pan_deg: float, tilt_deg: float,
              time_ms: int) -> Any:
    return _motion(target).head_path(path, pan_deg, tilt_deg, time_ms)


def set_torque(target: LinkTarget, on: bool) -> bool:
    return _motion(target).set_torque(on)


def calibrate_gyro(target: LinkTarget, cycles: int) -> None:
    _motion(target).calibrate_gyro(cycles)


def emergency_stop(target: LinkTarget) -> None:
    _motion(target).emergency_stop()


def motion_state(target: LinkTarget) -> MotionState:
    return _motion(target).state()


# ----- live experiments -----
def start_live_run(target: LinkTarget, info: LinkInfo, spec: Spec, *,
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
