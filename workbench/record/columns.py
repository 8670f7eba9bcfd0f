"""The columnar cache beside a recording: every sample as arrays, so a long recording opens fast.

The ``mcap`` package's Python reader parses about 30,000-80,000 messages a second, so a
10-minute, 32-channel, 1 kHz recording (19 M one-sample messages) would take minutes to open.
The MCAP file stays the record (one message per sample, which Foxglove and PlotJuggler plot as
they are); beside it, ``run.mcap.columns.npz`` holds the same data as plain arrays: per segment
and variable the target times and values (``float64``; a stream's channels share one time
array), the host-time stamps, and as JSON text the channels, the metadata and every other
message (log, events, commands) exactly as written, which the reader replays through the same
code that reads them from the MCAP file. It is data only (``numpy.load(allow_pickle=False)``)
and keyed by the recording's size, modification time and SHA-256 of its first and last MiB:
a cache that does not match, or that cannot be read, is a miss, and the reader falls back to
the MCAP file (and writes a new cache if the file is complete). ``ColumnSpool`` is how the
writer builds the cache while recording, appending each block to raw files in a spool
directory (RAM stays bounded) and assembling them into the ``.npz`` when the recording closes.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import zipfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from . import schema

CACHE_SUFFIX = ".columns.npz"
CACHE_FORMAT = "workbench-columns/1"
KEY_BYTES = 1 << 20  # hashed at each end of the recording


def cache_path(recording: str | Path) -> Path:
    recording = Path(recording)
    return recording.with_name(recording.name + CACHE_SUFFIX)


def file_key(path: str | Path) -> dict[str, Any]:
    """What a cache must match: the file's size, mtime and a hash of its two ends."""
    stat = os.stat(path)
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        digest.update(handle.read(KEY_BYTES))
        if stat.st_size > KEY_BYTES:
            handle.seek(max(KEY_BYTES, stat.st_size - KEY_BYTES))
            digest.update(handle.read(KEY_BYTES))
    return {"size": stat.st_size, "mtime_ns": stat.st_mtime_ns, "sha256": digest.hexdigest()}


def cache_meta(variables: Iterable[schema.Variable], topics: dict[str, str],
               metadata: dict[str, dict[str, str]], messages: int) -> dict[str, Any]:
    """What a cache holds besides the arrays (written by the reader and by the writer)."""
    return {"variables": [schema.variable_metadata(v) for v in variables],
            "topics": dict(topics), "metadata": metadata, "messages": messages}


class CachedColumns:
    """A cache's contents: ``meta`` (JSON), ``others`` (topic, log_time ns, body) in file
    order, per segment the host stamps, and ``columns[k][path] = (t, v)``."""

    def __init__(self, meta: dict[str, Any], others: list[tuple[str, int, bytes]],
                 host: list[tuple[np.ndarray, np.ndarray]],
                 columns: list[dict[str, tuple[np.ndarray, np.ndarray]]]) -> None:
        self.meta = meta
        self.others = others
        self.host = host
        self.columns = columns


def load_cache(recording: str | Path) -> CachedColumns | None:
    """The cache of ``recording`` if it is there, readable and matches the file; else None."""
    path = cache_path(recording)
    if not path.is_file():
        return None
    try:
        key = file_key(recording)
        with open(path, "rb") as handle, np.load(handle, allow_pickle=False) as npz:
            meta = json.loads(bytes(npz["meta"]).decode())
            if meta.get("format") != CACHE_FORMAT or meta.get("key") != key:
                return None
            others = [(topic, int(at), body.encode()) for topic, at, body in
                      (line.split("\t", 2) for line in
                       bytes(npz["others"]).decode().split("\n") if line)]
            host, columns = [], []
            for k, segment in enumerate(meta["segments"]):
                host.append((npz[f"s{k}/host_t"], npz[f"s{k}/host_s"]))
                times = [npz[f"s{k}/t{j}"] for j in range(segment["times"])]
                columns.append({path: (times[j], npz[f"s{k}/v{i}"])
                                for i, (path, j) in enumerate(segment["paths"])})
    except (OSError, ValueError, KeyError, TypeError, IndexError, zipfile.BadZipFile,
            UnicodeDecodeError, EOFError):
        return None  # a bad or foreign cache is a miss
    return CachedColumns(meta, others, host, columns)


class _Npz:
    """Writes an ``.npz`` one array at a time (what ``numpy.load`` reads), via a temporary
    file moved into place, so a reader never sees half a cache."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.tmp = path.with_name(path.name + ".tmp")
        self.zip = zipfile.ZipFile(self.tmp, "w", zipfile.ZIP_STORED, allowZip64=True)

    def add(self, name: str, array: np.ndarray) -> None:
        with self.zip.open(name + ".npy", "w", force_zip64=True) as out:
            np.lib.format.write_array(out, np.ascontiguousarray(array), allow_pickle=False)

    def finish(self) -> None:
        self.zip.close()
        os.replace(self.tmp, self.path)

    def abandon(self) -> None:
        with contextlib.suppress(OSError):
            self.zip.close()
        with contextlib.suppress(OSError):
            self.tmp.unlink()


def write_cache(recording: Path, meta: dict[str, Any], others: list[tuple[str, int, bytes]],
                segments: Iterator[tuple[tuple[np.ndarray, np.ndarray],
                                         dict[str, tuple[np.ndarray, np.ndarray]]]]) -> None:
    """Write ``recording``'s cache; ``segments`` yields each segment's host stamps and its
    columns (times arrays that are equal are stored once). ``OSError`` if it cannot."""
    npz = _Npz(cache_path(recording))
    try:
        seg_meta = []
        for k, ((host_t, host_s), columns) in enumerate(segments):
            npz.add(f"s{k}/host_t", host_t)
            npz.add(f"s{k}/host_s", host_s)
            stored: list[np.ndarray] = []
            paths = []
            for i, (path, (t, v)) in enumerate(columns.items()):
                j = next((n for n, s in enumerate(stored[-4:], max(0, len(stored) - 4))
                          if len(s) == len(t) and np.array_equal(s, t)), None)
                if j is None:
                    j = len(stored)
                    stored.append(t)
                    npz.add(f"s{k}/t{j}", t)
                npz.add(f"s{k}/v{i}", v)
                paths.append([path, j])
            seg_meta.append({"paths": paths, "times": len(stored)})
        text = "".join(f"{topic}\t{at}\t{body.decode()}\n" for topic, at, body in others)
        npz.add("others", np.frombuffer(text.encode(), dtype=np.uint8))
        full = {**meta, "format": CACHE_FORMAT, "segments": seg_meta,
                "key": file_key(recording)}
        npz.add("meta", np.frombuffer(json.dumps(full).encode(), dtype=np.uint8))
        npz.finish()
    except BaseException:
        npz.abandon()
        raise


class ColumnSpool:
    """The writer's side of the cache: each block appended to raw files as it is written,
    assembled into the cache by ``finish``; see the module docstring. Used by the writer
    thread only. A spool that fails (a full disk) is dropped: the recording does not need it."""

    def __init__(self, recording: Path) -> None:
        self.recording = recording
        self.dir = recording.with_name(f".{recording.name}.spool")
        shutil.rmtree(self.dir, ignore_errors=True)
        self.dir.mkdir()
        self.segment = 0
        self.seen_segment = False
        self.segments: list[list[str]] = [[]]  # paths in first-sample order, per segment
        self._files: dict[tuple[int, str], tuple[Any, Any]] = {}
        self._host = self._open_pair("host", 0)
        self._others = open(self.dir / "others.txt", "wb")  # noqa: SIM115 - kept open
        self.ok = True

    def _open_pair(self, name: str, segment: int) -> tuple[Any, Any]:
        base = self.dir / f"{segment}-{len(self._files) if name != 'host' else 'host'}"
        return open(f"{base}.t", "wb"), open(f"{base}.v", "wb")

    def samples(self, path: str, stamps_ns: list[int], values: np.ndarray) -> None:
        key = (self.segment, path)
        files = self._files.get(key)
        if files is None:
            files = self._files[key] = self._open_pair(path, self.segment)
            self.segments[self.segment].append(path)
        files[0].write((np.array(stamps_ns, dtype=np.float64) / 1e9).tobytes())
        files[1].write(np.asarray(values, dtype=np.float64).tobytes())

    def host(self, stamp_ns: int, host_s: float) -> None:
        self._host[0].write(np.array([stamp_ns / 1e9]).tobytes())
        self._host[1].write(np.array([host_s]).tobytes())

    def other(self, topic: str, at_ns: int, body: bytes, kind: str = "") -> None:
        if kind == "segment":  # the reader's rule: each segment event after the first
            if self.seen_segment:
                self.segment += 1
                self.segments.append([])
                for handle in self._host:
                    handle.close()
                self._host = self._open_pair("host", self.segment)
            self.seen_segment = True
        self._others.write(f"{topic}\t{at_ns}\t".encode() + body + b"\n")

    def _close_files(self) -> None:
        for handle in (self._others, *self._host,
                       *(h for pair in self._files.values() for h in pair)):
            with contextlib.suppress(OSError):
                handle.close()

    def finish(self, meta: dict[str, Any]) -> None:
        """Assemble the cache of the closed recording and drop the spool (best effort: a
        cache that cannot be written is simply not there)."""
        self._close_files()
        try:
            others = [(topic, int(at), body.encode()) for topic, at, body in
                      (line.split("\t", 2) for line in
                       (self.dir / "others.txt").read_text().split("\n") if line)]
            write_cache(self.recording, meta, others, self._segments())
        except (OSError, ValueError):
            pass
        finally:
            self.discard()

    def _segments(self) -> Iterator[tuple[tuple[np.ndarray, np.ndarray],
                                          dict[str, tuple[np.ndarray, np.ndarray]]]]:
        def pair(base: str) -> tuple[np.ndarray, np.ndarray]:
            return (np.fromfile(self.dir / f"{base}.t", dtype=np.float64),
                    np.fromfile(self.dir / f"{base}.v", dtype=np.float64))

        names = {key: Path(files[0].name).stem for key, files in self._files.items()}
        for k, paths in enumerate(self.segments):
            stamps = pair(f"{k}-host")
            order = np.argsort(stamps[0], kind="stable")
            yield ((stamps[0][order], stamps[1][order]),
                   {path: pair(names[(k, path)]) for path in paths})

    def discard(self) -> None:
        self._close_files()
        shutil.rmtree(self.dir, ignore_errors=True)
