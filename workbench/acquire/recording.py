"""A bounded recording with target timestamps: what a live experiment records its channels with.

``Recording`` acquires a fixed list of channels through the one stream-or-poll ``Engine`` and
keeps every sample, stamped in target seconds, until ``stop``. It streams on one stream of its
own, the highest index STREAM_INFO reports free (the plots take theirs from the lowest), with
one sample per record, since the experiment acts on target time and no sample may wait for a
batch; a stream's records are heard beside the plots' by its own ``Streamer``. In ``auto`` mode
a stream the firmware refuses (all indices in use, over the link budget) becomes polling, and
``note`` says why. A target that cannot stream is polled with the cycle counter in the same
READ_MANY. ``clock`` is the same time base for the experiment's events: it reads the counter
(or STATUS) while streaming, and only the counter while polling, so that a poll stamped by the
host's clock is never compared with a firmware cycle. ``wait_until`` blocks until a sample of a
given target time has arrived and raises at once when the link is lost or a poll failed, and
after ``stall_s`` without a new sample, so an experiment never waits on a dead target.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence

import numpy as np

from firmware_bridge.errors import LinkError, TargetError
from firmware_bridge.stream import StreamError

from .channels import Channel
from .engine import Engine, Group
from .session import Session
from .timebase import TargetClock

STALL_S = 3.0  # no new sample for this long (wall clock): the target stopped answering


class Recording:
    """Records ``channels`` from ``session``'s target; see the module docstring.

    ``check`` is called while waiting and may raise to abandon the wait (a cancel button).
    ``ValueError`` if the channels cannot share one stream record; ``TargetError`` if
    ``mode="stream"`` and the target cannot stream.
    """

    def __init__(self, session: Session, channels: Sequence[Channel], *, mode: str = "auto",
                 poll_hz: float = 100.0, check: Callable[[], None] | None = None,
                 stall_s: float = STALL_S) -> None:
        self.channels = list(channels)
        self.asked = mode
        self.check = check
        self.stall_s = stall_s
        self.cond = threading.Condition()
        self._times: list[np.ndarray] = []
        self._blocks: list[np.ndarray] = []
        self.latest_s: float | None = None
        self.note = ""
        self.lost = 0
        self.engine = Engine(session, self._on_block, mode=mode, poll_hz=poll_hz,
                             highest_first=True, latency_s=0.0, name="recording-poll")
        self._group = Group(self.channels)
        if self.engine.mode == "stream":
            try:  # refuses a layout that cannot fit before anything runs
                self.engine.stream_plans([self._group])
            except BaseException:
                self.engine.close()
                raise
        self.clock: TargetClock = self.engine.clock
        self._poll_clock()

    @property
    def mode(self) -> str:
        return self.engine.mode

    def _poll_clock(self) -> None:
        if self.engine.mode == "poll" and not self.clock.in_reads:
            self.clock.status = False  # polls are stamped by the host: so are the events

    # ----- running -----
    def start(self) -> float:
        """Start recording; returns the target time it started at."""
        if self.engine.mode == "stream":
            try:
                started = self.engine.start([self._group])
                assert started is not None
                return started
            except StreamError as exc:
                if self.asked == "stream":
                    raise
                self.engine.use_polling()
                self.note = f"streaming refused ({exc}); polled"
                self._poll_clock()
        now = self.clock.now_s()
        self.engine.start([self._group])
        return now

    def stop(self) -> None:
        """Stop recording (the last partial stream record arrives first)."""
        handles = self.engine.streams
        self.engine.close()
        self.lost = sum(h.stats.lost_samples for h in handles)

    def _on_block(self, _group: Group, times: np.ndarray, values: np.ndarray) -> None:
        with self.cond:
            self._times.append(times)
            self._blocks.append(values)
            self.latest_s = float(times[-1])
            self.cond.notify_all()

    # ----- waiting -----
    def _raise_if_broken(self) -> None:
        if self.check is not None:
            self.check()
        if self.engine.link_lost:
            url = getattr(self.engine.target, "url", "") or "the target"
            raise LinkError(f"{url}: the link was lost during the recording")
        if self.engine.error is not None:
            raise self.engine.error

    def wait_until(self, stamp_s: float) -> None:
        """Until a sample at or after ``stamp_s`` has arrived; raises on a cancel (``check``),
        a lost link, a failed poll, or ``stall_s`` without a new sample."""
        with self.cond:
            last, last_wall = self.latest_s, time.monotonic()
            while self.latest_s is None or self.latest_s < stamp_s - 1e-9:
                self._raise_if_broken()
                if self.latest_s != last:
                    last, last_wall = self.latest_s, time.monotonic()
                elif time.monotonic() - last_wall > self.stall_s:
                    raise TargetError(f"no {self.mode} samples for {self.stall_s:g} s: the "
                                      "target stopped answering")
                self.cond.wait(0.05)

    def wait_for(self, done: Callable[[], bool]) -> None:
        """Until ``done()`` (checked under the recording's lock, at least every 50 ms)."""
        with self.cond:
            while not done():
                self._raise_if_broken()
                self.cond.wait(0.05)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """Every sample's target time and an ``(n, channels)`` matrix of values, in arrival
        order."""
        with self.cond:
            if not self._times:
                return np.zeros(0), np.zeros((0, len(self.channels)))
            return np.concatenate(self._times), np.concatenate(self._blocks)
