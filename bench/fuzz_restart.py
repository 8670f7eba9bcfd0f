"""The firmware killed and restarted under ``workbench capture``: the fault half of ``fuzz_link``.

A capture (``--stream`` and ``--poll 20`` alternately) runs as a subprocess against the POSIX
firmware; the firmware is killed (SIGKILL) and started again on the same port, again and again.
Each kill is ``clean`` when the capture says the link was lost and then that it reconnected,
``wrong`` when it never says the link was lost, ``hang`` when it does not reconnect within
``RECONNECT_S`` of the restart, ``crash`` when the capture process dies. The next kill waits
for the capture's "reconnected" line, so every kill hits a recording capture. When a capture
ends it must exit 1 and say how many times the link was lost, with an empty CSV row per gap;
a capture that does not is one more ``wrong`` (a recording passed off as complete).
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fuzz_frames import Tally

RECONNECT_S = 10.0
SETTLE_S = 0.3  # samples recorded between a reconnect and the next kill
FIRST_S = 1.0  # after the capture's connection appears: its handshake and stream set-up
SLOT_S = 2.0  # capture time allowed per kill
VARIABLES = ("status_cycles_since_sent", "fw_cycle_warn_fraction")
REPO = Path(__file__).resolve().parents[1]


class _Capture:
    """``workbench capture`` as a subprocess, its stderr lines collected as they come."""

    def __init__(self, url: str, elf: Path, seconds: float, output: Path, poll: bool) -> None:
        argv = [sys.executable, "-m", "workbench.cli", "capture", url, *VARIABLES,
                "--elf", str(elf), "--seconds", f"{seconds:g}", "-o", str(output)]
        argv += ["--poll", "20"] if poll else ["--stream"]
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        self.process = subprocess.Popen(argv, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                        stdin=subprocess.DEVNULL, env=env, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.process.stderr is not None
        with self.process.stderr:
            for line in self.process.stderr:
                self.lines.append(line.rstrip("\n"))

    def count(self, text: str) -> int:
        return sum(text in line for line in list(self.lines))

    def wait_for(self, text: str, n: int, limit: float) -> bool:
        deadline = time.monotonic() + limit
        while time.monotonic() < deadline:
            if self.count(text) >= n:
                return True
            if self.process.poll() is not None:
                self._reader.join(timeout=2)
                return self.count(text) >= n
            time.sleep(0.02)
        return False

    def finish(self, limit: float) -> int | None:
        try:
            code = self.process.wait(timeout=limit)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
            self._reader.join(timeout=5)
            return None
        self._reader.join(timeout=5)
        return code


def _connected(port: int) -> bool:
    """Whether a TCP connection to local ``port`` is established (the capture is attached)."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[3] == "01" and int(fields[1].rsplit(":", 1)[1], 16) == port:
                return True
    return False


def kill_restart(start: Callable[..., Any], elf: Path, count: int, workdir: Path, *,
                 per_capture: int = 20, log: Callable[[str], None] = print) -> Tally:
    """``count`` kill-restarts of firmware from ``start(listen=...)`` under captures."""
    tally = Tally("kill-restart under capture")
    began = time.monotonic()
    firmware = start()
    address = firmware.url.removeprefix("socket://")
    port = int(address.rsplit(":", 1)[1])
    captures = 0
    while tally.tried < count:
        kills = min(per_capture, count - tally.tried)
        output = workdir / f"capture-{captures}.csv"
        capture = _Capture(firmware.url, elf, kills * SLOT_S + 3, output, poll=captures % 2 == 1)
        captures += 1
        deadline = time.monotonic() + RECONNECT_S
        while not _connected(port) and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(FIRST_S)
        done = 0
        for k in range(1, kills + 1):
            if capture.process.poll() is not None:
                break  # its time is up (a slow machine): the remaining kills go to the next
            firmware.kill()
            firmware = start(listen=address)
            tally.tried += 1
            done += 1
            lost = capture.wait_for("link lost", k, RECONNECT_S)
            back = lost and capture.wait_for("reconnected", k, RECONNECT_S)
            if back:
                tally.add("clean")
                time.sleep(SETTLE_S)
                continue
            if capture.process.poll() is not None and "Traceback" in "\n".join(capture.lines):
                outcome = "crash"
            elif capture.process.poll() is not None and k < kills:
                tally.tried -= 1
                done -= 1
                break  # ended by its time with this kill unseen: not counted
            else:
                outcome = "hang" if lost else "wrong"
            tally.add(outcome, f"kill {tally.tried}: {' | '.join(capture.lines[-4:])}")
            log(f"restarts: {outcome} at kill {tally.tried}")
            break
        code = capture.finish(kills * SLOT_S + 3 + 30)
        text = "\n".join(capture.lines)
        gaps = _gap_rows(output)
        if code is None:
            tally.add("hang", f"capture {captures} did not end")
        elif "Traceback" in text:
            tally.add("crash", f"capture {captures}: {text[-1500:]}")
        elif done and (code != 1 or f"the link was lost {done} time(s)" not in text
                       or gaps < done):
            tally.add("wrong", f"capture {captures}: exit {code}, {gaps} gap row(s) for "
                               f"{done} kill(s): {text[-600:]}")
    firmware.stop()
    tally.seconds = time.monotonic() - began
    return tally


def _gap_rows(output: Path) -> int:
    try:
        lines = output.read_text().splitlines()
    except OSError:
        return 0
    return sum(1 for line in lines if line and not line.strip(","))
