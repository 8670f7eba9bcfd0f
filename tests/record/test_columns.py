"""The columnar cache beside a recording reads back exactly what the MCAP file holds.

A recording written by ``RecordingWriter`` gets its cache as it closes; opening it through
the cache gives the same samples, host times, log, events, commands, metadata and message
count as reading the MCAP file itself. A cache that does not match the file (changed, cut,
garbage, from another recording) is a miss and the MCAP file is read; a complete file read
without a cache gets one.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from workbench.record import open_recording
from workbench.record.columns import cache_path, load_cache
from workbench.record.schema import Variable
from workbench.record.tap import RecordingStore
from workbench.record.writer import RecordingWriter


def written(path: Path, seconds: int = 3) -> Path:
    writer = RecordingWriter(path, metadata={"workbench.recording": {"a": "b"}})
    paths = ["a.x", "a.y", "slow"]
    writer.add_variables([Variable("a.x", "float"), Variable("a.y", "int32_t", 1, "mm", 0.1),
                          Variable("slow", "float", 10)])
    store = RecordingStore(writer, {"a.x": 1, "a.y": 1, "slow": 10})
    for p in paths:
        store.add(p, 100_000)
    store.watch_gaps(0.01, streamed=True)
    for segment in range(2):
        writer.event("segment", 0.0, segment=segment)
        for k in range(seconds * 10):
            t = (k * 10 + np.arange(10)) * 0.01
            store.append("a.x", t, np.sin(t) + segment)
            store.append("a.y", t, np.round(t * 100))
            if k % 2 == 0:  # a gap in the slow stream now and then
                store.append("slow", t[:1], np.array([np.nan if k == 4 else k]))
        writer.log(1, "hello\tworld\nline two", 0.05, 5)
        writer.command("walk", None, args={"vx": 0.1}, result=[0.1, 0, 0])
    writer.metadata("workbench.parameters", {"p": '{"value": 1}'})
    writer.close()
    return path


def same(a: object, b: object) -> None:
    assert a.complete == b.complete and a.messages == b.messages
    assert a.metadata == b.metadata and a.variables == b.variables and a.topics == b.topics
    assert a.logs == b.logs and a.events == b.events and a.commands == b.commands
    assert len(a.segments) == len(b.segments)
    for sa, sb in zip(a.segments, b.segments, strict=True):
        assert list(sa) == list(sb)
        for path in sa:
            np.testing.assert_array_equal(sa[path].t, sb[path].t)
            np.testing.assert_array_equal(sa[path].v, sb[path].v)
            np.testing.assert_array_equal(sa[path].host, sb[path].host)


def test_the_cache_the_writer_leaves_reads_as_the_mcap_file(tmp_path: Path) -> None:
    path = written(tmp_path / "r.mcap")
    assert cache_path(path).is_file()
    assert not any(p.name.endswith(".spool") for p in tmp_path.iterdir())
    assert load_cache(path) is not None
    cached, direct = open_recording(path), open_recording(path, cache=False)
    same(cached, direct)
    assert len(direct.segments) == 2 and direct.parameters == {"p": 1}
    assert direct.logs[0].text == "hello\tworld\nline two"
    # A stream's channels share one time array in the cache.
    assert cached.segments[0]["a.x"].t is cached.segments[0]["a.y"].t


def test_a_cache_that_does_not_match_is_a_miss(tmp_path: Path) -> None:
    path = written(tmp_path / "r.mcap")
    other = written(tmp_path / "o.mcap", seconds=2)
    cache = cache_path(path)
    good = cache.read_bytes()
    os.utime(path, ns=(1, 1))  # touched: another mtime
    assert load_cache(path) is None
    cache.write_bytes(good[: len(good) // 2])  # cut short
    assert load_cache(path) is None
    cache.write_bytes(b"PK\x03\x04 not a zip")
    assert load_cache(path) is None
    shutil.copy(cache_path(other), cache)  # another recording's
    assert load_cache(path) is None
    # A miss reads the MCAP file, and a complete file read so gets its cache back.
    cache.unlink()
    same(open_recording(path), open_recording(path, cache=False))
    assert load_cache(path) is not None


def test_a_cut_file_is_read_from_mcap_and_gets_no_cache(tmp_path: Path) -> None:
    path = written(tmp_path / "r.mcap")
    part = tmp_path / "part.mcap"
    part.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    rec = open_recording(part)
    assert not rec.complete and not cache_path(part).exists()
