"""What an offline view of recordings needs besides the samples: marks, alignment, log at a time.

``marks`` lists a recording segment's commands and events in time order (``Mark``: what to
align two recordings at, and what the log pane shows beside the log lines). ``overlay_store``
puts one or more recordings' segments into one ``SampleStore`` on one time axis: the first as
it is, each further one shifted so that its chosen mark falls on the first's (say both
pushes), its channels named with a prefix (``B: imu.pitch``). ``lines_until`` finds the log
lines and marks at or before a time (the cursor). Headless; the window draws what these give.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

from workbench.acquire.buffers import SampleStore

from .pyramid import ColumnStore
from .reader import Recording, add_column


@dataclass(frozen=True)
class Mark:
    """One thing that happened, at target time ``t``: a log line, a command or an event."""

    t: float
    kind: str  # "log", "command" or "event"
    name: str  # the command, the event's kind, the log line's level
    text: str

    def label(self) -> str:
        return f"{self.t:10.3f} s  {self.kind:7} {self.name:14} {self.text}"


def marks(recording: Recording, segment: int = 0, *, logs: bool = False) -> list[Mark]:
    """The segment's commands and events (and with ``logs`` its log lines) in time order."""
    out = [Mark(c.target_s, "command", c.kind, _args(c.fields.get("args")))
           for c in recording.commands if c.segment == segment]
    out += [Mark(e.target_s, "event", e.kind, str(e.fields.get("text", "")))
            for e in recording.events if e.segment == segment]
    if logs:
        out += [Mark(line.target_s, "log", line.level, line.text)
                for line in recording.logs if line.segment == segment]
    return sorted(out, key=lambda m: m.t)


def _args(args: object) -> str:
    if isinstance(args, dict):
        return ", ".join(f"{k}={v}" for k, v in args.items())
    return "" if args is None else str(args)


def find_mark(found: list[Mark], name: str) -> Mark | None:
    """The first mark called ``name`` (a command such as ``push``, an event kind)."""
    return next((m for m in found if m.name == name), None)


def lines_until(found: list[Mark], t: float) -> int:
    """How many of the (time-ordered) marks are at or before ``t``."""
    return bisect.bisect_right([m.t for m in found], t + 1e-12)


@dataclass(frozen=True)
class Layer:
    """One recording's segment in an overlay: its channels' prefix and its time shift."""

    recording: Recording
    segment: int = 0
    prefix: str = ""
    shift_s: float = 0.0


def overlay_store(layers: list[Layer]) -> SampleStore:
    """Every layer's channels in one store, keyed by prefix + path, times shifted."""
    store = ColumnStore()
    for layer in layers:
        for path in layer.recording.variables:
            t, v = layer.recording.column(path, layer.segment)
            add_column(store, layer.prefix + path, t + layer.shift_s if layer.shift_s else t, v)
    return store
