"""``RecordingWriter`` and its reader without a target: values, gaps, topics, torn files, full disk.

Blocks are fed the way an acquisition feeds them (through ``RecordingStore``), then the file
is read back. A file cut at any byte reads up to its last whole record; a file whose disk
fills up (the file object raises ENOSPC past a size) keeps everything flushed before, ends
the recording with a message saying so, and still reads.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader

from workbench.record import NotARecording, RecordingError, open_recording
from workbench.record.schema import Variable, topic_of, unique_topics
from workbench.record.tap import RecordingStore
from workbench.record.writer import RecordingWriter, _File

PERIOD = 0.01


def fed(writer: RecordingWriter, paths: list[str], divider: int = 1) -> RecordingStore:
    writer.add_variables([Variable(p, "float", divider, "rad", 0.5) for p in paths])
    store = RecordingStore(writer, dict.fromkeys(paths, divider))
    for p in paths:
        store.add(p, 10_000)
    store.watch_gaps(PERIOD, streamed=True)
    return store


def block(first_cycle: int, n: int, divider: int = 1) -> np.ndarray:
    return (first_cycle + divider * np.arange(n)) * PERIOD


def test_values_times_and_units_read_back_exactly(tmp_path: Path) -> None:
    writer = RecordingWriter(tmp_path / "r.mcap", metadata={"workbench.recording": {"a": "b"}})
    store = fed(writer, ["x.y", "arr[2].z"])
    values = np.array([1.5, -0.0, np.nan, np.inf, -np.inf, 1e-300, 123456789.125, 1 / 3])
    store.append("x.y", block(100, len(values)), values)
    store.append("arr[2].z", block(100, 3), np.array([1.0, 2.0, 3.0]))
    writer.event("mark", 1.0, note=float("nan"))
    writer.close()
    rec = open_recording(tmp_path / "r.mcap")
    assert rec.complete and rec.metadata["workbench.recording"] == {"a": "b"}
    t, v = rec.column("x.y", 0)
    np.testing.assert_array_equal(v, values)  # NaN and infinities too
    np.testing.assert_allclose(t, block(100, len(values)), rtol=0, atol=1e-9)
    assert rec.variables["arr[2].z"] == Variable("arr[2].z", "float", 1, "rad", 0.5)
    assert rec.topics == {"x.y": "/x/y", "arr[2].z": "/arr/2/z"}
    assert [(e.kind, e.fields["note"]) for e in rec.events] == [("mark", "nan")]
    host = rec.segments[0]["x.y"].host
    assert np.all(np.isfinite(host)) and abs(host[0] - time.time()) < 60  # arrival, Unix s
    store2 = rec.store(0)
    assert store2.count("x.y") == len(values) and store2.value_at("arr[2].z", 1.015) == 2.0


def test_a_sequence_gap_is_one_event_per_stream(tmp_path: Path) -> None:
    writer = RecordingWriter(tmp_path / "g.mcap")
    store = fed(writer, ["a", "b"], divider=2)
    for p in ("a", "b"):  # both channels of one stream see the same gap
        store.append(p, block(0, 5, 2), np.zeros(5))
        store.append(p, block(18, 5, 2), np.ones(5))  # cycles 10..16 never came: 4 samples
    writer.close()
    rec = open_recording(tmp_path / "g.mcap")
    gaps = [e for e in rec.events if e.kind == "samples_lost"]
    assert store.lost == 4 and len(gaps) == 1
    assert gaps[0].fields["count"] == 4 and gaps[0].fields["divider"] == 2
    assert gaps[0].fields["after_s"] == pytest.approx(0.08)
    assert gaps[0].fields["before_s"] == pytest.approx(0.18)


def test_segments_split_at_each_connection(tmp_path: Path) -> None:
    writer = RecordingWriter(tmp_path / "s.mcap")
    store = fed(writer, ["a"])
    writer.event("segment", 0.0, segment=0)
    store.append("a", block(500, 10), np.arange(10.0))
    writer.event("link_lost", None, segment=0, text="gone")
    writer.event("segment", 0.0, segment=1)
    store2 = RecordingStore(writer, {"a": 1}, segment=1)
    store2.add("a", 100)
    store2.append("a", block(3, 4), np.arange(4.0))  # a restarted firmware: time anew
    writer.close()
    rec = open_recording(tmp_path / "s.mcap")
    assert len(rec.segments) == 2
    assert len(rec.column("a", 0)[0]) == 10 and len(rec.column("a", 1)[0]) == 4
    lost = next(e for e in rec.events if e.kind == "link_lost")
    assert lost.segment == 0 and lost.target_s == pytest.approx(5.09)


def test_topics_are_levels_of_the_c_path_and_never_collide() -> None:
    assert topic_of("g_robot.legs[1].pid[0].kd") == "/g_robot/legs/1/pid/0/kd"
    assert topic_of("p->x") == "/p/x"
    topics = unique_topics(["a.b", "a[0]", "workbench.log"], used=["/a/b"])
    assert topics == {"a.b": "/a/b_2", "a[0]": "/a/0", "workbench.log": "/workbench/log_2"}


def test_commands_have_their_own_channel(tmp_path: Path) -> None:
    writer = RecordingWriter(tmp_path / "c.mcap")
    writer.command("write", 2.5, args={"path": "balance.enable", "value": "0"}, result=0)
    writer.close()
    rec = open_recording(tmp_path / "c.mcap")
    assert [(c.kind, c.target_s, c.fields["result"]) for c in rec.commands] == [("write", 2.5, 0)]


def test_a_file_cut_anywhere_reads_up_to_its_last_whole_chunk(tmp_path: Path) -> None:
    path = tmp_path / "full.mcap"
    writer = RecordingWriter(path, chunk_bytes=2000)
    store = fed(writer, ["v"])
    store.append("v", block(0, 2000), np.arange(2000.0))
    writer.close()
    data = path.read_bytes()
    counts = []
    for cut in (len(data) // 4, len(data) // 2, 3 * len(data) // 4, len(data) - 30):
        part = tmp_path / f"cut{cut}.mcap"
        part.write_bytes(data[:cut])
        rec = open_recording(part)
        assert not rec.complete
        _, v = rec.column("v", 0)
        np.testing.assert_array_equal(v, np.arange(len(v)))  # a prefix, nothing invented
        # mcap's own reader, scanning without a summary, sees the same messages.
        seen = 0
        with open(part, "rb") as handle:
            try:
                for _ in NonSeekingReader(handle).iter_messages(log_time_order=False):
                    seen += 1
            except (McapError, struct.error):
                pass  # the torn tail: mcap's reader stops there, as ours does
        assert seen == rec.messages
        counts.append(len(v))
    assert counts == sorted(counts) and counts[-1] > counts[0] > 0


class _FillingFile(_File):
    """A file on a disk with room for ``room`` bytes: a write past that raises ENOSPC."""

    room = 0

    def _write(self, view: memoryview) -> int:
        if self.offset + len(view) > self.room:
            left = self.room - self.offset
            if left > 0:
                return os.write(self.fd, view[:left])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return os.write(self.fd, view)


def test_a_full_disk_stops_the_recording_and_keeps_what_was_written(tmp_path: Path) -> None:
    path = tmp_path / "disk.mcap"
    _FillingFile.room = 6000
    writer = RecordingWriter(path, flush_s=3600, opener=_FillingFile)
    store = fed(writer, ["v"])
    k = 0
    while not writer.failed and k < 200:
        store.append("v", block(100 * k, 100), np.full(100, float(k)))
        writer.sync()
        k += 1
    assert writer.failed and k < 200
    kept = writer.flushed_target_s
    with pytest.raises(RecordingError) as err:
        writer.close()
    assert "No space left on device" in str(err.value) and "recording stopped" in str(err.value)
    assert f"{kept:.3f} s" in str(err.value)
    assert path.stat().st_size <= 6000
    rec = open_recording(path)
    t, v = rec.column("v", 0)
    # Every block flushed before the disk filled is there, whole.
    assert len(t) % 100 == 0 and len(t) >= 100 and t[-1] == pytest.approx(kept)
    np.testing.assert_array_equal(v, np.repeat(np.arange(len(t) // 100), 100).astype(float))
    assert store.append("v", block(100 * k, 5), np.zeros(5))  # the plots go on regardless


def test_not_a_recording(tmp_path: Path) -> None:
    (tmp_path / "x.mcap").write_bytes(b"hello, world, not mcap")
    with pytest.raises(NotARecording):
        open_recording(tmp_path / "x.mcap")
    shutil.copy(__file__, tmp_path / "y.mcap")
    with pytest.raises(NotARecording):
        open_recording(tmp_path / "y.mcap")


class _StuckFile(_File):
    """A file whose writes hang while ``gate`` is closed (a disk that stopped answering)."""

    gate = threading.Event()
    stuck = False

    def _write(self, view: memoryview) -> int:
        if _StuckFile.stuck:
            _StuckFile.gate.wait(30)
        return os.write(self.fd, view)


def test_samples_faster_than_the_writer_are_counted_and_said(tmp_path: Path) -> None:
    path = tmp_path / "slow.mcap"
    writer = RecordingWriter(path, opener=_StuckFile, queue_max=3)
    store = fed(writer, ["v"])
    assert writer.sync()
    _StuckFile.stuck = True
    try:
        store.append("v", block(0, 10), np.zeros(10))
        assert not writer.sync(timeout=0.2)  # the writer thread hangs in the file's write
        for k in range(1, 11):
            store.append("v", block(10 * k, 10), np.zeros(10))
    finally:
        _StuckFile.stuck = False
        _StuckFile.gate.set()
    stats = writer.close()
    assert stats.dropped == 70 and stats.samples == 40  # 3 blocks queued behind the first
    rec = open_recording(path)
    said = [e for e in rec.events if e.kind == "samples_not_written"]
    assert len(said) == 1 and said[0].fields["count"] == stats.dropped
    assert len(rec.column("v", 0)[0]) == stats.samples


def _foxglove_reads(schema: dict, where: str) -> None:
    """The subset of JSON Schema that Foxglove's reader (``parseJsonSchema`` of its MCAP
    support) turns into datatypes; anything else makes it refuse the channel."""
    assert schema.get("type") == "object", where
    assert isinstance(schema.get("properties"), dict), where
    for name, field in schema["properties"].items():
        at = f"{where}.{name}"
        kind = field.get("type")
        if kind == "object":
            _foxglove_reads(field, at)
        elif kind == "array":
            item = field["items"]
            if item.get("type") == "object":
                _foxglove_reads(item, at)
            else:
                assert item.get("type") in ("boolean", "string", "number", "integer"), at
        else:
            assert kind in ("boolean", "string", "number", "integer"), at
            assert field.get("contentEncoding") in (None, "base64"), at


def test_every_schema_is_one_foxglove_reads_without_plugins(tmp_path: Path) -> None:
    writer = RecordingWriter(tmp_path / "fox.mcap")
    store = fed(writer, ["a.b"])
    store.append("a.b", block(0, 3), np.array([1.0, np.nan, 2.0]))
    writer.log(1, "hello", 0.01, 1)
    writer.event("segment", 0.0, segment=0)
    writer.command("param_set", 0.02, args={"name": "x", "value": 1.5}, result=1.5)
    writer.close()
    with open(tmp_path / "fox.mcap", "rb") as handle:
        summary = make_reader(handle).get_summary()
    assert summary is not None and len(summary.schemas) == 5
    for sch in summary.schemas.values():
        assert sch.encoding == "jsonschema"
        _foxglove_reads(json.loads(sch.data), sch.name)
    names = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}
    assert names["/workbench/log"] == "foxglove.Log"  # Foxglove's Log panel shows it
    rec = open_recording(tmp_path / "fox.mcap")
    assert rec.commands[0].fields == {"args": {"name": "x", "value": 1.5}, "result": 1.5,
                                      "error": ""}
    assert [(line.level, line.text, line.target_s) for line in rec.logs] == \
        [("INFO", "hello", 0.01)]
