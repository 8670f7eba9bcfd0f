"""Where a live acquisition meets a recording: a ``SampleStore`` that also records, and the log.

``RecordingStore`` is a ``SampleStore`` (what ``Acquisition`` feeds and the plots read) that
hands every block it stores to a ``RecordingWriter`` too, stamped with the host's clock on
arrival, so a recording grows as samples come while the rings stay as small as the plots need.
With streams it also watches each channel's target times: a step longer than the divider's
period is a sequence gap, samples the firmware took that never arrived, and it is recorded as
a ``samples_lost`` event, once per stream (the channels of one divider share a stream):
``GapWatch`` does that, for it and for the window's recorder. ``TappedStore`` is the window's
plots' store: a ``SampleStore`` that hands each block to a tap while the Record button is on.
``LogTap`` subscribes a recording to the target's LOG messages, stamped in target time from
the cycle each one carries.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from typing import Any

import numpy as np

from firmware_bridge.api import LinkTarget
from firmware_bridge.protocol import LogMessage
from workbench.acquire.buffers import SampleStore

from .writer import RecordingWriter


class GapWatch:
    """Watches each channel's target times for sequence gaps (see the module docstring) and
    records each as a ``samples_lost`` event; ``lost`` counts the samples, once per stream."""

    def __init__(self, writer: RecordingWriter, dividers: dict[str, int], *,
                 segment: int = 0) -> None:
        self.writer = writer
        self.dividers = dividers
        self.period_s = 0.0
        self.streamed = False  # gaps are watched for only in streams (see watch_gaps)
        self.segment = segment
        self.lost = 0
        self._last: dict[Hashable, float] = {}
        self._gap_at: dict[int, float] = {}  # per divider: where the last gap said ended

    def watch_gaps(self, cycle_period_s: float, *, streamed: bool) -> None:
        """Watch for sequence gaps: the samples are streamed, one every divider cycles."""
        self.period_s = cycle_period_s
        self.streamed = streamed

    def restart(self, segment: int) -> None:
        """A new connection: its times start afresh."""
        self.segment = segment
        self._last.clear()
        self._gap_at.clear()

    def seen(self, key: Hashable, t: np.ndarray) -> None:
        if self.streamed and len(t):
            self._check_gap(str(key), float(t[0]))
            self._last[key] = float(t[-1])

    def _check_gap(self, path: str, first: float) -> None:
        before = self._last.get(path)
        divider = self.dividers.get(path, 1)
        step = self.period_s * divider
        if before is None or first - before <= 1.5 * step:
            return
        if self._gap_at.get(divider) == first:
            return  # another channel of the same stream: that gap is said already
        self._gap_at[divider] = first
        missing = round((first - before) / step) - 1
        self.lost += missing
        self.writer.event("samples_lost", before, segment=self.segment, count=missing,
                          after_s=before, before_s=first, divider=divider,
                          text=f"{missing} sample(s) of the stream at divider {divider} "
                               "never arrived (sequence gap)")


class RecordingStore(SampleStore):
    """A ``SampleStore`` that records what it stores; see the module docstring."""

    def __init__(self, writer: RecordingWriter, dividers: dict[str, int], *,
                 segment: int = 0) -> None:
        super().__init__()
        self.writer = writer
        self.gaps = GapWatch(writer, dividers, segment=segment)

    @property
    def lost(self) -> int:
        """Samples lost in sequence gaps, counted once per stream."""
        return self.gaps.lost

    def watch_gaps(self, cycle_period_s: float, *, streamed: bool) -> None:
        self.gaps.watch_gaps(cycle_period_s, streamed=streamed)

    def append(self, key: Hashable, t: np.ndarray, v: np.ndarray) -> bool:
        host_ns = time.time_ns()
        if not super().append(key, t, v):
            return False
        self.gaps.seen(key, t)
        self.writer.samples(str(key), t, v, host_ns)
        return True


class TappedStore(SampleStore):
    """A ``SampleStore`` (the window's plots') that hands every block it stores to ``tap``
    while one is set: ``tap(key, times, values, host_ns)``, on the thread that appended."""

    def __init__(self) -> None:
        super().__init__()
        self.tap: Callable[[Hashable, np.ndarray, np.ndarray, int], None] | None = None

    def append(self, key: Hashable, t: np.ndarray, v: np.ndarray) -> bool:
        host_ns = time.time_ns()
        if not super().append(key, t, v):
            return False
        tap = self.tap
        if tap is not None:
            tap(key, t, v, host_ns)
        return True


class LogTap:
    """Records a target's log messages from construction until ``stop``; ``lines`` counts
    them. A target without a log (a GDB server, an ELF) records none."""

    def __init__(self, target: LinkTarget, writer: RecordingWriter,
                 cycle_period_s: float) -> None:
        self.target = target
        self.writer = writer
        self.period_s = cycle_period_s
        self.lines = 0
        self._subscription = None if target.log is None else \
            target.log.subscribe(self._on_message)

    def _on_message(self, item: Any) -> None:
        if isinstance(item, LogMessage):
            self.writer.log(int(item.level), item.text, item.cycle * self.period_s, item.cycle)
            self.lines += 1

    def stop(self) -> None:
        if self._subscription is not None:
            self._subscription.close()
            self._subscription = None
