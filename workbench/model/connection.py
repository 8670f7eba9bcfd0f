"""The headless connection to one target: the one way the GUI, scripts and tests reach it.

``Connection`` owns the link thread (``LinkWorker``: reconnects, coalescing keyed requests,
the frame tap for the protocol log), and with it the target, the introspection session, the
plots' acquisition and the commands. Every method returns at once: the request runs on the
link thread and its outcome comes back as ``done(result, error)``, through the ``deliver``
hook (by default called on the link thread; the Qt binding moves it to the GUI thread).
Every command that changes the target is also told to the ``observe_commands`` observers
once it has run (a recording's ``/workbench/commands`` channel).
Requests given the same ``key`` coalesce: a pending one is replaced by the newer. Events
(state changes, a new connection's ``LinkInfo``) go to every subscribed
``ConnectionListener``, on the link thread. Callers never see the target: the jobs are built
here from ``target_calls``, the one module that calls into a target.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

from firmware_bridge.errors import TargetError
from workbench.acquire.acquisition import Acquisition, AcquisitionStats, ChannelSpec
from workbench.acquire.buffers import SampleStore

from . import target_calls as calls
from .commands import PushSpec
from .link_worker import (
    DEFAULT_RETRY_S,
    JobFunction,
    LinkInfo,
    LinkSettings,
    LinkState,
    LinkWorker,
    ProgramLoader,
    _load_program,
)
from .log_buffer import LogBuffer
from .records import HeadPath, LinkStats, LogLevel, MotionModule, StatusRecord
from .value_undo import ValueWrite

Done = Callable[[Any, BaseException | None], None]
Deliver = Callable[[Done, Any, BaseException | None], None]
# (command, its arguments, what came back, the error): after each command ran, link thread.
CommandObserver = Callable[[str, dict[str, Any], Any, BaseException | None], None]


class ConnectionListener(Protocol):
    """Receives the connection's events, on the link thread."""

    def link_state(self, state: LinkState, message: str) -> None: ...

    def link_connected(self, info: LinkInfo) -> None: ...


def _call(done: Done, result: Any, error: BaseException | None) -> None:
    done(result, error)


class Connection:
    """See the module docstring. All methods return at once and may be called from any
    thread; ``done`` may be ``None`` when nobody waits for the outcome."""

    def __init__(self, log: LogBuffer | None = None, *, retry_interval: float = DEFAULT_RETRY_S,
                 load_program: ProgramLoader = _load_program, log_frames: bool = True,
                 deliver: Deliver | None = None) -> None:
        self._listeners: list[ConnectionListener] = []
        self._deliver: Deliver = deliver or _call
        self._plots_lock = threading.Lock()
        self._plots: Acquisition | None = None
        self._write_listeners: list[Callable[[ValueWrite], None]] = []
        self._observers: list[CommandObserver] = []
        self._worker = LinkWorker(self, log, retry_interval=retry_interval,
                                 load_program=load_program, log_frames=log_frames)
        self.log = self._worker.log  # frames, firmware messages, its own events

    # ----- events and delivery -----
    def subscribe(self, listener: ConnectionListener) -> None:
        self._listeners.append(listener)

    def unsubscribe(self, listener: ConnectionListener) -> None:
        with contextlib.suppress(ValueError):
            self._listeners.remove(listener)

    def deliver_with(self, deliver: Deliver) -> None:
        """Where ``done`` callbacks run from now on (the GUI's: queued into its thread)."""
        self._deliver = deliver

    # LinkListener (the link thread)
    def link_state(self, state: LinkState, message: str) -> None:
        for listener in list(self._listeners):
            listener.link_state(state, message)

    def link_connected(self, info: LinkInfo) -> None:
        for listener in list(self._listeners):
            listener.link_connected(info)

    def job_done(self, token: object, result: Any, error: BaseException | None) -> None:
        if token is not None:
            self._deliver(token, result, error)  # type: ignore[arg-type]

    # ----- the link -----
    @property
    def state(self) -> LinkState:
        return self._worker.state

    @property
    def info(self) -> LinkInfo | None:
        return self._worker.info

    @property
    def settings(self) -> LinkSettings | None:
        return self._worker.settings

    def connect(self, settings: LinkSettings) -> None:
        self._worker.connect(settings)

    def disconnect(self) -> None:
        self._worker.disconnect()

    def stats(self) -> tuple[LinkStats | None, StatusRecord | None]:
        """The live link's counters and the firmware's last STATUS (or ``None``s)."""
        return self._worker.stats()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the plots' acquisition and the link thread (closing the target)."""
        self.stop_plots(now=True)
        self._worker.stop(timeout)

    def _submit(self, fn: JobFunction, done: Done | None, key: str | None = None) -> None:
        self._worker.submit(fn, done, key)

    # ----- what was done to the target (a recording's commands) -----
    def observe_commands(self, observer: CommandObserver) -> None:
        """Tell ``observer`` of every command that changes the target (writes, parameters,
        motion, pushes, experiments) once it has run, on the link thread."""
        self._observers.append(observer)

    def unobserve_commands(self, observer: CommandObserver) -> None:
        with contextlib.suppress(ValueError):
            self._observers.remove(observer)

    def _command(self, name: str, args: dict[str, Any], fn: JobFunction, done: Done | None,
                 key: str | None = None) -> None:
        def job(info: LinkInfo, target: Any) -> Any:
            try:
                result = fn(info, target)
            except BaseException as exc:
                self._observed(name, args, None, exc)
                raise
            self._observed(name, args, result, None)
            return result

        self._submit(job, done, key)

    def _observed(self, name: str, args: dict[str, Any], result: Any,
                  error: BaseException | None) -> None:
        for observer in list(self._observers):
            observer(name, args, result, error)

    # ----- memory and variables -----
    def read_ranges(self, ranges: Sequence[tuple[int, int]], done: Done | None,
                    key: str | None = None) -> None:
        """Read run-time address ranges in one READ_MANY (the watch list, the tree)."""
        wanted = list(ranges)
        self._submit(lambda info, target: calls.read_ranges(target, wanted), done, key)

    def read_path(self, path: str, done: Done | None) -> None:
        """Read and decode one variable by C access path."""
        self._submit(lambda info, target: calls.read_path(info, path), done)

    def write_path(self, path: str, text: str, done: Done | None) -> None:
        """Parse ``text``, write it into ``path``, read it back: ``done`` gets the value.
        With write listeners (``add_write_listener``) the value before is read first, and
        each listener gets the ``ValueWrite`` (through ``deliver``, before ``done``)."""
        if not self._write_listeners:
            self._command("write", {"path": path, "text": text},
                          lambda info, target: calls.write_path(info, path, text), done)
            return

        def job(info: LinkInfo, target: Any) -> Any:
            after, written = calls.write_path_recorded(info, path, text)
            for listener in list(self._write_listeners) if written is not None else []:
                self._deliver(lambda step, _error, heard=listener: heard(step), written, None)
            return after

        self._command("write", {"path": path, "text": text}, job, done)

    def restore_path(self, path: str, text: str, done: Done | None) -> None:
        """Write a value back (an undo or redo): like ``write_path``, never put on the undo
        stacks (a recording still gets it, as the write it is)."""
        self._command("write", {"path": path, "text": text, "undo": True},
                      lambda info, target: calls.restore_path(info, path, text), done)

    def add_write_listener(self, listener: Callable[[ValueWrite], None]) -> None:
        """``listener`` hears of every ``write_path`` that succeeds (the window's undo)."""
        self._write_listeners.append(listener)

    def remove_write_listener(self, listener: Callable[[ValueWrite], None]) -> None:
        with contextlib.suppress(ValueError):
            self._write_listeners.remove(listener)

    def follow(self, node: Any, done: Done | None, index: int = 0) -> None:
        """Look up on the target what a pointer node points to: ``done`` gets its node."""
        self._submit(lambda info, target: calls.follow(info, node, index), done)

    # ----- parameters -----
    def list_params(self, done: Done | None) -> None:
        self._submit(lambda info, target: calls.param_list(target), done)

    def get_param(self, key: calls.ParamKey, done: Done | None) -> None:
        self._submit(lambda info, target: calls.param_get(target, key), done)

    def set_param(self, key: calls.ParamKey, value: calls.ParamValue,
                  done: Done | None) -> None:
        """Set one parameter by ID or name; ``done`` gets the value the firmware stored."""
        self._command("param_set", {"key": key, "value": value},
                      lambda info, target: calls.param_set(target, key, value), done)

    def set_params(self, values: Mapping[str, float], done: Done | None) -> None:
        """Set several parameters by name in order; ``done`` gets name -> stored value."""
        wanted = dict(values)
        self._command("params_set", dict(wanted),
                      lambda info, target: calls.param_set_many(target, wanted), done)

    def save_params(self, done: Done | None) -> None:
        self._command("params_save", {}, lambda info, target: calls.param_save(target), done)

    def load_params(self, done: Done | None) -> None:
        self._command("params_load", {}, lambda info, target: calls.param_load(target), done)

    def default_params(self, done: Done | None) -> None:
        self._command("params_defaults", {},
                      lambda info, target: calls.param_defaults(target), done)

    # ----- firmware -----
    def status(self, done: Done | None) -> None:
        """Ask for the firmware's STATUS record at once."""
        self._submit(lambda info, target: calls.status(target), done)

    def set_log_level(self, level: LogLevel, done: Done | None, key: str | None = None) -> None:
        self._submit(lambda info, target: calls.set_log_level(target, level), done, key)

    def set_status_period(self, period_ms: int, done: Done | None) -> None:
        """``done`` gets the period the firmware took."""
        self._submit(lambda info, target: calls.set_status_period(target, period_ms), done)

    # ----- the humanoid's motion -----
    def select_module(self, module: MotionModule, done: Done | None) -> None:
        """``done`` gets (active, requested) module numbers."""
        self._command("select_module", {"module": module},
                      lambda info, target: calls.select_module(target, module), done)

    def walk(self, vx: float, vy: float, vyaw: float, done: Done | None,
             key: str | None = "walk") -> None:
        """``done`` gets the velocity the firmware took (after its clamp)."""
        self._command("walk", {"vx": vx, "vy": vy, "vyaw": vyaw},
                      lambda info, target: calls.walk(target, vx, vy, vyaw), done, key)

    def stop_motion(self, done: Done | None, key: str | None = None) -> None:
        self._command("stop_motion", {}, lambda info, target: calls.stop_motion(target),
                      done, key)

    def special_actions(self, done: Done | None) -> None:
        """``done`` gets the names of the firmware's built-in actions, in ID order."""
        self._submit(lambda info, target: calls.special_action_names(target), done)

    def play_special(self, action: int | str, done: Done | None) -> None:
        self._command("special_action", {"action": action},
                      lambda info, target: calls.special_action(target, action), done)

    def head_path(self, path: HeadPath, done: Done | None, pan_deg: float = 0.0,
                  tilt_deg: float = 0.0, time_ms: int = 500) -> None:
        self._command("head_path", {"path": path, "pan_deg": pan_deg, "tilt_deg": tilt_deg,
                                    "time_ms": time_ms},
                      lambda info, target: calls.head_path(target, path, pan_deg, tilt_deg,
                                                           time_ms), done)

    def set_torque(self, on: bool, done: Done | None) -> None:
        self._command("set_torque", {"on": on},
                      lambda info, target: calls.set_torque(target, on), done)

    def calibrate_gyro(self, done: Done | None, cycles: int = 100) -> None:
        self._command("calibrate_gyro", {"cycles": cycles},
                      lambda info, target: calls.calibrate_gyro(target, cycles), done)

    def emergency_stop(self, done: Done | None) -> None:
        self._command("emergency_stop", {},
                      lambda info, target: calls.emergency_stop(target), done)

    def motion_state(self, done: Done | None) -> None:
        self._submit(lambda info, target: calls.motion_state(target), done)

    # ----- the simulated body (sim://): what a hand does to a real robot -----
    def push(self, spec: PushSpec, done: Done | None) -> None:
        force = spec.force_n
        self._command("push", {"strength_ns": spec.strength_ns, "force_n": force,
                               "direction_deg": spec.direction_deg,
                               "duration_s": spec.duration_s, "rise_s": spec.rise_s},
                      lambda info, target: _body(info).push(
                          force, spec.direction_deg, spec.duration_s, rise_s=spec.rise_s), done)

    def reset_body(self, done: Done | None) -> None:
        """Put the simulated body back on its feet, standing."""
        self._command("reset_body", {}, lambda info, target: _body(info).reset_standing(),
                      done)

    def lay_body(self, on: str, done: Done | None) -> None:
        """Lay the simulated body on its ``"front"`` or ``"back"``."""
        self._command("lay_body", {"on": on}, lambda info, target: _body(info).lay(on), done)

    # ----- the plots' acquisition -----
    def configure_plots(self, store: SampleStore, specs: Sequence[ChannelSpec],
                        history_s: float, done: Done | None) -> None:
        """Acquire exactly ``specs`` into ``store`` from now on (an empty list stops them),
        by streaming or polling; ``done`` gets the mode. A new connection (a new session)
        gets a fresh acquisition and an emptied store, the old one is stopped first."""
        wanted = list(specs)

        def job(info: LinkInfo, target: Any) -> str:
            if info.session is None:
                raise ValueError("no program: plots need a connection with an ELF")
            with self._plots_lock:
                acquisition = self._plots
            if acquisition is None or acquisition.session is not info.session \
                    or acquisition.store is not store:
                if acquisition is not None:
                    _stop_quietly(acquisition)
                # A new link's clock starts again: its samples must not land behind the old
                # link's in the same rings (times out of order draw nothing, or old data).
                store.clear()
                acquisition = Acquisition(info.session, store, history_s=history_s)
                with self._plots_lock:
                    self._plots = acquisition
            acquisition.history_s = history_s
            acquisition.reconfigure(wanted)
            return acquisition.mode

        self._submit(job, done, key="plots")

    def stop_plots(self, *, now: bool = False) -> None:
        """Stop the plots' acquisition: on the link thread, or with ``now`` here at once
        (when the window closes and the link thread is about to stop)."""
        with self._plots_lock:
            acquisition, self._plots = self._plots, None
        if acquisition is None:
            return
        if now:
            _stop_quietly(acquisition)
        else:
            self._submit(lambda info, target: acquisition.stop(), None, key="plots-stop")

    def plot_stats(self) -> AcquisitionStats | None:
        """Rate, samples and losses of the plots' acquisition (``None`` while it acquires
        nothing)."""
        with self._plots_lock:
            acquisition = self._plots
        if acquisition is None or not acquisition.channels:
            return None
        return acquisition.stats()

    @property
    def plot_mode(self) -> str | None:
        """``"stream"`` or ``"poll"`` once the plots acquire, else ``None``."""
        with self._plots_lock:
            acquisition = self._plots
        return acquisition.mode if acquisition is not None else None

    # ----- live experiments (tuning) -----
    def start_experiment(self, spec: Any, done: Done, *, controllers: Sequence[Any] = (),
                         gains: Mapping[str, float] | None = None, cancel: Any = None) -> None:
        """Run a step, pulse or push (``workbench.tuning``) live on the target, on a thread
        of its own so that other requests go on meanwhile; ``done`` gets the ``Run`` or the
        error once, when it is over (or at once if it cannot start). ``cancel``: a
        ``CancelToken`` that ends it early (the run restores what it changed)."""
        deliver = self._deliver
        listed = list(controllers)
        fixed = dict(gains) if gains is not None else None

        def finished(run: Any, error: BaseException | None) -> None:
            deliver(done, run, error)

        def start(info: LinkInfo, target: Any) -> None:
            calls.start_live_run(target, info, spec, controllers=listed, gains=fixed,
                                 cancel=cancel, finished=finished)

        def started(_result: Any, error: BaseException | None) -> None:
            if error is not None:
                done(None, error)

        self._command("experiment", {"spec": spec, "gains": fixed}, start, started)


def _body(info: LinkInfo) -> Any:
    """The simulated robot behind the link; ``ValueError`` when the target has none."""
    if info.robot is None:
        raise ValueError("this target has no simulated body")
    return info.robot


def _stop_quietly(acquisition: Acquisition) -> None:
    # The link of an old acquisition is usually gone already: stopping is best effort.
    with contextlib.suppress(TargetError, OSError, ValueError):
        acquisition.stop()
