"""Session files: the target, the ELF and map, the watch list, the plots and the layout, as JSON.

A session is what a user wants back tomorrow. ``SessionState`` holds it in plain data (the
dock layout is the window's own opaque state, kept as base64 text), ``save`` writes it
atomically and ``load`` checks every field, so a damaged or foreign file is refused with one
clear ``SessionError`` instead of half-restoring a window. ``last_session_path`` is where the
window keeps the session it restores at start.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from workbench.plots.plot_model import PlotsState

from .watch import entry_from_settings

FORMAT_NAME = "firmware-workbench-session"
FORMAT_VERSION = 1


class SessionError(ValueError):
    """A session file cannot be read or does not hold a valid session."""


@dataclass
class SessionState:
    url: str = "sim://"
    elf: str | None = None
    map_path: str | None = None
    baudrate: int | None = None
    watch: list[dict[str, Any]] = field(default_factory=list)
    plots: dict[str, Any] = field(default_factory=dict)  # workbench.plots.plot_model form
    log_level: str = "info"
    watch_rate_hz: float = 5.0
    layout: str = ""  # base64 of the window's dock state
    geometry: str = ""  # base64 of the window's geometry

    def to_json(self) -> dict[str, Any]:
        return {"format": FORMAT_NAME, "version": FORMAT_VERSION, **asdict(self)}

    @classmethod
    def from_json(cls, data: Any) -> SessionState:
        if not isinstance(data, dict) or data.get("format") != FORMAT_NAME:
            raise SessionError("not a workbench session file")
        if data.get("version") != FORMAT_VERSION:
            raise SessionError(f"session version {data.get('version')!r} is not supported "
                               f"(this workbench reads version {FORMAT_VERSION})")
        state = cls()
        for name, kind in (("url", str), ("log_level", str), ("layout", str),
                           ("geometry", str)):
            if name in data:
                if not isinstance(data[name], kind):
                    raise SessionError(f"session field {name!r} must be a string")
                setattr(state, name, data[name])
        for name in ("elf", "map_path"):
            value = data.get(name)
            if value is not None and not isinstance(value, str):
                raise SessionError(f"session field {name!r} must be a path or null")
            setattr(state, name, value)
        baud = data.get("baudrate")
        if baud is not None and (not isinstance(baud, int) or baud <= 0):
            raise SessionError("session field 'baudrate' must be a positive integer or null")
        state.baudrate = baud
        rate = data.get("watch_rate_hz", state.watch_rate_hz)
        if not isinstance(rate, int | float) or not 0 < rate <= 100:
            raise SessionError("session field 'watch_rate_hz' must be a number in (0, 100]")
        state.watch_rate_hz = float(rate)
        watch = data.get("watch", [])
        if not isinstance(watch, list):
            raise SessionError("session field 'watch' must be a list")
        try:
            for item in watch:
                entry_from_settings(item)
        except ValueError as exc:
            raise SessionError(str(exc)) from None
        state.watch = watch
        plots = data.get("plots", {})
        try:
            PlotsState.from_json(plots)
        except ValueError as exc:
            raise SessionError(f"session plots: {exc}") from None
        state.plots = plots or {}
        return state


def save(state: SessionState, path: str | Path) -> None:
    """Write ``state`` to ``path`` (replaced atomically); ``OSError`` if it cannot be written."""
    path = Path(path)
    text = json.dumps(state.to_json(), indent=2)
    handle, temporary = tempfile.mkstemp(prefix=".session-", dir=path.parent or ".")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            out.write(text + "\n")
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def load(path: str | Path) -> SessionState:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise SessionError(f"cannot read session {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise SessionError(f"{path} is not a text file") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SessionError(f"{path} is not valid JSON: {exc}") from None
    return SessionState.from_json(data)


def config_dir() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "firmware-workbench"


def last_session_path() -> Path:
    return config_dir() / "last-session.json"
