"""``workbench qemu --no-gui``: starts QEMU, prints a URL that works, stops QEMU when it ends."""

from __future__ import annotations

import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from firmware_bridge.errors import LinkError
from firmware_bridge.qemu import connect_when_up
from firmware_bridge.schemes import open_target

REPO = Path(__file__).resolve().parents[2]


def _lines(stream, out: queue.Queue) -> None:  # type: ignore[no-untyped-def]
    for line in stream:
        out.put(line.rstrip("\n"))
    out.put(None)


def _next_line(lines: queue.Queue, timeout: float) -> str:
    try:
        line = lines.get(timeout=timeout)
    except queue.Empty:
        pytest.fail(f"no output from workbench qemu within {timeout} s")
    assert line is not None, "workbench qemu ended early"
    return line


def test_workbench_qemu_serves_the_board_until_stopped(image) -> None:
    command = [sys.executable, "-m", "workbench.cli.cmd_qemu", "--elf", str(image.elf),
               "--gdb", "--no-gui"]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(command, cwd=REPO, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=_lines, args=(proc.stdout, lines), daemon=True).start()
    try:
        url = _next_line(lines, 30)
        gdb_url = _next_line(lines, 5)
        assert url.startswith("socket://127.0.0.1:") and gdb_url.startswith("gdb://127.0.0.1:")
        assert _next_line(lines, 5) == f"elf: {image.elf}"
        with connect_when_up(url, open_target, timeout=5.0) as target:
            assert target.hello.address_size == 4
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(20) == 128 + signal.SIGTERM
        # QEMU went with it: its serial port no longer accepts.
        port = int(url.rsplit(":", 1)[1])
        deadline = time.monotonic() + 10
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            except OSError:
                break
            assert time.monotonic() < deadline, "QEMU still listens after workbench qemu ended"
            time.sleep(0.05)
        with pytest.raises(LinkError):
            open_target(url, timeout=0.5, retries=0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()


def test_workbench_qemu_opens_the_window_on_the_board_and_stops_qemu_after(image) -> None:
    pytest.importorskip("PySide6", reason="the GUI test needs PySide6 (the GUI extra)")
    env = dict(os.environ, PYTHONPATH=str(REPO), QT_QPA_PLATFORM="offscreen")
    proc = subprocess.Popen(
        [sys.executable, "-m", "workbench.cli.cmd_qemu", "--elf", str(image.elf),
         "--quit-after", "3"],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    url = out.splitlines()[0]
    assert url.startswith("socket://127.0.0.1:")
    with pytest.raises(LinkError):  # QEMU ended with the window
        open_target(url, timeout=0.5, retries=0)


def test_workbench_qemu_reports_a_missing_elf(tmp_path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "workbench.cli.cmd_qemu", "--no-gui", "--elf",
         str(tmp_path / "none.elf")],
        cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True, text=True,
        timeout=60,
    )
    assert result.returncode == 1
    assert "none.elf not found" in result.stderr and "Traceback" not in result.stderr
