"""``workbench capture ... -o FILE.mcap``: a recording as the samples come, and its limits.

A capture from ``sim://`` is read back by the ``mcap`` package's reader through the summary,
every message accounted for. A capture killed with SIGKILL leaves a file that reads (by
scanning) up to its last flush. A capture whose file may not grow (RLIMIT_FSIZE: the kernel
refuses the write, as a full disk does) stops with a clear message and exit status 1, and
the file keeps what was written. A POSIX firmware killed and started again mid-capture gives
two segments, the lost link an event between them.
"""

from __future__ import annotations

import resource
import signal
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from wait_support import wait_for

from firmware_bridge.native import POSIX_EXECUTABLE
from workbench.record import NotARecording, open_recording
from workbench.record.schema import EVENT_TOPIC

REPO = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "workbench.cli", "capture"]


def test_an_mcap_capture_reads_back_through_mcaps_own_reader(sim_url: str, tmp_path: Path
                                                            ) -> None:
    out = tmp_path / "run.mcap"
    result = subprocess.run([*CLI, sim_url, "sched_stats", "fw_led_on", "--seconds", "1.5",
                             "--stream", "-o", str(out)], cwd=REPO, capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert f"samples in {out}" in result.stderr and "0 sample(s) lost" in result.stderr
    rec = open_recording(out)
    assert rec.complete and len(rec.segments) == 1
    counter_t, counter_v = rec.column("sched_stats.cycle_counter")
    assert len(counter_t) >= 100
    np.testing.assert_allclose(counter_t, counter_v * 0.01, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.diff(counter_t), 0.01, rtol=0, atol=1e-9)
    assert "fw_led_on" in rec.variables and len(rec.variables) > 2  # sched_stats' leaves
    assert [e.kind for e in rec.events] == ["segment", "segment_end"]
    assert rec.events[1].fields["lost"] == 0
    with open(out, "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        seen = Counter(ch.topic for _, ch, _ in reader.iter_messages(log_time_order=False))
    assert sum(seen.values()) == summary.statistics.message_count == rec.messages
    for path, topic in rec.topics.items():
        assert seen[topic] == len(rec.column(path)[0]) == len(counter_t)
    assert seen[EVENT_TOPIC] == 2


def _samples_on_disk(path: Path) -> int:
    try:
        return len(open_recording(path).column("sched_stats.cycle_counter", 0)[0])
    except (FileNotFoundError, NotARecording):
        return 0  # not even the header yet


def test_a_killed_capture_leaves_a_file_readable_up_to_its_last_flush(
        sim_url: str, tmp_path: Path) -> None:
    out = tmp_path / "killed.mcap"
    process = subprocess.Popen([*CLI, sim_url, "sched_stats.cycle_counter", "--seconds", "60",
                                "--stream", "-o", str(out)], cwd=REPO,
                               stderr=subprocess.DEVNULL)
    try:
        wait_for(lambda: _samples_on_disk(out) >= 100, "100 samples on disk", 60)
        process.send_signal(signal.SIGKILL)
    finally:
        process.kill()
        process.wait(timeout=10)
    assert process.returncode == -signal.SIGKILL
    rec = open_recording(out)
    assert not rec.complete  # no summary: read by scanning
    t, v = rec.column("sched_stats.cycle_counter", 0)
    assert len(t) >= 100
    np.testing.assert_allclose(t, v * 0.01, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.diff(t), 0.01, rtol=0, atol=1e-9)  # nothing missing inside
    assert rec.metadata["workbench.recording"]["url"] == sim_url


def test_a_file_that_cannot_grow_stops_the_capture_with_a_message(
        sim_url: str, tmp_path: Path) -> None:
    out = tmp_path / "full.mcap"
    room = 80_000

    def limit() -> None:  # the kernel refuses writes past this size, as a full disk does
        resource.setrlimit(resource.RLIMIT_FSIZE, (room, room))

    result = subprocess.run([*CLI, sim_url, "sched_stats", "motion_targets", "--seconds",
                             "120", "--stream", "-o", str(out)], cwd=REPO,
                            capture_output=True, text=True, timeout=200, preexec_fn=limit)
    assert result.returncode == 1, result.stderr
    assert "recording stopped, the file keeps everything up to" in result.stderr
    assert "File too large" in result.stderr and "Traceback" not in result.stderr
    assert out.stat().st_size <= room
    rec = open_recording(out)
    t, v = rec.column("sched_stats.cycle_counter", 0)
    assert len(t) >= 20
    np.testing.assert_allclose(t, v * 0.01, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.diff(t), 0.01, rtol=0, atol=1e-9)
    kept = float(result.stderr.split("up to ")[1].split(" s")[0])
    assert abs(t[-1] - kept) < 0.02


def test_a_lost_link_and_a_reconnect_are_events_between_two_segments(
        posix_firmware, native_file, tmp_path: Path) -> None:
    firmware = posix_firmware("tcp")
    out = tmp_path / "reconnect.mcap"
    process = subprocess.Popen(
        [*CLI, firmware.url, "sched_stats.cycle_counter", "--elf",
         str(native_file(POSIX_EXECUTABLE)), "--seconds", "8", "--stream", "-o", str(out)],
        cwd=REPO, stderr=subprocess.PIPE, text=True)
    assert process.stderr is not None
    assert process.stderr.readline().startswith("capture: recording 1 variable(s)")
    firmware.kill()
    assert process.stderr.readline().startswith("capture: link lost at")
    posix_firmware("tcp", listen=firmware.url.removeprefix("socket://"))
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 1, stderr
    assert "INCOMPLETE" in stderr and "/workbench/events" in stderr
    rec = open_recording(out)
    assert rec.complete and len(rec.segments) == 2
    kinds = [(e.kind, e.segment) for e in rec.events]
    assert kinds[:3] == [("segment", 0), ("link_lost", 0), ("segment_end", 0)]
    assert ("segment", 1) in kinds
    after_t, after_v = rec.column("sched_stats.cycle_counter", 1)
    assert len(after_t) >= 10
    np.testing.assert_allclose(after_t, after_v * 0.01, rtol=0, atol=1e-9)


def test_a_refused_variable_leaves_no_recording(sim_url: str, tmp_path: Path) -> None:
    out = tmp_path / "bad.mcap"
    result = subprocess.run([*CLI, sim_url, "storage_path", "--seconds", "0.5", "-o", str(out)],
                            cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode == 1 and "storage_path is not a number" in result.stderr
    assert "Traceback" not in result.stderr and not out.exists()
