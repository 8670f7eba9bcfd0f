"""The one stream-or-poll engine: groups of channels from a target, as blocks of typed values.

An ``Engine`` acquires ``Group``s of ``Channel``s (a group is one rate) for one client of a
target and hands every block to the client's sink as ``(group, target times, values)``, the
values an ``(n, channels)`` float64 matrix in the group's channel order. With a firmware that
streams, each group is one target-side stream laid out by ``plan_stream``. Its index is taken
among those STREAM_INFO reports free, or the engine's own: the lowest first (the plots) or the
highest first (an experiment), so several clients of one target share its streams and never
configure over each other's. Records are decoded on the link's reader thread, a whole block per
channel at once, and stamped by the firmware with its cycle counter. Without streaming (or when
asked) a polling thread reads every channel of every group with one ``plan_reads`` plan per
period, the firmware's cycle counter in the same READ_MANY (``TargetClock``), and drops a poll
that saw the same cycle as the one before. ``start`` replaces whatever runs; a configuration
that cannot fit raises before anything running is stopped. A failed poll is counted and kept in
``error`` and the loop goes on until the link is gone, which ``link_lost`` tells at once;
``idle_s`` tells how long no sample has come, for a target that is there but stopped sending.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np

from firmware_bridge.api import LinkTarget
from firmware_bridge.errors import TargetError
from firmware_bridge.protocol import Status
from firmware_bridge.stream import DEFAULT_LATENCY_S, HEADER, Streamer, StreamError, StreamHandle

from .channels import Channel
from .planner import ReadPlan, Want, plan_reads, plan_stream
from .session import Session
from .timebase import TargetClock


@dataclass(eq=False)
class Group:
    """Channels acquired together: one stream at ``divider``, or part of every poll."""

    channels: list[Channel]
    divider: int = 1


#: ``sink(group, target_times_s, values)``: on the link's reader thread or the poll thread.
Sink = Callable[[Group, np.ndarray, np.ndarray], None]


@dataclass
class _Layout:
    group: Group
    offsets: list[int] = field(default_factory=list)  # each channel's offset in a sample


class Engine:
    """Acquires groups of channels for one client; see the module docstring."""

    def __init__(self, session: Session, sink: Sink, *, mode: str = "auto",
                 poll_hz: float = 50.0, highest_first: bool = False,
                 latency_s: float = DEFAULT_LATENCY_S, name: str = "acquire-poll") -> None:
        if mode not in ("auto", "stream", "poll"):
            raise ValueError(f"mode must be auto, stream or poll, not {mode!r}")
        self.session = session
        self.target: LinkTarget = session.target
        self.sink = sink
        self.can_stream = self.target.streams is not None
        if mode == "stream" and not self.can_stream:
            raise TargetError("this target does not stream; use polling")
        self.mode = "stream" if self.can_stream and mode != "poll" else "poll"
        self.clock = TargetClock(self.target, session)
        self.cycle_period_s = self.clock.period_s
        self.poll_hz = poll_hz
        self.highest_first = highest_first
        self.latency_s = latency_s
        self.name = name
        self._streamer: Streamer | None = None
        self._handles: list[StreamHandle] = []
        self._layouts: dict[int, _Layout] = {}  # by stream index
        self._poll_thread: threading.Thread | None = None
        self._poll_stop = threading.Event()
        self.polls = 0
        self.poll_errors = 0
        self.poll_started = time.monotonic()
        self.error: TargetError | None = None  # the latest failed poll
        self.last_sample_wall = time.monotonic()  # when a sample last came (or we started)

    # ----- state -----
    @property
    def streams(self) -> list[StreamHandle]:
        return list(self._handles)

    @property
    def last_error(self) -> str | None:
        return None if self.error is None else str(self.error)

    @property
    def link_lost(self) -> bool:
        """True once the link is gone (the target's reader saw the port fail or close)."""
        return not self.target.alive

    def idle_s(self) -> float:
        """Wall-clock seconds since the last sample arrived (or since ``start``)."""
        return time.monotonic() - self.last_sample_wall

    def use_polling(self) -> None:
        """Poll from now on (after the firmware refused a stream); stops what runs."""
        self.close()
        self.mode = "poll"

    # ----- control -----
    def start(self, groups: Sequence[Group]) -> float | None:
        """Acquire exactly ``groups`` from now on (none: stop). With streams, returns the
        target time at which they started; with polls, None (the first poll is the start)."""
        groups = [g for g in groups if g.channels]
        self.last_sample_wall = time.monotonic()
        if self.mode == "stream":
            return self._start_streams(groups)
        self._start_poll(groups)
        return None

    def close(self) -> None:
        """Stop acquiring and stop listening; a link already gone has nothing to stop."""
        self._stop_poll()
        streamer, self._streamer = self._streamer, None
        self._handles = []
        if streamer is not None:
            with contextlib.suppress(TargetError):
                streamer.close()

    # ----- streams -----
    def _streamer_of(self) -> Streamer:
        if self._streamer is None:
            self._streamer = Streamer(self.target)
        return self._streamer

    def stream_plans(self, groups: Sequence[Group]) -> list[ReadPlan]:
        """Each group's stream layout; ``ValueError`` if a group does not fit one record."""
        limits = self._streamer_of().limits
        return [plan_stream([Want(c.path, c.address, c.decoder.length) for c in g.channels],
                            limits.ranges_max, limits.record_max - HEADER.size) for g in groups]

    def _start_streams(self, groups: list[Group]) -> float | None:
        streamer = self._streamer_of()
        limits = streamer.limits
        if len(groups) > limits.stream_max:
            raise TargetError(f"{len(groups)} different rates, the firmware streams at most "
                              f"{limits.stream_max}")
        plans = self.stream_plans(groups)
        # Only indices that are free or ours: another client's stream is never configured
        # over; and refuse before stopping anything, so a refused change keeps ours running.
        ours = {h.index for h in self._handles}
        free = sorted({s.index for s in streamer.info().streams if s.state == 0} | ours)
        if len(plans) > len(free):
            raise StreamError(Status.TOO_LARGE,
                              f"{len(plans)} stream(s) needed, but only {len(free)} of the "
                              f"firmware's {limits.stream_max} are free (another client holds "
                              "the rest)")
        chosen = (free[::-1] if self.highest_first else free)[:len(plans)]
        if self._handles:
            streamer.stop(self._handles)
            self._handles = []
        layouts = {}
        for index, group, plan in zip(chosen, groups, plans, strict=True):
            offsets = np.cumsum([0] + [n for _, n in plan.ranges])
            where = {p.key: int(offsets[p.index]) + p.offset for p in plan.pieces}
            layouts[index] = _Layout(group, [where[c.path] for c in group.channels])
        self._layouts = layouts  # records of the new configuration come only after START
        handles: list[StreamHandle] = []
        for index, group, plan in zip(chosen, groups, plans, strict=True):
            try:
                handles.append(streamer.configure(index, plan.ranges, divider=group.divider,
                                                  sink=self._on_block,
                                                  latency_s=self.latency_s))
            except TargetError:
                if handles:
                    streamer.stop(handles)
                raise
        self._handles = handles
        if not handles:
            return None
        return streamer.start(handles) * self.cycle_period_s

    def _on_block(self, handle: StreamHandle, times: np.ndarray, samples: np.ndarray) -> None:
        layout = self._layouts.get(handle.index)
        if layout is None:
            return
        order = self.session.codec.byte_order
        channels = layout.group.channels
        values = np.empty((len(times), len(channels)))
        for k, (channel, offset) in enumerate(zip(channels, layout.offsets, strict=True)):
            length = channel.decoder.length
            values[:, k] = channel.decoder.decode(samples[:, offset:offset + length], order)
        self.last_sample_wall = time.monotonic()
        self.sink(layout.group, times, values)

    # ----- polls -----
    def _start_poll(self, groups: list[Group]) -> None:
        self._stop_poll()
        if not groups:
            return
        wants: dict[Hashable, Want] = {}
        for group in groups:
            for c in group.channels:
                wants.setdefault(c.path, Want(c.path, c.address, c.decoder.length))
        counter = self.clock.want()
        if counter is not None:
            wants[counter.key] = counter
        plan = plan_reads(list(wants.values()), self.target.max_payload,
                          self.target.address_size)
        self.polls = 0
        self.poll_started = time.monotonic()
        self._poll_stop = threading.Event()
        self._poll_thread = threading.Thread(target=self._poll_loop,
                                             args=(plan, groups, self._poll_stop),
                                             name=self.name, daemon=True)
        self._poll_thread.start()

    def _poll_loop(self, plan: ReadPlan, groups: list[Group], stop: threading.Event) -> None:
        period = 1.0 / self.poll_hz
        order = self.session.codec.byte_order
        last: float | None = None
        next_at = time.monotonic()
        while not stop.is_set():
            try:
                data = plan.read(self.target)
            except TargetError as exc:
                self.poll_errors += 1
                self.error = exc
                if self.link_lost:
                    return
            else:
                self.polls += 1
                stamp = self.clock.stamp(data)
                if stamp != last:  # polled twice within one cycle: the same sample again
                    last = stamp
                    times = np.array([stamp])
                    self.last_sample_wall = time.monotonic()
                    for group in groups:
                        row = [c.decoder.decode_bytes(data[c.path], order)
                               for c in group.channels]
                        self.sink(group, times, np.array([row]))
            next_at += period
            delay = next_at - time.monotonic()
            if delay < 0:
                next_at, delay = time.monotonic(), 0.0  # fell behind: no burst to catch up
            stop.wait(delay)

    def _stop_poll(self) -> None:
        self._poll_stop.set()
        if self._poll_thread is not None:
            self._poll_thread.join(timeout=5)
            self._poll_thread = None

