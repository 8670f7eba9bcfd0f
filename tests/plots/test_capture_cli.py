"""``workbench capture``: CSV with target timestamps, rate and loss figures, clear errors.

And a capture that is not complete says so: a POSIX firmware killed (by stream or by poll),
killed and started again (the capture reconnects and records on), or stopped with SIGSTOP
while its socket stays open; each gap is an empty row and the exit status is 1.
"""

from __future__ import annotations

import csv
import itertools
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from firmware_bridge.native import POSIX_EXECUTABLE

REPO = Path(__file__).resolve().parents[2]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "workbench.cli", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


def test_stream_capture_writes_target_time_rows(sim_url: str, tmp_path: Path) -> None:
    out = tmp_path / "cap.csv"
    result = run("capture", sim_url, "sched_stats.cycle_counter", "fw_led_on",
                 "--seconds", "1", "--stream", "-o", str(out))
    assert result.returncode == 0, result.stderr
    with open(out, newline="") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["target_time_s", "sched_stats.cycle_counter", "fw_led_on"]
    times = [float(r[0]) for r in rows[1:]]
    counters = [float(r[1]) for r in rows[1:]]
    assert len(rows) - 1 >= 70  # about 100 at 100 Hz
    assert all(abs(t - c * 0.01) < 1e-6 for t, c in zip(times, counters, strict=True))
    assert all(abs(b - a - 0.01) < 1e-6 for a, b in itertools.pairwise(times))
    assert "stream" in result.stderr and "0 sample(s) lost" in result.stderr


def test_poll_capture_and_bad_names(sim_url: str, tmp_path: Path) -> None:
    out = tmp_path / "poll.csv"
    result = run("capture", sim_url, "sched_stats.cycle_counter", "--seconds", "0.5",
                 "--poll", "20", "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert "poll" in result.stderr
    lines = out.read_text().splitlines()
    assert 5 <= len(lines) - 1 <= 15
    bad = run("capture", sim_url, "no_such_variable", "--seconds", "0.2")
    assert bad.returncode == 1 and "no_such_variable" in bad.stderr
    assert "Traceback" not in bad.stderr


@dataclass
class Capture:
    firmware: Any  # conftest's PosixFirmware
    process: subprocess.Popen[str]
    out: Path

    def line(self) -> str:
        assert self.process.stderr is not None
        return self.process.stderr.readline()


def start_capture(posix_firmware, native_file, tmp_path: Path, seconds: float, *mode: str
                  ) -> Capture:
    """A POSIX firmware and a capture of its cycle counter, once the capture says it records."""
    firmware = posix_firmware("tcp")
    out = tmp_path / "capture.csv"
    process = subprocess.Popen(
        [sys.executable, "-m", "workbench.cli", "capture", firmware.url,
         "sched_stats.cycle_counter", "--elf", str(native_file(POSIX_EXECUTABLE)),
         "--seconds", str(seconds), *mode, "-o", str(out)],
        cwd=REPO, stderr=subprocess.PIPE, text=True)
    capture = Capture(firmware, process, out)
    line = capture.line()
    if not line.startswith("capture: recording 1 variable(s)"):
        _, rest = process.communicate(timeout=120)
        pytest.fail(f"the capture did not start: {line}{rest}")
    return capture


def read_segments(out: Path) -> list[list[tuple[float, float]]]:
    """The CSV's (time, counter) rows, split at each empty gap row; checks each is consistent."""
    with open(out, newline="") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["target_time_s", "sched_stats.cycle_counter"]
    segments: list[list[tuple[float, float]]] = [[]]
    for row in rows[1:]:
        if row == ["", ""]:
            segments.append([])
        else:
            segments[-1].append((float(row[0]), float(row[1])))
    for segment in segments:
        assert all(abs(t - c * 0.01) < 1e-6 for t, c in segment)  # target time, throughout
    return segments


@pytest.mark.parametrize("mode", [("--stream",), ("--poll", "15")])
def test_a_capture_whose_firmware_is_killed_says_so_and_fails(
        posix_firmware, native_file, tmp_path: Path, mode: tuple[str, ...]) -> None:
    capture = start_capture(posix_firmware, native_file, tmp_path, 2.0, *mode)
    capture.firmware.kill()
    _, stderr = capture.process.communicate(timeout=120)
    assert capture.process.returncode == 1, stderr
    assert "link lost at" in stderr and "INCOMPLETE" in stderr
    assert "Traceback" not in stderr
    segments = read_segments(capture.out)
    assert len(segments) == 2 and segments[1] == []  # the rows, then the gap up to the end


def test_a_capture_reconnects_when_the_firmware_comes_back(
        posix_firmware, native_file, tmp_path: Path) -> None:
    capture = start_capture(posix_firmware, native_file, tmp_path, 10.0, "--stream")
    capture.firmware.kill()
    lost = capture.line()
    # Noticed at once: said while the capture is still running, to go on recording.
    assert lost.startswith("capture: link lost at") and "reconnecting" in lost, lost
    assert capture.process.poll() is None
    posix_firmware("tcp", listen=capture.firmware.url.removeprefix("socket://"))
    assert capture.line().startswith("capture: reconnected at")
    assert capture.line().startswith("capture: recording 1 variable(s) by stream")
    _, stderr = capture.process.communicate(timeout=120)
    assert capture.process.returncode == 1, stderr
    assert "INCOMPLETE: the link was lost 1 time(s)" in stderr
    before, after = read_segments(capture.out)
    assert len(after) >= 10  # it recorded on for the rest of the 10 s
    # Whatever was recorded before the gap, the restarted firmware's samples come every cycle.
    assert all(abs(b[0] - a[0] - 0.01) < 1e-6 for a, b in itertools.pairwise(before))
    assert all(abs(b[0] - a[0] - 0.01) < 1e-6 for a, b in itertools.pairwise(after))


def test_a_capture_says_when_a_firmware_stops_sending_though_the_link_is_up(
        posix_firmware, native_file, tmp_path: Path) -> None:
    capture = start_capture(posix_firmware, native_file, tmp_path, 12.0, "--stream")
    firmware = capture.firmware.process
    firmware.send_signal(signal.SIGSTOP)  # hung: its socket stays open
    try:
        stalled = capture.line()
    finally:
        firmware.send_signal(signal.SIGCONT)
    assert stalled.startswith("capture: no samples for") and "link is up" in stalled, stalled
    assert capture.line() == "capture: samples again\n"
    _, stderr = capture.process.communicate(timeout=120)
    assert capture.process.returncode == 1, stderr
    assert "INCOMPLETE: samples stopped 1 time(s)" in stderr
    before, after = read_segments(capture.out)
    assert after, "it recorded on once the firmware went on"
    assert not before or after[0][0] > before[-1][0]  # one time base on both sides
