"""Standing answers to the bus master's status polls, built for all servos at once.

The firmware's bus master polls its servos with one READ (present position, speed and load)
over and over, some 27 times per 10 ms cycle on the two buses. Between two changes of the body
(a physics step, a placement) and of the control tables, each servo's answer to that READ is
fixed. :class:`PollAnswers` computes those answers with numpy for every servo together, exactly
as :meth:`.dynamixel.ServoEmulator.execute` and the bus's timing would produce them one by one:
the request bytes, the status packet (present values as sampled for the step, the overload bit,
the checksum) and the delay from the request's last byte to the reply's first (processing
latency plus return delay). Whoever carries the bytes (the simulated robot's library) can then
answer matching requests itself instead of calling back per packet.

Two parts change at different rates. The *records* (requests and reply headers, one per
answering servo, bus by bus) change only with a table or the polled READ (:meth:`PollAnswers.
refresh` says when to send them again); the *tails* (error byte, values, checksum) change with
every physics step. The carrier reports how often each record answered into :attr:`hits`, and
:meth:`PollAnswers.note_hits` / :meth:`PollAnswers.book` put those polls into the emulators
(statistics, present values in the table) as the bus would have.

Answers exist only where nothing is ambiguous: both buses poll the same range, it lies within
the present values, the servo answers READs (status return level >= 1), its ID is unique on its
bus, its present values come from the :class:`~.world.World`, no packet is half received, and
the delay is a whole number of microseconds. Everything else takes the byte-level path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import dynamixel as dxl
from .world import World

_PRESENT_BYTES = 6  # position, speed, load: three little-endian 16-bit values from address 36
REQUEST_LEN = 8  # FF FF ID 04 02 address length checksum


@dataclass(frozen=True)
class BusRecords:
    """One bus's records: ``records`` holds, per servo, its request bytes and then its reply
    bytes; ``delays_us`` each reply's start after its request's end; the servos are rows
    ``start:end`` of :attr:`PollAnswers.tails` and :attr:`PollAnswers.hits`."""

    bus: int
    start: int
    end: int
    reply_len: int
    records: bytes
    delays_us: tuple[int, ...]

    @property
    def count(self) -> int:
        return self.end - self.start


class PollAnswers:
    """The standing answers of every bus of a :class:`World`."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.buses: list[BusRecords] = []  # the buses with answers
        #: (servos, tail_len) uint8: every record's reply tail for the current step.
        self.tails = np.zeros((0, 0), dtype=np.uint8)
        #: (servos,) uint32: written by the carrier, how often each record answered.
        self.hits = np.zeros(0, dtype=np.uint32)
        self._key: tuple[object, ...] | None = None
        self._generation = -1
        self._servos: list[dxl.ServoEmulator] = []
        self._rows = np.zeros(0, dtype=np.intp)
        self._first = self._length = 0
        self._torque_on = np.zeros(0, dtype=bool)
        self._all_rows = self._errors = False
        self._lowest_overload = 0
        #: Per record, for a carrier that computes the replies from the world's arrays
        #: itself: indices (uint32, 3 each) and coefficients (4 each) as
        #: World.present_sources gives them, the load giving the overload bit (0: never).
        self.live_index = np.zeros((0, 3), dtype=np.uint32)
        self.live_coefficients = np.zeros((0, 4))
        self.live_overload_at = np.zeros(0, dtype=np.uint16)
        self._overload_at = np.zeros(0, dtype=np.uint16)
        self._static_sum = np.zeros(0, dtype=np.int64)
        self._shown = np.zeros((0, 3), dtype=np.uint16)  # present values the carrier holds
        self._filled = self._shown  # and those of the tails filled last
        self._booked = np.zeros(0, dtype=np.int64)  # polls answered, not yet booked
        self._last = np.zeros((0, 3), dtype="<u2")  # present values of each last answer
        self.last_present = self._last

    def stale(self) -> bool:
        """True if the records no longer hold (a table, the polled READ or a bus changed):
        book what was answered, then :meth:`rebuild` and send the records again."""
        return self._state_key() != self._key

    def rebuild(self) -> None:
        """New records for the tables as they are now (answers not booked are dropped: call
        :meth:`book` first)."""
        self._key = self._state_key()
        self._generation = -1
        self.buses, self._servos = [], []
        polled = {self._polled(bus) for bus in self.world.buses}
        if len(polled) == 1 and None not in polled:
            ((self._first, self._length),) = polled  # type: ignore[misc]
            for index, bus in enumerate(self.world.buses):
                answering = self._answering(bus)
                if answering:
                    self.buses.append(self._records(index, bus, answering))
                    self._servos += answering
        servos = self._servos
        self._rows = np.array([self.world.index_of(s) for s in servos], dtype=np.intp)
        self._torque_on = np.array([s.torque_enabled for s in servos], dtype=bool)
        self._overload_at = np.array([max(1, s.torque_limit) for s in servos], dtype=np.uint16)
        self._lowest_overload = int(self._overload_at.min()) if servos else 0
        # For a carrier that computes the replies itself (see live_sources).
        _, index, coefficients = self.world.present_sources()
        self.live_index = np.ascontiguousarray(index[self._rows], dtype=np.uint32)
        self.live_coefficients = np.ascontiguousarray(coefficients[self._rows], dtype=np.float64)
        self.live_overload_at = np.where(self._torque_on, self._overload_at, 0).astype(np.uint16)
        self._all_rows = self._rows.tolist() == list(range(len(self.world.servos)))
        self._errors = False  # some tail carries an error bit
        self._static_sum = np.array([s.servo_id + self._length + 2 for s in servos],
                                    dtype=np.int64)
        self.tails = np.zeros((len(servos), self._length + 2), dtype=np.uint8)
        self.hits = np.zeros(len(servos), dtype=np.uint32)
        self._booked = np.zeros(len(servos), dtype=np.int64)
        self._last = np.zeros((len(servos), 3), dtype="<u2")
        self._shown = self._filled = self._last.copy()
        self.last_present = self._last  # written by a carrier that computes the replies

    def fill(self) -> bool:
        """Write this step's tails (present values, error bits, checksums); False if they
        already hold."""
        if self._generation == self.world.generation:
            return False
        self._generation = self.world.generation
        if not self._servos:
            return True
        raw = self.world.present_raw()
        # (servos, 3), a copy: the world overwrites its samples at the next step.
        present = self._filled = raw.copy() if self._all_rows else raw[self._rows]
        tails = self.tails
        total = self._static_sum.copy()
        # ServoEmulator._status_bits: overload while the torque is on and the load reaches
        # the torque limit; looked at servo by servo only when some load is that high.
        loads = present[:, 2] & 0x3FF
        if loads.max() >= self._lowest_overload:
            error = (self._torque_on & (loads >= self._overload_at)) * np.uint8(
                dxl.ERR_OVERLOAD)
            tails[:, 0] = error
            total += error
            self._errors = True
        elif self._errors:
            tails[:, 0] = 0
            self._errors = False
        data = tails[:, 1:-1]
        data[:] = present.view(np.uint8)[:, self._first:self._first + self._length]
        total += data.sum(axis=1, dtype=np.int64)
        np.invert(total, out=total)
        tails[:, -1] = total  # the low byte
        return True

    @property
    def polled_range(self) -> tuple[int, int]:
        """(first byte, length) of the polled range within the six present bytes."""
        return self._first, self._length

    def note_live_hits(self) -> None:
        """Take :attr:`hits` of a carrier that computed the replies itself, from the world's
        state when it answered (:meth:`.world.World.present_sources`), into the polls to
        book; it wrote each record's last answered values into :attr:`last_present`."""
        self._booked += self.hits

    def note_hits(self, filled_sent: bool) -> None:
        """Take :attr:`hits`, answers given from the tails the carrier held, into the polls
        to book; ``filled_sent``: the carrier has just been given the tails filled last."""
        self._booked += self.hits
        np.copyto(self._last, self._shown, where=self.hits.astype(bool)[:, None])
        if filled_sent:
            self._shown = self._filled

    def book(self) -> dict[int, int]:
        """Put the polls answered so far into the emulators: each bus's and servo's
        statistics, and the present values of each servo's last answer in its table. Returns
        how many were booked per bus."""
        booked = self._booked.tolist()
        if not any(booked):
            return {}
        # The table bytes a READ of the present values leaves: position, speed, load and the
        # moving flag (ServoEmulator.store_present).
        present = self._last.tobytes()
        moving = ((self._last[:, 1] & 0x3FF) > 0).tolist()
        per_bus = {}
        for records in self.buses:
            answered = []
            for i in range(records.start, records.end):
                count = booked[i]
                if count:
                    servo = self._servos[i]
                    answered.append((servo, count))
                    servo.table[dxl.PRESENT_POSITION:dxl.PRESENT_LOAD + 2] = (
                        present[6 * i:6 * i + 6])
                    servo.table[dxl.MOVING] = moving[i]
            if answered:
                self.world.buses[records.bus].answered_elsewhere(answered, REQUEST_LEN)
                per_bus[records.bus] = sum(count for _, count in answered)
        self._booked[:] = 0
        return per_bus

    def _state_key(self) -> tuple[object, ...]:
        key: list[object] = []
        for bus in self.world.buses:
            key += (len(bus.servos), sum(s.table_version for s in bus.servos), bus.last_read,
                    bus.receiving, bus.processing_us, bus.baud)
        return tuple(key)

    def _polled(self, bus: dxl.DynamixelBus) -> tuple[int, int] | None:
        """The polled range as (offset in the present bytes, length), if it can be answered."""
        if bus.last_read is None or bus.receiving or not float(bus.processing_us).is_integer():
            return None
        address, length = bus.last_read
        first = address - dxl.PRESENT_POSITION
        if length < 1 or first < 0 or first + length > _PRESENT_BYTES:
            return None
        return first, length

    def _answering(self, bus: dxl.DynamixelBus) -> list[dxl.ServoEmulator]:
        ids = [s.table[dxl.ID] for s in bus.servos]
        return [s for s, servo_id in zip(bus.servos, ids, strict=True)
                if ids.count(servo_id) == 1 and s.status_return_level >= 1
                and self.world.samples(s)]

    def _records(self, index: int, bus: dxl.DynamixelBus, servos: list[dxl.ServoEmulator]
                 ) -> BusRecords:
        start = len(self._servos)
        address = dxl.PRESENT_POSITION + self._first
        length = self._length
        records = bytearray()
        for servo in servos:
            records += dxl.build_packet(servo.servo_id, dxl.READ, bytes([address, length]))
            # The reply's header; its tail (error, values, checksum) comes with every step.
            records += bytes([0xFF, 0xFF, servo.servo_id, length + 2]) + bytes(length + 2)
        return BusRecords(index, start, start + len(servos), 6 + length, bytes(records),
                          tuple(int(bus.processing_us + s.return_delay_us) for s in servos))
