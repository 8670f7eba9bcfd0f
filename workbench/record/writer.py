"""``RecordingWriter``: samples, log lines, events and commands into an MCAP file as they come.

Callers on any thread (the link's reader thread, a poll thread, the capture's loop) hand
blocks to ``samples``, ``log``, ``event`` and ``command``; those only queue them. One writer
thread of its own encodes them (``workbench.record.schema``) and feeds the ``mcap`` package's
``Writer``, which compresses them into zstd chunks; every ``FLUSH_S`` the chunk in progress is
closed and written out, so RAM holds at most about one chunk and a process killed at any moment
leaves a file that reads (by scanning, without the summary) up to its last flushed chunk. The
file is written unbuffered through ``_File``, which knows the offset of the last complete
flush: when the disk is full (any ``OSError``), the writer cuts the file back to that offset,
keeps everything flushed before, stops recording and says why in ``error``; ``close`` then
raises ``RecordingError`` with that message. ``close`` of a healthy recording writes MCAP's
summary (chunk indexes, statistics), which lets readers seek.
"""

from __future__ import annotations

import contextlib
import os
import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import CompressionType, Writer

import workbench

from . import columns, schema
from .columns import ColumnSpool
from .schema import Variable

FLUSH_S = 0.5  # the most a crash can take: the chunk in progress
CHUNK_BYTES = 1 << 20
QUEUE_MAX = 20_000  # blocks waiting for the writer thread (seconds of them); more are dropped


class RecordingError(Exception):
    """The recording stopped (a full disk, a file that cannot be written); says why."""


class _File:
    """An unbuffered file that knows the offset of its last complete flush (see module)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self.offset = 0
        self.good = 0  # every byte before this is part of a complete flush

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        while view:
            n = self._write(view)
            self.offset += n
            view = view[n:]
        return len(data)

    def _write(self, view: memoryview) -> int:
        return os.write(self.fd, view)

    def tell(self) -> int:
        return self.offset

    def flush(self) -> None:
        self.good = self.offset

    def cut_back(self) -> None:
        """Drop a partly written tail (truncating needs no free space)."""
        with contextlib.suppress(OSError):
            os.ftruncate(self.fd, self.good)
        self.offset = self.good

    def close(self, sync: bool) -> None:
        try:
            if sync:
                os.fsync(self.fd)
        finally:
            os.close(self.fd)


@dataclass
class WriterStats:
    messages: int = 0
    samples: int = 0
    dropped: int = 0  # samples that came faster than the writer thread could take them
    bytes_written: int = 0


_STOP = object()


class RecordingWriter:
    """Writes one recording; see the module docstring. Thread-safe."""

    def __init__(self, path: str | Path, *, metadata: dict[str, dict[str, str]] | None = None,
                 chunk_bytes: int = CHUNK_BYTES, flush_s: float = FLUSH_S,
                 opener: Callable[[Path], _File] = _File, queue_max: int = QUEUE_MAX,
                 cache: bool = True) -> None:
        self.path = Path(path)
        self.flush_s = flush_s
        self.stats = WriterStats()
        self.error: str | None = None
        self.last_target_s = 0.0  # latest sample time written, for events without one
        self.flushed_target_s = 0.0  # ... and the latest one on disk
        self._file = opener(self.path)
        self._mcap = Writer(self._file, chunk_size=chunk_bytes,  # type: ignore[arg-type]
                            compression=CompressionType.ZSTD)
        self._queue: queue.Queue[Any] = queue.Queue(queue_max)
        self._channels: dict[str, int] = {}  # path or topic -> channel id
        self._topics: dict[str, str] = {}
        self._closed = False
        self._host_stamped = -1  # target time (ns) of the last block given a host time
        self._metadata = dict(metadata or {})
        self._variables: list[Variable] = []
        self._spool: ColumnSpool | None = None
        if cache:  # the columnar cache, built as the recording grows (see columns)
            with contextlib.suppress(OSError):
                self._spool = ColumnSpool(self.path)
        try:
            self._mcap.start(schema.PROFILE, f"firmware-workbench {workbench.__version__}")
            for name, data in (metadata or {}).items():
                self._mcap.add_metadata(name, data)
            self._own_channels()
            self._flush()
        except OSError as exc:
            self._fail(exc)
        self._thread = threading.Thread(target=self._run, name="recording-writer", daemon=True)
        self._thread.start()

    # ----- feeding (any thread) -----
    @property
    def failed(self) -> bool:
        return self.error is not None

    def add_variables(self, variables: Sequence[Variable]) -> None:
        """Channels for these variables (those already recorded are kept as they are)."""
        self._put(("vars", list(variables)))

    def samples(self, path: str, times_s: np.ndarray, values: np.ndarray,
                host_ns: int | None = None) -> None:
        """A block of one variable's samples, all received at ``host_ns`` (now if None)."""
        if len(times_s):
            stamp = time.time_ns() if host_ns is None else host_ns
            self._put(("samples", path, np.array(times_s), np.array(values), stamp),
                      len(times_s))

    def log(self, level: int, text: str, target_s: float, cycle: int | None = None,
            host_ns: int | None = None) -> None:
        self._put(("log", int(level), text, target_s, cycle, host_ns or time.time_ns()))

    def event(self, kind: str, target_s: float | None = None, **fields: Any) -> None:
        """An event at ``target_s`` (None: at the newest sample written so far)."""
        self._put(("json", schema.EVENT_TOPIC, target_s, {"kind": kind, **fields},
                   time.time_ns()))

    def command(self, command: str, target_s: float | None = None, *,
                args: dict[str, Any] | None = None, result: Any = None, error: str = "") -> None:
        """A command sent to the target (a write, a parameter set, a motion command), with
        its arguments, what came back and why it failed, if it did."""
        self._put(("command", target_s, command, args, result, error, time.time_ns()))

    def metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record written now (one of the same name before is replaced when read:
        the parameters, say, once they have been read from the target)."""
        self._put(("meta", name, dict(data)))

    def sync(self, timeout: float = 10.0) -> bool:
        """Flush everything handed over so far to the file; False if the writer did not get
        to it within ``timeout`` (or the recording has failed)."""
        done = threading.Event()
        self._put(("sync", done))
        return done.wait(timeout) and not self.failed

    def _put(self, item: tuple[Any, ...], samples: int = 0) -> None:
        if self._closed or self.failed:
            return  # the failure (or the close) says what is missing
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            self.stats.dropped += samples

    def close(self) -> WriterStats:
        """Write what is queued and the summary; ``RecordingError`` if the recording failed
        (the file then holds everything up to the last flush)."""
        if not self._closed:
            self._closed = True
            self._queue.put(_STOP)
            self._thread.join()
            sync = not self.failed
            if sync:
                try:
                    if self.stats.dropped:  # the writer fell behind: say so in the file
                        self._write(("json", schema.EVENT_TOPIC, None, {
                            "kind": "samples_not_written", "count": self.stats.dropped,
                            "text": f"{self.stats.dropped} sample(s) arrived faster than "
                                    "they could be written and were dropped"},
                            time.time_ns()))
                    self._mcap.finish()
                    self._flush()
                except OSError as exc:
                    self._fail(exc)
            self.stats.bytes_written = self._file.good
            try:
                self._file.close(sync=not self.failed)
            except OSError as exc:  # the last sync to disk failed: the data may not be there
                self.error = self.error or f"{self.path}: {exc.strerror or exc}"
            if self._spool is not None:
                if self.failed:
                    self._spool.discard()
                else:
                    self._spool.finish(columns.cache_meta(
                        self._variables, self._topics, self._metadata, self.stats.messages))
                self._spool = None
        if self.error is not None:
            raise RecordingError(self.error)
        return self.stats

    # ----- the writer thread -----
    def _run(self) -> None:
        last_flush = time.monotonic()
        while True:
            try:
                item = self._queue.get(timeout=self.flush_s)
            except queue.Empty:
                item = None
            if item is _STOP:
                return
            if self.failed:
                if item is not None and item[0] == "sync":
                    item[1].set()
                continue
            syncing = item is not None and item[0] == "sync"
            try:
                if item is not None and not syncing:
                    self._write(item)
                if syncing or time.monotonic() - last_flush >= self.flush_s:
                    self._flush()
                    last_flush = time.monotonic()
            except OSError as exc:
                self._fail(exc)
            finally:
                if syncing:
                    item[1].set()

    def _flush(self) -> None:
        self._mcap.flush()  # closes the chunk in progress and flushes the file
        self.stats.bytes_written = self._file.good
        self.flushed_target_s = self.last_target_s

    def _fail(self, exc: OSError) -> None:
        self._file.cut_back()
        reason = exc.strerror or str(exc)
        self.error = (f"{self.path}: {reason}; recording stopped, the file keeps everything "
                      f"up to {self.flushed_target_s:.3f} s target time ({self._file.good} bytes)")

    def _write(self, item: tuple[Any, ...]) -> None:
        kind = item[0]
        if kind == "samples":
            _, path, times, values, host_ns = item
            channel = self._channels.get(path)
            if channel is None:
                self.stats.dropped += len(times)
                return
            add = self._mcap.add_message
            stamps = schema.times_ns(times)
            for log_ns, body in zip(stamps, schema.sample_bodies(values), strict=True):
                add(channel, log_ns, body, log_ns)
            self.stats.samples += len(times)
            self.stats.messages += len(times)
            self.last_target_s = float(times[-1])
            self._spooled(lambda s: s.samples(path, stamps, values))
            if stamps[-1] != self._host_stamped:  # once per block, not per channel of it
                self._host_stamped = stamps[-1]
                add(self._channels[schema.HOST_TIME_TOPIC], stamps[-1],
                    b'{"host_unix_s":%s}' % repr(host_ns / 1e9).encode(), stamps[-1])
                self.stats.messages += 1
                self._spooled(lambda s: s.host(stamps[-1], host_ns / 1e9))
        elif kind == "log":
            _, level, text, target_s, cycle, host_ns = item
            at_ns = schema.time_ns(target_s)
            body = schema.log_body(level, cycle, text, target_s, host_ns)
            self._mcap.add_message(self._channels[schema.LOG_TOPIC], at_ns, body, at_ns)
            self.stats.messages += 1
            self._spooled(lambda s: s.other(schema.LOG_TOPIC, at_ns, body))
        elif kind == "json":
            _, topic, target_s, fields, host_ns = item
            at_ns = schema.time_ns(self.last_target_s if target_s is None else target_s)
            body = schema.json_body({**fields, "host_unix_s": host_ns / 1e9})
            self._mcap.add_message(self._channels[topic], at_ns, body, at_ns)
            self.stats.messages += 1
            event = str(fields.get("kind", "")) if topic == schema.EVENT_TOPIC else ""
            self._spooled(lambda s: s.other(topic, at_ns, body, event))
        elif kind == "command":
            _, target_s, command, args, result, error, host_ns = item
            at_ns = schema.time_ns(self.last_target_s if target_s is None else target_s)
            body = schema.command_body(command, args, result, error, host_ns)
            self._mcap.add_message(self._channels[schema.COMMAND_TOPIC], at_ns, body, at_ns)
            self.stats.messages += 1
            self._spooled(lambda s: s.other(schema.COMMAND_TOPIC, at_ns, body))
        elif kind == "vars":
            self._register(item[1])
        elif kind == "meta":
            self._mcap.add_metadata(item[1], item[2])
            self._metadata[item[1]] = item[2]

    def _spooled(self, call: Callable[[ColumnSpool], None]) -> None:
        """Feed the cache's spool; one that fails (a full disk) is dropped, not the file."""
        if self._spool is None:
            return
        try:
            call(self._spool)
        except OSError:
            self._spool.discard()
            self._spool = None

    def _own_channels(self) -> None:
        for topic, name, data in ((schema.LOG_TOPIC, "foxglove.Log", schema.LOG_SCHEMA),
                                  (schema.EVENT_TOPIC, "workbench.Event", schema.EVENT_SCHEMA),
                                  (schema.COMMAND_TOPIC, "workbench.Command",
                                   schema.COMMAND_SCHEMA),
                                  (schema.HOST_TIME_TOPIC, "workbench.HostTime",
                                   schema.HOST_TIME_SCHEMA)):
            sid = self._mcap.register_schema(name, schema.SCHEMA_ENCODING, data)
            self._channels[topic] = self._mcap.register_channel(
                topic, schema.MESSAGE_ENCODING, sid, {"workbench": topic.rsplit("/", 1)[1]})

    def _register(self, variables: list[Variable]) -> None:
        new = [v for v in variables if v.path not in self._channels]
        topics = schema.unique_topics([v.path for v in new], self._topics.values())
        for var in new:
            topic = topics[var.path]
            sid = self._mcap.register_schema(f"workbench.Variable {var.path} ({var.c_type})",
                                             schema.SCHEMA_ENCODING,
                                             schema.variable_schema(var))
            self._channels[var.path] = self._mcap.register_channel(
                topic, schema.MESSAGE_ENCODING, sid, schema.variable_metadata(var))
            self._topics[var.path] = topic
            self._variables.append(var)
