"""The window's recorder without Qt: the plots' samples while the robot walks, the commands,
the log, the watch list, the metadata, and a disk that fills up.

A ``Connection`` to ``sim://`` acquires the plots into a ``TappedStore`` (as the window's
plots do) with rings large enough to keep everything; a ``LiveRecorder`` records while the
robot walks and is pushed; the file, reopened with the headless reader, holds exactly the
samples the plots received, the commands sent, and the firmware's log lines.
"""

from __future__ import annotations

import errno
from pathlib import Path

import numpy as np
import pytest
from connection_support import result_of

from workbench.acquire.acquisition import ChannelSpec
from workbench.model.commands import PushSpec
from workbench.model.link_worker import LinkSettings, LinkState
from workbench.model.recorder import WATCH_DIVIDER, LiveRecorder
from workbench.model.records import LogLevel
from workbench.model.watch import WatchEntry
from workbench.record import RecordingError, open_recording
from workbench.record.tap import TappedStore

PATHS = ["sched_stats.cycle_counter", "motion_targets[3]", "attitude_state.pitch"]


def connected(connection, sim_url: str):
    link, events = connection
    link.connect(LinkSettings(sim_url))
    events.wait_state(LinkState.CONNECTED)
    return link, events


def test_a_walk_recorded_from_the_plots_equals_what_they_received(
        connection, sim_url: str, tmp_path: Path) -> None:
    link, events = connected(connection, sim_url)
    store = TappedStore()
    specs = [ChannelSpec(PATHS[0]), ChannelSpec(PATHS[1]), ChannelSpec(PATHS[2], 2)]
    assert result_of(link.configure_plots, store, specs, 120.0) == "stream"
    events.wait_for(lambda: store.count(PATHS[0]) > 20)
    recorder = LiveRecorder(link, store, tmp_path / "walk.mcap",
                            dividers=lambda: {s.path: s.divider for s in specs}, log=link.log)
    recorder.start()
    before = {p: store.total(p) for p in PATHS}  # what the plots had before Record
    result_of(link.set_log_level, LogLevel.DEBUG)
    result_of(link.walk, 0.15, 0.0, 0.0)
    events.wait_for(lambda: recorder.samples > 600, timeout=40)
    result_of(link.push, PushSpec(0.0, 2.0, 0.1))
    result_of(link.set_param, "core.led_blink_ms", 250)
    result_of(link.stop_motion)
    events.wait_for(lambda: recorder.samples > 1200, timeout=40)
    recorder.watch_read([WatchEntry("fw_led_on", value=1), WatchEntry(PATHS[0], value=5),
                         WatchEntry("motion_state_name", value="walk")])
    assert recorder.poll() is None
    events.wait_for(lambda: any("led_blink_ms" in e.text for e in link.log.entries()))
    at_stop = {p: store.total(p) for p in PATHS}  # every one of these was handed over
    stats = recorder.stop()
    link.stop_plots()
    assert stats.dropped == 0 and recorder.bytes_written == 0  # closed: nothing more

    rec = open_recording(tmp_path / "walk.mcap")
    assert rec.complete and len(rec.segments) == 1
    for path in PATHS:
        t_live, v_live = store.view(path)
        skip = before[path] - (store.total(path) - store.count(path))
        t, v = rec.column(path, 0)
        assert len(t) > 100
        # Every sample the plots received after Record, in order, nothing missing or added.
        np.testing.assert_array_equal(v, v_live[skip:skip + len(v)])
        np.testing.assert_allclose(t, t_live[skip:skip + len(t)], rtol=0, atol=1e-9)
        assert len(t) >= at_stop[path] - before[path]
    assert rec.variables[PATHS[2]].divider == 2 and rec.variables[PATHS[1]].c_type == "float"
    moving = rec.column(PATHS[1], 0)[1]
    assert np.ptp(moving) > 0, "the joint target moved: the robot walked"
    counter_t, counter_v = rec.column(PATHS[0], 0)
    np.testing.assert_allclose(counter_t, counter_v * 0.01, rtol=0, atol=1e-9)
    kinds = [c.kind for c in rec.commands]
    sent = ["walk", "push", "param_set", "stop_motion"]
    assert [k for k in kinds if k in sent] == sent
    push = next(c for c in rec.commands if c.kind == "push")
    assert push.fields["args"]["strength_ns"] == 2.0 and push.fields["error"] == ""
    assert counter_t[0] <= push.target_s <= counter_t[-1]
    assert any("core.led_blink_ms" in line.text for line in rec.logs)
    # The watch list: numbers it read, not the plotted path, not text.
    assert rec.variables["fw_led_on"].divider == WATCH_DIVIDER
    assert PATHS[0] in rec.variables and "motion_state_name" not in rec.variables
    assert rec.column("fw_led_on", 0)[1].tolist() == [1.0]
    meta = rec.metadata["workbench.recording"]
    assert meta["url"] == sim_url and len(meta["elf_sha256"]) == 64
    assert rec.parameters["core.led_blink_ms"] != 250  # as they were at the start
    assert rec.events[0].kind == "segment"
    assert not [e for e in rec.events if e.kind == "samples_lost"]


def test_a_full_disk_stops_the_recording_with_a_message(connection, sim_url: str,
                                                        tmp_path: Path, monkeypatch) -> None:
    from workbench.record import writer as writer_module

    link, events = connected(connection, sim_url)
    store = TappedStore()
    result_of(link.configure_plots, store, [ChannelSpec(PATHS[0])], 10.0)

    class Small(writer_module._File):
        def _write(self, view: memoryview) -> int:
            if self.offset + len(view) > 30_000:
                raise OSError(errno.ENOSPC, "No space left on device")
            return super()._write(view)

    original = writer_module.RecordingWriter.__init__

    def small_writer(self, path, **kw):  # type: ignore[no-untyped-def]
        original(self, path, opener=Small, flush_s=0.05, **kw)

    monkeypatch.setattr(writer_module.RecordingWriter, "__init__", small_writer)
    recorder = LiveRecorder(link, store, tmp_path / "full.mcap")
    recorder.start()
    monkeypatch.undo()
    events.wait_for(lambda: recorder.poll() is not None, timeout=60)
    assert "No space left on device" in recorder.poll()
    with pytest.raises(RecordingError, match="recording stopped"):
        recorder.stop()
    rec = open_recording(tmp_path / "full.mcap")
    assert len(rec.column(PATHS[0], 0)[0]) > 0
