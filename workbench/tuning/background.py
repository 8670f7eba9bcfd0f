"""Runs a tuning job (``worker.py``) in a child process and hands its reports to callbacks.

``BackgroundJob.start`` launches ``python -m workbench.tuning.worker`` with the job on stdin;
a reader thread turns each line into a call of ``on_progress``, ``on_result`` or ``on_error``
(on that thread: the GUI re-posts them to its own). ``cancel`` terminates the child — only
this child, by its handle — and reports an error "cancelled"; the best set so far is whatever
the last progress report carried. A child that dies without a result is reported as an error.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections.abc import Callable
from typing import Any

Callback = Callable[[Any], None]


class BackgroundJob:
    def __init__(self, job: dict[str, Any], *, on_progress: Callback | None = None,
                 on_result: Callback | None = None, on_error: Callback | None = None) -> None:
        self.job = job
        self.on_progress = on_progress
        self.on_result = on_result
        self.on_error = on_error
        self.last_progress: dict[str, Any] | None = None
        self.result: dict[str, Any] | None = None
        self.error: str | None = None
        self._process: subprocess.Popen[str] | None = None
        self._thread: threading.Thread | None = None
        self._cancelled = False
        self.done = threading.Event()

    def start(self) -> None:
        env = dict(os.environ)
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        self._process = subprocess.Popen(
            [sys.executable, "-m", "workbench.tuning.worker"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
        assert self._process.stdin is not None
        self._process.stdin.write(json.dumps(self.job))
        self._process.stdin.close()
        self._thread = threading.Thread(target=self._read, name="tuning-job", daemon=True)
        self._thread.start()

    def cancel(self) -> None:
        self._cancelled = True
        if self._process is not None and self._process.poll() is None:
            self._process.terminate()

    @property
    def running(self) -> bool:
        return self._process is not None and not self.done.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        return self.done.wait(timeout)

    def _read(self) -> None:
        process = self._process
        assert process is not None and process.stdout is not None
        try:
            for line in process.stdout:
                try:
                    item = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if "progress" in item:
                    self.last_progress = item["progress"]
                    if self.on_progress is not None:
                        self.on_progress(item["progress"])
                elif "result" in item:
                    self.result = item["result"]
                elif "error" in item:
                    self.error = str(item["error"])
            process.wait()
            if self._cancelled:
                self.error = "cancelled"
            elif self.result is None and self.error is None:
                self.error = f"the tuning process ended with code {process.returncode}"
            if self.error is not None:
                if self.on_error is not None:
                    self.on_error(self.error)
            elif self.on_result is not None:
                self.on_result(self.result)
        finally:
            process.stdout.close()  # else the pipe is left to the garbage collector
            self.done.set()
