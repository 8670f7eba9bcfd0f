"""A recording of the walking simulated robot reads back equal to what was acquired live.

The capture runs in process, as the window will: an ``Acquisition`` streams the robot's joint
targets and cycle counter into a ``RecordingStore`` while the robot walks, so the same blocks
reach the plots' rings and the MCAP file; the file is then read back by the workbench's reader
(every sample equal, target times to the nanosecond) and by the ``mcap`` package's own reader,
which must account for every message the writer's statistics count.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from wait_support import wait_for

from firmware_bridge.humanoid import HumanoidMotion
from workbench.acquire.acquisition import Acquisition, ChannelSpec
from workbench.cli.cmd_capture import expand
from workbench.cli.cmd_read import open_session
from workbench.record import open_recording
from workbench.record.metadata import recording_metadata
from workbench.record.schema import EVENT_TOPIC, LOG_TOPIC, Variable
from workbench.record.tap import LogTap, RecordingStore
from workbench.record.writer import RecordingWriter


def test_a_walk_recorded_from_sim_reads_back_equal_to_the_live_samples(
        sim_url: str, tmp_path: Path) -> None:
    args = argparse.Namespace(url=sim_url, timeout=1.0, map_path=None, elf=None, force=False)
    target, session = open_session(args)
    out = tmp_path / "walk.mcap"
    with target:
        paths = ["sched_stats.cycle_counter", *expand(session, ["motion_targets"])[1:7]]
        writer = RecordingWriter(out, metadata=recording_metadata(session, sim_url, "stream"))
        writer.add_variables([Variable(p, session.resolve(p).type.spell()) for p in paths])
        store = RecordingStore(writer, dict.fromkeys(paths, 1))
        acquisition = Acquisition(session, store, history_s=60, mode="stream")
        store.watch_gaps(acquisition.cycle_period_s, streamed=True)
        writer.event("segment", 0.0, segment=0)
        tap = LogTap(target, writer, acquisition.cycle_period_s)
        target.log.set_level("debug")
        acquisition.reconfigure([ChannelSpec(p) for p in paths])
        wait_for(lambda: store.count(paths[0]) >= 50, "samples while standing", 20)
        writer.command("walk", None, args={"vx": 0.15})
        motion = HumanoidMotion(target)
        motion.walk(0.15)
        wait_for(lambda: store.count(paths[0]) >= 300, "samples while walking", 30)
        motion.stop()
        # A parameter set makes the firmware log (at debug): the log is recorded too.
        writer.command("param_set", None, args={"name": "core.led_blink_ms", "value": 250})
        target.params.set("core.led_blink_ms", 250)
        wait_for(lambda: tap.lines >= 1, "the firmware's log line", 10)
        acquisition.stop()
        tap.stop()
        stats = writer.close()
    live = {p: store.view(p) for p in paths}
    assert all(len(t) >= 300 for t, _ in live.values())
    moving = live[paths[1]][1]
    assert np.ptp(moving) > 0, "the joint targets moved: the robot walked"

    recording = open_recording(out)
    assert recording.complete
    assert list(recording.variables) == paths
    assert len(recording.segments) == 1
    for path, (t, v) in live.items():
        rt, rv = recording.column(path, 0)
        np.testing.assert_array_equal(rv, v)
        np.testing.assert_allclose(rt, t, rtol=0, atol=1e-9)
    host = recording.segments[0][paths[0]].host
    assert np.all(np.isfinite(host)) and np.all(np.diff(host) >= 0)
    target_span = live[paths[0]][0][-1] - live[paths[0]][0][0]
    # In real time the host's clock runs with the target's (slower if the sim lags, never ahead)
    assert target_span - 0.2 <= host[-1] - host[0] <= target_span + 30
    counter_t, counter_v = recording.column("sched_stats.cycle_counter", 0)
    np.testing.assert_allclose(counter_t, counter_v * 0.01, rtol=0, atol=1e-9)
    assert [c.kind for c in recording.commands] == ["walk", "param_set"]
    assert any("core.led_blink_ms changed" in line.text and line.level == "DEBUG"
               for line in recording.logs)
    assert recording.commands[1].target_s <= recording.logs[-1].target_s + 0.05
    assert recording.commands[0].fields["args"] == {"vx": 0.15}
    assert store.lost == 0 and not [e for e in recording.events if e.kind == "samples_lost"]
    meta = recording.metadata["workbench.recording"]
    assert meta["firmware_name"] and len(meta["build_id"]) == 40 and len(meta["elf_sha256"]) == 64
    assert meta["url"] == sim_url
    assert "core.log_level" in recording.parameters

    # The mcap package's own reader, through the summary: every message accounted for.
    with open(out, "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        topics: Counter[str] = Counter()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert channel.message_encoding == "json" and schema is not None
            assert schema.encoding == "jsonschema"
            json.loads(message.data)
            # Target time both ways: PlotJuggler plots by publish_time, Foxglove by log_time.
            assert message.publish_time == message.log_time
            topics[channel.topic] += 1
        handle.seek(0)
        metadata = {m.name: m.metadata for m in make_reader(handle).iter_metadata()}
    assert sum(topics.values()) == summary.statistics.message_count == recording.messages
    assert stats.messages == recording.messages and stats.dropped == 0
    for path, (t, _) in live.items():
        assert topics[recording.topics[path]] == len(t)
    assert topics[EVENT_TOPIC] == 1 and topics[LOG_TOPIC] == len(recording.logs)
    assert metadata["workbench.recording"]["build_id"] == meta["build_id"]
    for channel in summary.channels.values():
        if "c_path" in channel.metadata:
            doc = json.loads(summary.schemas[channel.schema_id].data)
            assert doc["x-workbench"]["c_path"] == channel.metadata["c_path"]
            assert doc["x-workbench"]["c_type"] == "float" or \
                channel.metadata["c_path"] == "sched_stats.cycle_counter"
