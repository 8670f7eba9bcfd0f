"""Continuous acquisition for the plots and ``workbench capture``: variables into ring buffers.

``Acquisition`` takes the variables to plot (C access paths, each with a divider of the control
rate), resolves them with the introspection ``Session`` and feeds a ``SampleStore`` keyed by
path through the one stream-or-poll ``Engine``: with a firmware that streams, the variables of
one divider share one stream on the lowest free indices; without streaming (or when asked) all
of them are polled together at ``poll_hz``, the firmware's cycle counter in the same READ_MANY,
so even polled samples carry target time. ``reconfigure`` swaps the set of variables while
running, resizing each channel's ring for ``history_s`` at its rate; a configuration that
cannot fit raises (``StreamError``, ``TargetError``) and leaves the previous streams running.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from firmware_bridge.stream import StreamHandle

from .buffers import SampleStore
from .channels import Channel, ChannelSpec, resolve_channels
from .engine import Engine, Group
from .session import Session
from .timebase import CYCLE_COUNTER_PATH

__all__ = ["CYCLE_COUNTER_PATH", "Acquisition", "AcquisitionStats", "Channel", "ChannelSpec",
           "resolve_channels"]


@dataclass
class AcquisitionStats:
    mode: str
    channels: int
    expected_hz: float | None
    achieved_hz: float | None
    samples: int
    lost: int
    polls: int = 0
    poll_errors: int = 0
    streams: list[StreamHandle] = field(default_factory=list)


class Acquisition:
    """Feeds ``store`` from ``session``'s target; see the module docstring."""

    def __init__(self, session: Session, store: SampleStore, *, history_s: float = 60.0,
                 mode: str = "auto", poll_hz: float = 50.0) -> None:
        self.session = session
        self.target = session.target
        self.store = store
        self.history_s = history_s
        self.engine = Engine(session, self._on_block, mode=mode, poll_hz=poll_hz,
                             name="plot-poll")
        self.mode = self.engine.mode
        self.cycle_period_s = self.engine.cycle_period_s
        self.channels: list[Channel] = []

    @property
    def poll_hz(self) -> float:
        return self.engine.poll_hz

    @poll_hz.setter
    def poll_hz(self, hz: float) -> None:  # takes effect at the next reconfigure
        self.engine.poll_hz = hz

    @property
    def last_error(self) -> str | None:
        return self.engine.last_error

    @property
    def link_lost(self) -> bool:
        return self.engine.link_lost

    # ----- control -----
    def reconfigure(self, specs: Sequence[ChannelSpec]) -> None:
        """Acquire exactly ``specs`` from now on (an empty list stops everything)."""
        channels = resolve_channels(self.session, specs)
        groups: dict[int, list[Channel]] = {}
        for channel in channels:
            groups.setdefault(channel.divider, []).append(channel)
        self.engine.start([Group(group, divider) for divider, group in sorted(groups.items())])
        for channel in channels:
            rate = 1.0 / (self.cycle_period_s * channel.divider) if self.mode == "stream" \
                else self.poll_hz
            self.store.add(channel.path, max(16, int(self.history_s * rate * 1.05) + 16))
        kept = {c.path for c in channels}
        for key in self.store.keys():  # noqa: SIM118 - a SampleStore, not a dict
            if key not in kept:
                self.store.remove(key)
        self.channels = channels

    def stop(self) -> None:
        self.engine.close()

    def _on_block(self, group: Group, times: np.ndarray, values: np.ndarray) -> None:
        for k, channel in enumerate(group.channels):
            self.store.append(channel.path, times, values[:, k])

    # ----- figures -----
    def stats(self) -> AcquisitionStats:
        engine = self.engine
        if self.mode == "stream":
            handles = engine.streams
            samples = sum(h.stats.samples for h in handles)
            lost = sum(h.stats.lost_samples for h in handles)
            rates = [h.stats.achieved_hz() for h in handles]
            expected = [h.expected_hz for h in handles]
            return AcquisitionStats("stream", len(self.channels),
                                    max(expected) if expected else None,
                                    max((r for r in rates if r), default=None), samples, lost,
                                    streams=handles)
        elapsed = time.monotonic() - engine.poll_started
        return AcquisitionStats("poll", len(self.channels), self.poll_hz,
                                engine.polls / elapsed if elapsed > 0 else None, engine.polls, 0,
                                engine.polls, engine.poll_errors)
