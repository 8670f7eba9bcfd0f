"""``workbench capture``: CSV with target timestamps, rate and loss figures, clear errors."""

from __future__ import annotations

import csv
import itertools
import subprocess
import sys
from pathlib import Path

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
