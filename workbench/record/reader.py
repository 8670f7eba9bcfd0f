"""Opening a workbench recording offline: its samples as arrays or a ``SampleStore``, and the rest.

``open_recording`` reads an MCAP file written by ``RecordingWriter`` with the ``mcap``
package's record reader, front to back: a complete file ends at its footer, and a file cut
short (a killed capture, a full disk) is read up to its last whole record and marked
``complete = False``, so whatever reached the disk is there. Samples come in file order,
which per channel is target-time order within one connection; each ``segment`` event starts
the next connection (a reconnected firmware's time starts afresh), so ``segments`` holds one
``{path: Column}`` per connection. ``store(k)`` gives segment ``k`` as the ``SampleStore`` the
plots draw from; ``metadata`` holds the file's metadata records (firmware, build-id, ELF and
its SHA-256, URL, parameters), ``logs`` the firmware's log lines and ``events`` the events
(segments, lost samples, lost links, stalls) and ``commands`` the commands sent.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Footer, Header, Message, Metadata
from mcap.stream_reader import StreamReader

from workbench.acquire.buffers import SampleStore

from . import schema
from .schema import Variable


class NotARecording(Exception):
    """The file is not an MCAP file (or not one this reader can open)."""


@dataclass
class Column:
    """One variable's samples in one segment: target times, values, and the host's wall clock
    (Unix s) when each arrived, from ``/workbench/host_time`` (NaN without it)."""

    t: np.ndarray
    v: np.ndarray
    host: np.ndarray


@dataclass
class LogLine:
    target_s: float
    host_s: float
    level: str
    text: str
    segment: int


@dataclass
class Event:
    target_s: float
    host_s: float
    kind: str
    segment: int
    fields: dict[str, Any] = field(default_factory=dict)


@dataclass
class Recording:
    path: Path
    complete: bool
    metadata: dict[str, dict[str, str]]
    variables: dict[str, Variable]
    topics: dict[str, str]  # path -> topic
    segments: list[dict[str, Column]]
    logs: list[LogLine]
    events: list[Event]
    commands: list[Event]
    messages: int  # every message read, of every channel

    @property
    def parameters(self) -> dict[str, Any]:
        """The parameter values at the start (name -> value)."""
        raw = self.metadata.get(schema.PARAMETER_METADATA, {})
        return {name: json.loads(text)["value"] for name, text in raw.items()}

    def column(self, path: str, segment: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """``path``'s (target times, values) in ``segment`` (default: the last)."""
        col = self.segments[segment].get(path) if self.segments else None
        return (np.empty(0), np.empty(0)) if col is None else (col.t, col.v)

    def store(self, segment: int = -1) -> SampleStore:
        """Segment ``segment`` as a ``SampleStore`` holding every sample of it."""
        store = SampleStore()
        for path in self.variables:
            t, v = self.column(path, segment)
            store.add(path, max(1, len(t)))
            if len(t):
                store.append(path, t, v)
        return store


class _Builder:
    def __init__(self) -> None:
        self.channels: dict[int, Channel] = {}
        self.variables: dict[int, Variable] = {}
        self.segment = 0
        self.seen_segment = False
        self.parts: list[dict[str, tuple[list[int], list[bytes]]]] = [{}]
        self.host_times: list[tuple[list[int], list[float]]] = [([], [])]
        self.logs: list[LogLine] = []
        self.events: list[Event] = []
        self.commands: list[Event] = []
        self.metadata: dict[str, dict[str, str]] = {}
        self.messages = 0

    def add(self, record: Any) -> None:
        if isinstance(record, Channel):
            self.channels[record.id] = record
            if "c_path" in record.metadata:
                self.variables[record.id] = schema.variable_from_metadata(record.metadata)
        elif isinstance(record, Message):
            self.messages += 1
            self._message(record)
        elif isinstance(record, Metadata):
            self.metadata[record.name] = dict(record.metadata)

    def _message(self, message: Message) -> None:
        var = self.variables.get(message.channel_id)
        if var is not None:
            times, bodies = self.parts[self.segment].setdefault(var.path, ([], []))
            times.append(message.log_time)
            bodies.append(message.data)
            return
        channel = self.channels.get(message.channel_id)
        if channel is None:
            return
        body = json.loads(message.data)
        at, host = message.log_time / 1e9, float(body.pop("host_unix_s", "nan"))
        if channel.topic == schema.HOST_TIME_TOPIC:
            self.host_times[self.segment][0].append(message.log_time)
            self.host_times[self.segment][1].append(host)
        elif channel.topic == schema.LOG_TOPIC:
            self.logs.append(LogLine(at, host, str(body.get("firmware_level", "")),
                                     str(body.get("message", "")), self.segment))
        elif channel.topic == schema.EVENT_TOPIC:
            kind = str(body.pop("kind", ""))
            if kind == "segment":
                # The first connection's event opens segment 0; each later one the next.
                if self.seen_segment:
                    self.segment += 1
                    self.parts.append({})
                    self.host_times.append(([], []))
                self.seen_segment = True
            self.events.append(Event(at, host, kind, self.segment, body))
        elif channel.topic == schema.COMMAND_TOPIC:
            fields = {"args": json.loads(body.get("args") or "{}"),
                      "result": json.loads(body.get("result") or "null"),
                      "error": str(body.get("error", ""))}
            self.commands.append(Event(at, host, str(body.get("command", "")), self.segment,
                                       fields))

    def columns(self) -> list[dict[str, Column]]:
        out = []
        for part, (stamped, hosts) in zip(self.parts, self.host_times, strict=True):
            order = np.argsort(stamped, kind="stable")
            stamp_t = np.array(stamped, dtype=np.float64)[order] / 1e9
            host_s = np.array(hosts, dtype=np.float64)[order]
            cols = {}
            for path, (times, bodies) in part.items():
                values = [schema.sample_value(b) for b in json.loads(
                    b"[" + b",".join(bodies) + b"]")]
                t = np.array(times, dtype=np.float64) / 1e9
                # A block's samples all arrived with its last one: the next stamp at or after.
                at = np.searchsorted(stamp_t, t - 1e-10, "left")
                host = np.full(len(t), np.nan)
                ok = at < len(stamp_t)
                host[ok] = host_s[at[ok]]
                cols[path] = Column(t, np.array(values, dtype=np.float64), host)
            out.append(cols)
        return out


def open_recording(path: str | Path) -> Recording:
    """Read a workbench recording (complete or cut short); ``NotARecording`` otherwise."""
    path = Path(path)
    builder = _Builder()
    complete = False
    with open(path, "rb") as handle:
        reader = StreamReader(handle, record_size_limit=1 << 30)
        records = reader.records
        header = False
        try:
            for record in records:
                header = header or isinstance(record, Header)
                builder.add(record)
                if isinstance(record, Footer):
                    complete = True
        except Exception as exc:  # a torn last record: keep what came before it
            if not header:
                raise NotARecording(f"{path}: not an MCAP file ({exc})") from None
    variables = {v.path: v for v in builder.variables.values()}
    topics = {builder.variables[cid].path: ch.topic for cid, ch in builder.channels.items()
              if cid in builder.variables}
    return Recording(path, complete, builder.metadata, variables, topics, builder.columns(),
                     builder.logs, builder.events, builder.commands, builder.messages)
