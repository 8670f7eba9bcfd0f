"""Target-side streaming: configure, start and stop streams; decode records; count losses.

The firmware samples up to ``stream_max`` lists of address ranges at the end of every N-th
control cycle and pushes STREAM_DATA records (docs/protocol.md, "Streaming"). ``Streamer``
speaks that part of the protocol for one target's request engine: ``configure`` sends a
stream's ranges, divider and batch (chosen here so a record leaves about every
``latency_s``), ``start`` and ``stop`` switch streams on and off, and the reader thread decodes
each record into a block of
raw samples, checks the sequence numbers for continuity and hands the block to the stream's
sink together with each sample's target time (cycle counter × cycle period). Each
configuration carries a fresh tag, so records still in flight from an old configuration are
never mistaken for the new one's. Everything stays raw bytes here; turning sample columns into
typed values is the caller's business (``workbench.acquire.channels``). A target's
``streams`` part (``StreamService``) reports the limits and opens streamers; several streamers
of one target coexist, each hearing only the records of the streams it configured.
"""

from __future__ import annotations

import itertools
import struct
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .engine import RequestEngine
from .errors import BadReply, ProtocolError, RemoteError
from .protocol import Capability, Command, Message, PayloadReader, Status, encode_address

HEADER = struct.Struct("<BBBII")  # stream, tag, count, seq, cycle
FRAME_OVERHEAD = 9  # SOF, LEN, CMD, SEQ, DLEN, CRC around a record's DATA (before stuffing)
DEFAULT_LATENCY_S = 0.04  # how long a sample may wait in the firmware for its batch to fill
CYCLE_WRAP = 1 << 32
STREAMS_LIMIT = 8  # STREAM_START and STREAM_STOP name streams by the bits of one byte
STREAM_STATES = 3  # free, configured, running

#: ``sink(stream, target_times_s, samples)``: on the reader thread; samples is (n, size) uint8.
Sink = Callable[["StreamHandle", np.ndarray, np.ndarray], None]


@dataclass(frozen=True)
class StreamLimits:
    """What STREAM_INFO reports about the firmware's streaming capacity and use."""

    stream_max: int
    ranges_max: int
    record_max: int
    budget_bytes_per_s: int
    used_bytes_per_s: int
    streams: list[StreamState]

    @classmethod
    def decode(cls, payload: bytes, max_payload: int | None = None) -> StreamLimits:
        """The limits; ``BadReply`` if they contradict the protocol or HELLO's ``max_payload``
        or the payload does not hold exactly ``stream_max`` stream states."""
        r = PayloadReader(payload, "STREAM_INFO")
        stream_max, ranges_max, record_max = r.u8(), r.u8(), r.u16()
        budget, used = r.u32(), r.u32()
        if stream_max > STREAMS_LIMIT:
            raise BadReply("STREAM_INFO", f"{stream_max} streams; a stream mask has "
                           f"{STREAMS_LIMIT} bits")
        if stream_max and ranges_max < 1:
            raise BadReply("STREAM_INFO", "streams of no ranges at all (ranges_max 0)")
        if record_max <= HEADER.size or (max_payload is not None and record_max > max_payload):
            raise BadReply("STREAM_INFO", f"record_max {record_max} is not between "
                           f"{HEADER.size + 1} and max_payload {max_payload}")
        states = []
        for index in range(stream_max):
            state = StreamState(index, r.u8(), r.u8(), r.u16(), r.u8(), r.u16(),
                                r.u32(), r.u32(), r.u32())
            if state.state >= STREAM_STATES:
                raise BadReply("STREAM_INFO", f"stream {index} in unknown state {state.state}")
            states.append(state)
        r.done()
        return cls(stream_max, ranges_max, record_max, budget, used, states)


@dataclass(frozen=True)
class StreamState:
    index: int
    state: int  # 0 free, 1 configured, 2 running
    tag: int
    divider: int
    batch: int
    sample_size: int
    next_seq: int
    records_sent: int
    records_dropped: int  # records the firmware's TX buffer could not take


@dataclass
class StreamStats:
    """Continuity and rate of one stream as seen by the PC."""

    samples: int = 0
    records: int = 0
    lost_samples: int = 0  # sequence gaps: samples the firmware took but never arrived
    first_time_s: float | None = None
    last_time_s: float | None = None
    started_wall: float | None = None
    last_wall: float | None = None

    def achieved_hz(self) -> float | None:
        """Samples per second of wall clock since the first record arrived."""
        if self.started_wall is None or self.last_wall is None or self.samples < 2:
            return None
        span = self.last_wall - self.started_wall
        return self.samples / span if span > 0 else None

    def target_hz(self) -> float | None:
        """Samples per second of target time (what the firmware achieved)."""
        if self.first_time_s is None or self.last_time_s is None or self.samples < 2:
            return None
        span = self.last_time_s - self.first_time_s
        return (self.samples + self.lost_samples - 1) / span if span > 0 else None


@dataclass
class StreamHandle:
    """One configured stream: its shape, its sink and its statistics."""

    index: int
    tag: int
    ranges: list[tuple[int, int]]
    divider: int
    batch: int
    sample_size: int
    record_bytes: int
    bytes_per_s: int
    cycle_period_s: float
    sink: Sink | None
    stats: StreamStats = field(default_factory=StreamStats)
    next_seq: int = 0
    running: bool = False
    _cycle_base: int = 0
    _last_cycle: int | None = None

    @property
    def expected_hz(self) -> float:
        return 1.0 / (self.cycle_period_s * self.divider)

    def _times(self, cycle: int, count: int) -> np.ndarray:
        # The cycle counter is a u32: unwrap it so target time keeps growing.
        if self._last_cycle is not None and cycle < self._last_cycle - CYCLE_WRAP // 2:
            self._cycle_base += CYCLE_WRAP
        self._last_cycle = cycle
        first = self._cycle_base + cycle
        cycles = first + self.divider * np.arange(count, dtype=np.int64)
        return cycles.astype(np.float64) * self.cycle_period_s


def choose_batch(sample_size: int, divider: int, cycle_period_s: float, record_max: int,
                 latency_s: float = DEFAULT_LATENCY_S) -> int:
    """Samples per record: as many as ``latency_s`` allows, at most what one record holds."""
    fits = (record_max - HEADER.size) // max(1, sample_size)
    if fits < 1:
        raise ValueError(f"a sample of {sample_size} bytes does not fit a record of {record_max}")
    wanted = max(1, int(latency_s / (cycle_period_s * divider)))
    return max(1, min(fits, wanted, 255))


def encode_config(index: int, tag: int, ranges: Sequence[tuple[int, int]], divider: int,
                  batch: int, address_size: int) -> bytes:
    if not ranges or len(ranges) > 255:
        raise ValueError(f"a stream needs 1..255 ranges, got {len(ranges)}")
    if not 1 <= divider <= 0xFFFF or not 1 <= batch <= 255:
        raise ValueError(f"divider {divider} or batch {batch} out of range")
    out = bytearray([index, tag]) + divider.to_bytes(2, "little") + bytes([batch, len(ranges)])
    for address, length in ranges:
        if not 1 <= length <= 0xFFFF:
            raise ValueError(f"range length {length} out of 1..65535")
        out += encode_address(address, address_size) + length.to_bytes(2, "little")
    return bytes(out)


class StreamError(RemoteError):
    """The firmware refused a stream configuration; the message says why in plain words."""


_REFUSALS = {
    Status.TOO_LARGE: "does not fit the firmware's buffers (too many ranges or bytes per record)",
    Status.OVER_BUDGET: "would use more of the link's bandwidth than streams may",
    Status.OUT_OF_RANGE: "names memory the firmware may not read",
    Status.BAD_VALUE: "has a bad stream number, divider or batch",
    Status.BAD_LENGTH: "is malformed",
}


class Streamer:
    """Streams of one target (its request engine); see the module docstring. Thread-safe."""

    def __init__(self, target: RequestEngine) -> None:
        if not target.hello.capabilities & Capability.STREAMING:
            raise ProtocolError(f"{target.url}: the firmware does not support streaming")
        self.target = target
        self.cycle_period_s = target.hello.cycle_period_us / 1e6
        self._lock = threading.Lock()
        self._handles: dict[int, StreamHandle] = {}  # by stream index
        self._tags = itertools.cycle(range(1, 256))
        self.unknown_records = 0  # records of no current configuration (old tags)
        self.bad_records = 0
        self.limits = self.info()
        target.listen(Message.STREAM_DATA, self._on_record)

    def info(self) -> StreamLimits:
        return StreamLimits.decode(self.target.request(Command.STREAM_INFO),
                                   self.target.hello.max_payload)

    def configure(self, index: int, ranges: Sequence[tuple[int, int]], *, divider: int = 1,
                  batch: int | None = None, sink: Sink | None = None,
                  latency_s: float = DEFAULT_LATENCY_S) -> StreamHandle:
        """Configure stream ``index`` (replacing what it had); it is started by ``start``."""
        ranges = [(int(a), int(n)) for a, n in ranges]
        size = sum(n for _, n in ranges)
        if batch is None:
            batch = choose_batch(size, divider, self.cycle_period_s, self.limits.record_max,
                                 latency_s)
        tag = next(self._tags)
        handle = StreamHandle(index, tag, ranges, divider, batch, size, 0, 0,
                              self.cycle_period_s, sink)
        data = encode_config(index, tag, ranges, divider, batch, self.target.address_size)
        with self._lock:
            previous = self._handles.get(index)
            # Registered before the request: the first record may follow the reply at once.
            self._handles[index] = handle
        try:
            reply = self.target.request(Command.STREAM_CONFIG, data)
        except RemoteError as exc:
            with self._lock:
                if previous is None:
                    self._handles.pop(index, None)
                else:
                    self._handles[index] = previous
            if exc.status in _REFUSALS:
                raise StreamError(
                    exc.status, f"stream {index} ({len(ranges)} ranges, {size} bytes per "
                    f"sample, every {divider} cycle(s), {batch} per record) refused: it "
                    f"{_REFUSALS[Status(exc.status)]} [{Status(exc.status).name}]",
                    exc.detail) from None
            raise
        r = PayloadReader(reply, "STREAM_CONFIG")
        sample_size, handle.record_bytes, handle.bytes_per_s = r.u16(), r.u16(), r.u32()
        r.u32(), r.u32()  # all streams' use and the budget: STREAM_INFO reports them too
        r.done()
        if sample_size != size:
            raise BadReply("STREAM_CONFIG", f"firmware counts {sample_size} bytes per "
                           f"sample, expected {size}")
        if handle.record_bytes > self.limits.record_max:
            raise BadReply("STREAM_CONFIG", f"records of {handle.record_bytes} bytes, more "
                           f"than record_max {self.limits.record_max}")
        return handle

    def start(self, handles: Sequence[StreamHandle]) -> int:
        """Start streams together (their samples share cycles); returns the cycle counter."""
        mask = self._mask(handles)
        now = time.monotonic()
        for h in handles:
            h.next_seq = 0
            h.stats = StreamStats(started_wall=now)
            h.running = True
        reply = self.target.request(Command.STREAM_START, bytes([mask]))
        if len(reply) != 4:
            raise BadReply("STREAM_START", f"reply of {len(reply)} byte(s), expected 4")
        return int.from_bytes(reply, "little")

    def stop(self, handles: Sequence[StreamHandle]) -> None:
        """Stop streams; their last partial records arrive before this returns."""
        if not handles:
            return
        reply = self.target.request(Command.STREAM_STOP, bytes([self._mask(handles)]))
        if reply:
            raise BadReply("STREAM_STOP", f"reply carries {len(reply)} byte(s), expected none")
        with self._lock:
            for h in handles:
                h.running = False
                if self._handles.get(h.index) is h:
                    del self._handles[h.index]

    def close(self) -> None:
        """Stop every stream this streamer configured and stop listening."""
        with self._lock:
            handles = list(self._handles.values())
        try:
            if handles and self.target.alive:
                self.stop(handles)
        finally:
            self.target.unlisten(Message.STREAM_DATA, self._on_record)

    def _mask(self, handles: Sequence[StreamHandle]) -> int:
        mask = 0
        for h in handles:
            mask |= 1 << h.index
        return mask

    # --- reader thread ---------------------------------------------------------------------

    def _on_record(self, data: bytes) -> None:
        if len(data) < HEADER.size:
            self.bad_records += 1
            return
        index, tag, count, seq, cycle = HEADER.unpack_from(data)
        with self._lock:
            handle = self._handles.get(index)
        if handle is None:
            return  # a stream another streamer of this target configured
        if handle.tag != tag:
            self.unknown_records += 1  # a record of this index's previous configuration
            return
        body = memoryview(data)[HEADER.size:]
        if not 0 < count <= handle.batch or len(body) != count * handle.sample_size:
            self.bad_records += 1
            return
        stats = handle.stats
        gap = (seq - handle.next_seq) & 0xFFFFFFFF
        if gap and gap < 1 << 31:
            stats.lost_samples += gap
        handle.next_seq = (seq + count) & 0xFFFFFFFF
        times = handle._times(cycle, count)
        samples = np.frombuffer(body, dtype=np.uint8).reshape(count, handle.sample_size)
        stats.records += 1
        stats.samples += count
        if stats.first_time_s is None:
            stats.first_time_s = float(times[0])
        stats.last_time_s = float(times[-1])
        stats.last_wall = time.monotonic()
        if handle.sink is not None:
            handle.sink(handle, times, samples)


class StreamService:
    """A target's ``streams`` part: the firmware's streaming limits and new streamers."""

    def __init__(self, engine: RequestEngine) -> None:
        self._engine = engine

    def info(self) -> StreamLimits:
        return StreamLimits.decode(self._engine.request(Command.STREAM_INFO),
                                   self._engine.hello.max_payload)

    def open(self) -> Streamer:
        """A streamer of one's own (close it to stop its streams and stop listening)."""
        return Streamer(self._engine)


def wire_efficiency(sample_size: int, batch: int) -> float:
    """Share of a record's wire bytes that are sample data, before stuffing."""
    payload = sample_size * batch
    return payload / (payload + HEADER.size + FRAME_OVERHEAD)
