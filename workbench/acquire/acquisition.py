"""Getting plotted variables into the sample store: target-side streams or host polling.

``Acquisition`` takes the variables to plot (C access paths, each with a divider of the control
rate), resolves them with the introspection ``Session`` and feeds a ``SampleStore`` keyed by
path. With a firmware that streams, variables of one divider share one stream whose ranges come
from ``plan_stream``; records are decoded on the link's reader thread, a whole block per
channel at once, and stamped with the target's cycle counter. Without streaming (or when asked)
a polling thread runs one ``plan_reads`` plan per period, including the firmware's cycle
counter in the same READ_MANY when the ELF has it, so even polled samples carry target time.
``reconfigure`` swaps the set of variables while running; a refused configuration raises
``StreamError`` and leaves the previous streams running.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from firmware_bridge.errors import TargetError
from firmware_bridge.protocol import Capability
from firmware_bridge.stream import HEADER, Streamer, StreamHandle
from workbench.acquire.session import Session
from workbench.introspect.program import IntrospectError, Node

from .buffers import SampleStore
from .channels import ChannelDecoder, NotPlottable
from .planner import ReadPlan, Want, plan_reads, plan_stream

CYCLE_COUNTER_PATH = "sched_stats.cycle_counter"
_CYCLE_KEY = ("__cycle__",)


@dataclass(frozen=True)
class ChannelSpec:
    path: str
    divider: int = 1


@dataclass
class Channel:
    path: str
    divider: int
    node: Node
    decoder: ChannelDecoder
    address: int  # run-time address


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


def resolve_channels(session: Session, specs: Sequence[ChannelSpec]) -> list[Channel]:
    """Channels for the specs; ``IntrospectError``/``NotPlottable`` name the first bad one."""
    channels = []
    for spec in specs:
        node = session.program.resolve(spec.path)
        if node.address is None:
            raise IntrospectError(f"{spec.path} has no fixed address")
        decoder = ChannelDecoder.for_node(node, session.codec)
        channels.append(Channel(spec.path, max(1, int(spec.divider)), node, decoder,
                                node.address + session.bias))
    return channels


class Acquisition:
    """Feeds ``store`` from ``session``'s target; see the module docstring."""

    def __init__(self, session: Session, store: SampleStore, *, history_s: float = 60.0,
                 mode: str = "auto", poll_hz: float = 50.0) -> None:
        if mode not in ("auto", "stream", "poll"):
            raise ValueError(f"mode must be auto, stream or poll, not {mode!r}")
        self.session = session
        self.target = session.target
        self.store = store
        self.history_s = history_s
        self.poll_hz = poll_hz
        hello = getattr(self.target, "hello", None)
        can_stream = hello is not None and bool(hello.capabilities & Capability.STREAMING)
        if mode == "stream" and not can_stream:
            raise TargetError("this target does not stream; use polling")
        self.mode = "stream" if (mode == "auto" and can_stream) or mode == "stream" else "poll"
        self.cycle_period_s = (hello.cycle_period_us / 1e6) if hello is not None else 0.01
        self.channels: list[Channel] = []
        self._streamer: Streamer | None = None
        self._handles: list[StreamHandle] = []
        self._columns: dict[int, list[tuple[Channel, int]]] = {}  # stream -> (channel, offset)
        self._poll_thread: threading.Thread | None = None
        self._poll_stop = threading.Event()
        self._poll_plan: ReadPlan | None = None
        self._polls = 0
        self._poll_errors = 0
        self.last_error: str | None = None
        self._t0_wall = time.monotonic()
        self._poll_started = self._t0_wall

    # ----- control -----
    def reconfigure(self, specs: Sequence[ChannelSpec]) -> None:
        """Acquire exactly ``specs`` from now on (an empty list stops everything)."""
        channels = resolve_channels(self.session, specs)
        if self.mode == "stream":
            self._reconfigure_streams(channels)
        else:
            self._reconfigure_poll(channels)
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
        self._stop_poll()
        if self._streamer is not None:
            with contextlib.suppress(TargetError):  # a link already gone has nothing to stop
                self._streamer.close()
            self._streamer = None
        self._handles = []

    # ----- streaming -----
    def _reconfigure_streams(self, channels: list[Channel]) -> None:
        if self._streamer is None:
            self._streamer = Streamer(self.target)
        streamer = self._streamer
        limits = streamer.limits
        groups: dict[int, list[Channel]] = {}
        for channel in channels:
            groups.setdefault(channel.divider, []).append(channel)
        if len(groups) > limits.stream_max:
            raise TargetError(f"{len(groups)} different rates, the firmware streams at most "
                              f"{limits.stream_max}")
        plans = []
        for divider, group in sorted(groups.items()):
            wants = [Want(c.path, c.address, c.decoder.length) for c in group]
            plans.append((divider, group, plan_stream(wants, limits.ranges_max,
                                                      limits.record_max - HEADER.size)))
        # Another client of the same target (a tuning experiment's recorder) may hold streams:
        # take only indices that are free or ours, never configure over someone's stream; and
        # refuse before stopping anything, so that a refused change keeps the plots running.
        ours = {h.index for h in self._handles}
        free = sorted({s.index for s in streamer.info().streams if s.state == 0} | ours)
        if len(plans) > len(free):
            raise TargetError(f"{len(plans)} different rates need {len(plans)} streams, but "
                              f"only {len(free)} of the firmware's {limits.stream_max} are "
                              "free (another client holds the rest)")
        if self._handles:
            streamer.stop(self._handles)
            self._handles = []
        columns: dict[int, list[tuple[Channel, int]]] = {}
        handles = []
        for index, (_divider, group, plan) in zip(free, plans, strict=False):
            offsets = np.cumsum([0] + [n for _, n in plan.ranges])
            by_path = {c.path: c for c in group}
            columns[index] = [(by_path[p.key], int(offsets[p.index]) + p.offset)
                              for p in plan.pieces]
        # Records of the new configuration can only come after START, below.
        self._columns = columns
        for index, (divider, _group, plan) in zip(free, plans, strict=False):
            try:
                handles.append(streamer.configure(index, plan.ranges, divider=divider,
                                                  sink=self._on_block))
            except TargetError:
                if handles:
                    streamer.stop(handles)
                raise
        self._handles = handles
        if handles:
            streamer.start(handles)

    def _on_block(self, handle: StreamHandle, times: np.ndarray, samples: np.ndarray) -> None:
        order = self.session.codec.byte_order
        for channel, offset in self._columns.get(handle.index, []):
            values = channel.decoder.decode(samples[:, offset : offset + channel.decoder.length],
                                            order)
            self.store.append(channel.path, times, values)

    # ----- polling -----
    def _reconfigure_poll(self, channels: list[Channel]) -> None:
        self._stop_poll()
        if not channels:
            return
        wants = [Want(c.path, c.address, c.decoder.length) for c in channels]
        self._cycle_decoder: ChannelDecoder | None = None
        try:
            node = self.session.program.resolve(CYCLE_COUNTER_PATH)
            decoder = ChannelDecoder.for_node(node, self.session.codec)
            if node.address is not None:
                wants.append(Want(_CYCLE_KEY, node.address + self.session.bias, decoder.length))
                self._cycle_decoder = decoder
        except (IntrospectError, NotPlottable):
            pass  # not our firmware: stamp with the host's clock instead
        self._poll_plan = plan_reads(wants, self.target.max_payload, self.target.address_size)
        poll_channels = list(channels)
        self._polls = 0
        self._poll_started = time.monotonic()
        self._poll_stop = threading.Event()
        self._poll_thread = threading.Thread(target=self._poll_loop, args=(poll_channels,),
                                             name="plot-poll", daemon=True)
        self._poll_thread.start()

    def _poll_loop(self, channels: list[Channel]) -> None:
        plan = self._poll_plan
        assert plan is not None
        period = 1.0 / self.poll_hz
        order = self.session.codec.byte_order
        next_at = time.monotonic()
        while not self._poll_stop.is_set():
            try:
                data = plan.read(self.target)
            except TargetError as exc:
                self._poll_errors += 1
                self.last_error = str(exc)
                if not getattr(self.target, "alive", True):
                    return
            else:
                self._polls += 1
                if self._cycle_decoder is not None:
                    cycle = self._cycle_decoder.decode_bytes(data[_CYCLE_KEY], order)
                    stamp = cycle * self.cycle_period_s
                else:
                    stamp = time.monotonic() - self._t0_wall
                t = np.array([stamp])
                for channel in channels:
                    value = channel.decoder.decode_bytes(data[channel.path], order)
                    self.store.append(channel.path, t, np.array([value]))
            next_at += period
            delay = next_at - time.monotonic()
            if delay < 0:
                next_at = time.monotonic()  # fell behind: do not burst to catch up
                delay = 0
            self._poll_stop.wait(delay)

    def _stop_poll(self) -> None:
        self._poll_stop.set()
        if self._poll_thread is not None:
            self._poll_thread.join(timeout=5)
            self._poll_thread = None

    # ----- figures -----
    def stats(self) -> AcquisitionStats:
        if self.mode == "stream":
            samples = sum(h.stats.samples for h in self._handles)
            lost = sum(h.stats.lost_samples for h in self._handles)
            rates = [h.stats.achieved_hz() for h in self._handles]
            expected = [h.expected_hz for h in self._handles]
            return AcquisitionStats("stream", len(self.channels),
                                    max(expected) if expected else None,
                                    max((r for r in rates if r), default=None), samples, lost,
                                    streams=list(self._handles))
        elapsed = time.monotonic() - self._poll_started
        return AcquisitionStats("poll", len(self.channels), self.poll_hz,
                                self._polls / elapsed if elapsed > 0 else None, self._polls, 0,
                                self._polls, self._poll_errors)
