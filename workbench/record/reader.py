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

import contextlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Footer, Header, Message, Metadata
from mcap.stream_reader import StreamReader

from workbench.acquire.buffers import SampleStore

from . import columns, schema
from .pyramid import ColumnStore
from .pyramid import column_arrays as column_arrays  # where it was first: a reader's helper
from .schema import Variable


class NotARecording(Exception):
    """The file is not an MCAP file (or not one this reader can open)."""


class Column:
    """One variable's samples in one segment: target times, values, and ``host``, the host's
    wall clock (Unix s) when each arrived, from ``/workbench/host_time`` (NaN without it),
    worked out when first asked for (a long recording opens without it)."""

    def __init__(self, t: np.ndarray, v: np.ndarray,
                 stamps: tuple[np.ndarray, np.ndarray]) -> None:
        self.t = t
        self.v = v
        self._stamps = stamps
        self._host: np.ndarray | None = None

    @property
    def host(self) -> np.ndarray:
        if self._host is None:
            stamp_t, host_s = self._stamps
            # A block's samples all arrived with its last one: the next stamp at or after.
            at = np.searchsorted(stamp_t, self.t - 1e-10, "left")
            host = np.full(len(self.t), np.nan)
            ok = at < len(stamp_t)
            host[ok] = host_s[at[ok]]
            self._host = host
        return self._host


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

    def span(self, segment: int = -1) -> tuple[float, float]:
        """The first and last sample time of ``segment`` (0, 1 when it has none)."""
        cols = [c for c in (self.segments[segment].values() if self.segments else ())
                if len(c.t)]
        if not cols:
            return 0.0, 1.0
        return min(float(c.t[0]) for c in cols), max(float(c.t[-1]) for c in cols)

    def store(self, segment: int = -1) -> SampleStore:
        """Segment ``segment`` as a ``SampleStore`` holding every sample of it (its rings
        are the recording's arrays, not copies: the store is for reading; a zoomed-out
        window is reduced through min/max pyramids, ``ColumnStore``)."""
        store = ColumnStore()
        for path in self.variables:
            add_column(store, path, *self.column(path, segment))
        return store


def add_column(store: SampleStore, key: str, t: np.ndarray, v: np.ndarray) -> None:
    """Put ``(t, v)`` into ``store`` as the channel ``key``, the arrays used as they are (a
    full ring), so that a long recording costs no copy; never append to such a channel."""
    store.add(key, 1)
    with store._lock:  # a ring built around the arrays, under the store's lock
        ring = store._rings[key]
        if len(t):
            ring.t, ring.v = t, v
            ring.capacity = ring.count = ring.total = len(t)
            ring.head = 0
        store.generation += 1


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
        self.others: list[tuple[str, int, bytes]] = []  # log, events, commands: for the cache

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
        if channel.topic == schema.HOST_TIME_TOPIC:
            host = float(json.loads(message.data).get("host_unix_s", "nan"))
            self.host_times[self.segment][0].append(message.log_time)
            self.host_times[self.segment][1].append(host)
            return
        self.others.append((channel.topic, message.log_time, message.data))
        self.other(channel.topic, message.log_time, message.data)

    def other(self, topic: str, log_time: int, data: bytes) -> None:
        """A log line, an event or a command (from the file, or replayed from a cache)."""
        body = json.loads(data)
        at, host = log_time / 1e9, float(body.pop("host_unix_s", "nan"))
        if topic == schema.LOG_TOPIC:
            self.logs.append(LogLine(at, host, str(body.get("firmware_level", "")),
                                     str(body.get("message", "")), self.segment))
        elif topic == schema.EVENT_TOPIC:
            kind = str(body.pop("kind", ""))
            if kind == "segment":
                # The first connection's event opens segment 0; each later one the next.
                if self.seen_segment:
                    self.segment += 1
                    self.parts.append({})
                    self.host_times.append(([], []))
                self.seen_segment = True
            self.events.append(Event(at, host, kind, self.segment, body))
        elif topic == schema.COMMAND_TOPIC:
            fields = {"args": json.loads(body.get("args") or "{}"),
                      "result": json.loads(body.get("result") or "null"),
                      "error": str(body.get("error", ""))}
            self.commands.append(Event(at, host, str(body.get("command", "")), self.segment,
                                       fields))

    def stamps(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each segment's host-time stamps (target s, sorted) and host times."""
        out = []
        for stamped, hosts in self.host_times:
            order = np.argsort(stamped, kind="stable")
            out.append((np.array(stamped, dtype=np.float64)[order] / 1e9,
                        np.array(hosts, dtype=np.float64)[order]))
        return out

    def arrays(self) -> list[dict[str, tuple[np.ndarray, np.ndarray]]]:
        out = []
        for part in self.parts:
            cols = {}
            for path, (times, bodies) in part.items():
                values = [schema.sample_value(b) for b in json.loads(
                    b"[" + b",".join(bodies) + b"]")]
                cols[path] = (np.array(times, dtype=np.float64) / 1e9,
                              np.array(values, dtype=np.float64))
            out.append(cols)
        return out


def open_recording(path: str | Path, *, cache: bool = True) -> Recording:
    """Read a workbench recording (complete or cut short); ``NotARecording`` otherwise.

    With ``cache`` the columnar cache beside it is used when it matches the file
    (``workbench.record.columns``), and a complete file read without one gets one written
    (best effort: a read-only directory just has none)."""
    path = Path(path)
    if cache:
        cached = columns.load_cache(path)
        if cached is not None:
            return _from_cache(path, cached)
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
    stamps, arrays = builder.stamps(), builder.arrays()
    if cache and complete:
        meta = columns.cache_meta(variables.values(), topics, builder.metadata, builder.messages)
        with contextlib.suppress(OSError, ValueError):
            columns.write_cache(path, meta, builder.others, iter(zip(stamps, arrays,
                                                                     strict=True)))
    segments = [{p: Column(t, v, s) for p, (t, v) in part.items()}
                for part, s in zip(arrays, stamps, strict=True)]
    return Recording(path, complete, builder.metadata, variables, topics, segments,
                     builder.logs, builder.events, builder.commands, builder.messages)


def _from_cache(path: Path, cached: columns.CachedColumns) -> Recording:
    meta = cached.meta
    builder = _Builder()
    for topic, at, body in cached.others:
        builder.other(topic, at, body)
    variables = {m["c_path"]: schema.variable_from_metadata(m) for m in meta["variables"]}
    segments = [{p: Column(t, v, stamps) for p, (t, v) in part.items()}
                for part, stamps in zip(cached.columns, cached.host, strict=True)]
    return Recording(path, True, meta["metadata"], variables, dict(meta["topics"]), segments,
                     builder.logs, builder.events, builder.commands, int(meta["messages"]))
