# ruff: noqa: F405  (the control table names come from the star import of .dxl_protocol)
"""Emulated Robotis RX-28 / RX-64 servos speaking Dynamixel protocol 1.0, on timed buses.

A :class:`DynamixelBus` takes the bytes the firmware's bus master transmitted, with the time
the last of them left the wire, and returns the status packets the servos send back, each with
the time its first byte starts. Timing is that of a half-duplex line: a byte takes 10 bit times
(10 us at 1 Mbaud), a servo starts answering ``2 us * return delay`` after the instruction's
last byte (plus a small processing latency), and its reply occupies the line byte by byte. So
how many status queries fit into a 10 ms cycle follows from the bytes, as on the robot.

Each :class:`ServoEmulator` holds the RX control table (addresses as in the Robotis e-manual;
multi-byte values little-endian), executes PING, READ, WRITE, REG_WRITE, ACTION, RESET and
SYNC_WRITE, ignores a packet whose checksum is wrong (like the firmware's tests expect, and the
issue asks), answers according to its status return level, never answers a broadcast, and
sets error bits (angle limit, range, instruction, overload). The physical side is reached
through two hooks: ``on_command`` fires when goal, speed, torque limit or torque enable change,
and ``sample_state`` is asked for present position, speed and load when a READ needs them, so
no per-step work is done for servos nobody asks about. ``table_version`` counts the changes
to the table other than present values and goal-only writes, so that standing answers to the
master's polls (:mod:`.polling`) know when to be rebuilt; write the table through
:meth:`ServoEmulator.write_params`, not by poking bytes. The packet format, instruction codes
and control table addresses live in :mod:`.dxl_protocol` and are re-exported here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

# The protocol's names are this module's too (``dxl.READ``, ``dxl.build_packet``).
from .dxl_protocol import *  # noqa: F403

# Addresses the master may write; everything else (model, firmware, present values, the gaps
# of reserved bytes) answers a write with the range error and stays as it is.
_WRITABLE = frozenset(
    [ID, BAUD_RATE, RETURN_DELAY, *range(CW_ANGLE_LIMIT, 10), TEMPERATURE_LIMIT,
     LOW_VOLTAGE_LIMIT, HIGH_VOLTAGE_LIMIT, MAX_TORQUE, MAX_TORQUE + 1, STATUS_RETURN_LEVEL,
     ALARM_LED, ALARM_SHUTDOWN, *range(TORQUE_ENABLE, PRESENT_POSITION), LOCK, PUNCH, PUNCH + 1]
)
# Writing any of these changes what the actuator does.
_COMMAND_ADDRESSES = frozenset(range(TORQUE_ENABLE, PRESENT_POSITION))
_PRESENT_ADDRESSES = frozenset(range(PRESENT_POSITION, PRESENT_LOAD + 2))


@dataclass(frozen=True)
class PresentState:
    """Present values in the servo's raw units (speed and load: bit 10 is the direction)."""

    position: int
    speed: int
    load: int


@dataclass
class ServoStats:
    packets: int = 0  # instruction packets addressed to this servo (incl. broadcasts)
    bad_checksum: int = 0
    replies: int = 0


class ServoEmulator:
    """One RX servo's control table and instruction handling."""

    def __init__(self, servo_id: int, model: str = "RX-28", *, return_delay: int = 0,
                 status_return_level: int = 1) -> None:
        if model not in MODEL_NUMBERS:
            raise ValueError(f"unknown servo model {model!r}")
        self.model = model
        self.table = bytearray(TABLE_SIZE)
        self.stats = ServoStats()
        self.on_command: Callable[[ServoEmulator], None] | None = None
        self.sample_state: Callable[[ServoEmulator], PresentState] | None = None
        self._registered: tuple[int, bytes] | None = None
        self._fresh = False  # present values sampled for the packet being handled
        # True while on_command runs for a write of the goal position alone (the observer may
        # then skip recomputing speed and torque).
        self.goal_only = False
        self.table_version = 0
        self._factory_defaults(servo_id)
        self.table[RETURN_DELAY] = return_delay
        self.table[STATUS_RETURN_LEVEL] = status_return_level

    def _factory_defaults(self, servo_id: int) -> None:
        t = self.table
        t[:] = bytes(TABLE_SIZE)
        self.table_version += 1
        self._put16(MODEL_NUMBER, MODEL_NUMBERS[self.model])
        t[FIRMWARE_VERSION] = 0x1B
        t[ID] = servo_id
        t[BAUD_RATE] = 1  # 1 Mbaud
        t[RETURN_DELAY] = 250
        self._put16(CCW_ANGLE_LIMIT, 1023)
        t[TEMPERATURE_LIMIT] = 80
        t[LOW_VOLTAGE_LIMIT] = 60
        t[HIGH_VOLTAGE_LIMIT] = 190
        self._put16(MAX_TORQUE, 1023)
        t[STATUS_RETURN_LEVEL] = 2
        t[ALARM_LED] = 0x24
        t[ALARM_SHUTDOWN] = 0x24
        t[CW_COMPLIANCE_MARGIN] = t[CCW_COMPLIANCE_MARGIN] = 1
        t[CW_COMPLIANCE_SLOPE] = t[CCW_COMPLIANCE_SLOPE] = 32
        self._put16(GOAL_POSITION, 512)
        self._put16(TORQUE_LIMIT, 1023)
        self._put16(PRESENT_POSITION, 512)
        t[PRESENT_VOLTAGE] = 150  # 15.0 V
        t[PRESENT_TEMPERATURE] = 35
        self._put16(PUNCH, 32)

    # -- table access -------------------------------------------------------------------

    @property
    def servo_id(self) -> int:
        return self.table[ID]

    def get16(self, address: int) -> int:
        return self.table[address] | (self.table[address + 1] << 8)

    def _put16(self, address: int, value: int) -> None:
        self.table[address] = value & 0xFF
        self.table[address + 1] = (value >> 8) & 0xFF

    @property
    def return_delay_us(self) -> float:
        return 2.0 * self.table[RETURN_DELAY]

    @property
    def status_return_level(self) -> int:
        return self.table[STATUS_RETURN_LEVEL]

    @property
    def torque_enabled(self) -> bool:
        return bool(self.table[TORQUE_ENABLE])

    @property
    def goal_position(self) -> int:
        return self.get16(GOAL_POSITION)

    @property
    def moving_speed(self) -> int:
        return self.get16(MOVING_SPEED)

    @property
    def torque_limit(self) -> int:
        return self.get16(TORQUE_LIMIT)

    # -- instruction handling -----------------------------------------------------------

    def execute(self, packet: bytes) -> bytes | None:
        """Handle one complete instruction packet; return the status packet to send, if any.

        The caller has already checked the header and length; this checks the checksum and
        whether the packet is for this servo.
        """
        target = packet[2]
        if target not in (self.servo_id, BROADCAST_ID):
            return None
        self.stats.packets += 1
        if checksum(packet[2:-1]) != packet[-1]:
            self.stats.bad_checksum += 1
            return None
        instruction = packet[4]
        params = bytes(packet[5:-1])
        if instruction == SYNC_WRITE:
            self._sync_write(params)
            return None
        self._fresh = False
        error, reply_params, answered_at_level = self._dispatch(instruction, params)
        if target == BROADCAST_ID or self.status_return_level < answered_at_level:
            return None
        self.stats.replies += 1
        return build_packet(self.servo_id, self._status_bits() | error, reply_params)

    def _dispatch(self, instruction: int, params: bytes) -> tuple[int, bytes, int]:
        """(error bits, reply parameters, lowest status return level that answers)."""
        if instruction == PING:
            return 0, b"", 0
        if instruction == READ:
            return (*self._read(params), 1)
        if instruction == WRITE:
            return self.write_params(params), b"", 2
        if instruction == REG_WRITE:
            if len(params) < 2:
                return ERR_INSTRUCTION, b"", 2
            self._registered = (params[0], params[1:])
            self.table[REGISTERED] = 1
            self.table_version += 1
            return 0, b"", 2
        if instruction == ACTION:
            error = 0
            if self._registered is not None:
                address, data = self._registered
                self._registered = None
                self.table[REGISTERED] = 0
                self.table_version += 1
                error = self.write_params(bytes([address]) + data)
            return error, b"", 2
        if instruction == RESET:
            self._factory_defaults(1)
            self._notify_command()
            return 0, b"", 2
        return ERR_INSTRUCTION, b"", 2

    def _read(self, params: bytes) -> tuple[int, bytes]:
        if len(params) != 2:
            return ERR_INSTRUCTION, b""
        address, length = params
        if length == 0 or address + length > TABLE_SIZE:
            return ERR_RANGE, b""
        if self.sample_state is not None and _PRESENT_ADDRESSES.intersection(
            range(address, address + length)
        ):
            self._refresh_present()
        return 0, bytes(self.table[address:address + length])

    def write_params(self, params: bytes) -> int:
        """Apply a WRITE's parameters (address, data...); return the error bits."""
        if len(params) == 3 and params[0] == GOAL_POSITION:
            return self._write_goal(params[1] | (params[2] << 8))
        if len(params) < 2:
            return ERR_INSTRUCTION
        self.goal_only = False
        address, data = params[0], params[1:]
        addresses = range(address, address + len(data))
        if address + len(data) > TABLE_SIZE or not all(a in _WRITABLE for a in addresses):
            return ERR_RANGE
        error = 0
        new = bytearray(self.table)
        new[address:address + len(data)] = data
        goal = new[GOAL_POSITION] | (new[GOAL_POSITION + 1] << 8)
        cw, ccw = (new[CW_ANGLE_LIMIT] | new[CW_ANGLE_LIMIT + 1] << 8,
                   new[CCW_ANGLE_LIMIT] | new[CCW_ANGLE_LIMIT + 1] << 8)
        for value_at, limit in ((MOVING_SPEED, 1023), (TORQUE_LIMIT, 1023), (MAX_TORQUE, 1023)):
            if (new[value_at] | new[value_at + 1] << 8) > limit:
                return ERR_RANGE
        if goal > 1023 or new[ID] > 253 or new[STATUS_RETURN_LEVEL] > 2:
            return ERR_RANGE
        if GOAL_POSITION in addresses or GOAL_POSITION + 1 in addresses:
            clamped = min(max(goal, cw), ccw)
            if clamped != goal:
                # The real servo refuses goals outside its angle limits and flags it.
                error |= ERR_ANGLE
                new[GOAL_POSITION] = clamped & 0xFF
                new[GOAL_POSITION + 1] = clamped >> 8
        self.table[:] = new
        self.table_version += 1
        if _COMMAND_ADDRESSES.intersection(addresses):
            self._notify_command()
        return error

    def _write_goal(self, goal: int) -> int:
        """The every-cycle case of :meth:`write_params`, a goal position alone, made cheap."""
        if goal > 1023:
            return ERR_RANGE
        t = self.table
        cw = t[CW_ANGLE_LIMIT] | t[CW_ANGLE_LIMIT + 1] << 8
        ccw = t[CCW_ANGLE_LIMIT] | t[CCW_ANGLE_LIMIT + 1] << 8
        clamped = min(max(goal, cw), ccw)
        t[GOAL_POSITION] = clamped & 0xFF
        t[GOAL_POSITION + 1] = clamped >> 8
        self.goal_only = True
        if self.on_command is not None:
            self.on_command(self)
        return ERR_ANGLE if clamped != goal else 0

    def _sync_write(self, params: bytes) -> None:
        if len(params) < 2 or params[1] == 0:
            return
        address, length = params[0], params[1]
        blocks = params[2:]
        step = length + 1
        for at in range(0, len(blocks) - step + 1, step):
            if blocks[at] == self.servo_id:
                self.write_params(bytes([address]) + blocks[at + 1:at + step])
                return

    def _notify_command(self) -> None:
        if self.on_command is not None:
            self.on_command(self)

    def _refresh_present(self) -> None:
        assert self.sample_state is not None
        if self._fresh:
            return  # already sampled for this packet
        self._fresh = True
        self.store_present(self.sample_state(self))

    def store_present(self, state: PresentState) -> None:
        """Put sampled present values into the table, as answering a READ of them does."""
        self._put16(PRESENT_POSITION, state.position)
        self._put16(PRESENT_SPEED, state.speed)
        self._put16(PRESENT_LOAD, state.load)
        self.table[MOVING] = int(state.speed & 0x3FF > 0)

    def _status_bits(self) -> int:
        """Error bits the servo's condition raises on every reply."""
        if self.sample_state is None or not self.torque_enabled:
            return 0
        self._refresh_present()
        load = self.get16(PRESENT_LOAD) & 0x3FF
        return ERR_OVERLOAD if load >= max(1, self.torque_limit) else 0


@dataclass(frozen=True)
class Reply:
    """A status packet on the line: its bytes, when its first byte starts and ends (us)."""

    data: bytes
    start_us: float
    end_us: float
    servo_id: int


@dataclass
class BusStats:
    packets: int = 0
    bytes_in: int = 0
    garbage_bytes: int = 0
    replies: int = 0


@dataclass
class DynamixelBus:
    """A half-duplex bus of emulated servos.

    ``processing_us`` is the servo's own latency before its return delay starts counting
    (its microcontroller parsing the packet); the RX-28 needs some microseconds.
    """

    servos: list[ServoEmulator]
    baud: int = 1_000_000
    processing_us: float = 4.0
    stats: BusStats = field(default_factory=BusStats)
    #: (address, length) of the last unicast READ the master sent: what it polls.
    last_read: tuple[int, int] | None = None
    _pending: bytearray = field(default_factory=bytearray)

    @property
    def byte_time_us(self) -> float:
        return 10.0 * 1e6 / self.baud  # 8N1: start, 8 data, stop bits

    def servo(self, servo_id: int) -> ServoEmulator:
        for s in self.servos:
            if s.servo_id == servo_id:
                return s
        raise KeyError(f"no servo {servo_id} on this bus")

    @property
    def receiving(self) -> bool:
        """True while part of a packet waits for the rest of its bytes."""
        return bool(self._pending)

    def answered_elsewhere(self, answered: list[tuple[ServoEmulator, int]],
                           request_len: int) -> None:
        """Count, per ``(servo, count)``, ``count`` whole requests of ``request_len`` bytes
        to the servo, each answered with one reply, by someone holding this bus's answers
        (the statistics :meth:`transmit` would have kept)."""
        total = 0
        for servo, count in answered:
            servo.stats.packets += count
            servo.stats.replies += count
            total += count
        self.stats.bytes_in += total * request_len
        self.stats.packets += total
        self.stats.replies += total

    def transmit(self, data: bytes, last_byte_end_us: float) -> list[Reply]:
        """Bytes the master sent, the last of them finishing at ``last_byte_end_us``.

        A packet may arrive over several calls. Returns the replies, in order, with their
        timing; a reply waits until the line is free of the previous one (servos answer in
        turn, never on top of each other, since each waits for its own instruction).
        """
        self.stats.bytes_in += len(data)
        if (not self._pending and len(data) >= 6 and data[0] == 0xFF and data[1] == 0xFF
                and data[2] != 0xFF and data[3] + 4 == len(data)):
            return self._transmit_one(bytes(data), last_byte_end_us)
        self._pending += data
        replies: list[Reply] = []
        line_free = last_byte_end_us
        while (packet := self._take_packet()) is not None:
            # Bytes still pending after this packet left the wire after it.
            packet_end = last_byte_end_us - len(self._pending) * self.byte_time_us
            self.stats.packets += 1
            target = packet[2]
            if target != BROADCAST_ID and packet[4] == READ and packet[3] == 4:
                self.last_read = (packet[5], packet[6])
            if target == BROADCAST_ID:
                listeners = self.servos
            else:
                # Servos may share an ID (a misconfigured bus): all of them answer.
                listeners = [s for s in self.servos if s.table[ID] == target]
            for servo in listeners:
                reply = servo.execute(packet)
                if reply is None:
                    continue
                start = max(packet_end + self.processing_us + servo.return_delay_us, line_free)
                end = start + len(reply) * self.byte_time_us
                replies.append(Reply(reply, start, end, servo.servo_id))
                line_free = end
                self.stats.replies += 1
        return replies

    def _transmit_one(self, packet: bytes, end_us: float) -> list[Reply]:
        """:meth:`transmit` of exactly one whole packet (what a bus master sends)."""
        self.stats.packets += 1
        target = packet[2]
        if target == BROADCAST_ID and packet[4] == SYNC_WRITE:
            self._broadcast_sync_write(packet)
            return []
        if target != BROADCAST_ID and packet[4] == READ and packet[3] == 4:
            self.last_read = (packet[5], packet[6])
        replies: list[Reply] = []
        line_free = end_us
        for servo in self.servos:
            if target != BROADCAST_ID and servo.table[ID] != target:
                continue
            reply = servo.execute(packet)
            if reply is None:
                continue
            start = max(end_us + self.processing_us + servo.return_delay_us, line_free)
            end = start + len(reply) * self.byte_time_us
            replies.append(Reply(reply, start, end, servo.servo_id))
            line_free = end
            self.stats.replies += 1
        return replies

    def _broadcast_sync_write(self, packet: bytes) -> None:
        """Every servo hears it, checks it and takes its own block (as execute would)."""
        good = checksum(packet[2:-1]) == packet[-1]
        if good and len(packet) >= 8 and packet[5] == GOAL_POSITION and packet[6] == 2:
            self._broadcast_goals(packet)
            return
        blocks: dict[int, bytes] = {}
        if good and len(packet) >= 8 and packet[6] > 0:
            address, length = packet[5], packet[6]
            body = packet[7:-1]
            step = length + 1
            for at in range(0, len(body) - step + 1, step):
                blocks.setdefault(body[at], bytes([address]) + body[at + 1:at + step])
        for servo in self.servos:
            servo.stats.packets += 1
            if not good:
                servo.stats.bad_checksum += 1
                continue
            block = blocks.get(servo.table[ID])
            if block is not None:
                servo.write_params(block)

    def _broadcast_goals(self, packet: bytes) -> None:
        """The every-cycle SYNC_WRITE of goal positions alone (checked, whole): each servo
        takes its block straight into :meth:`ServoEmulator._write_goal`, as write_params
        would."""
        goals: dict[int, int] = {}
        body = packet[7:-1]
        for at in range(0, len(body) - 2, 3):
            goals.setdefault(body[at], body[at + 1] | (body[at + 2] << 8))
        for servo in self.servos:
            servo.stats.packets += 1
            goal = goals.get(servo.table[ID])
            if goal is not None:
                servo._write_goal(goal)

    def _take_packet(self) -> bytes | None:
        """A complete instruction packet from the receive buffer, resynchronising on FF FF."""
        p = self._pending
        while p and (p[0] != 0xFF or (len(p) >= 2 and p[1] != 0xFF)):
            del p[0]
            self.stats.garbage_bytes += 1
        # FF FF FF ...: the extra FF is line noise before a real header.
        while len(p) >= 3 and p[2] == 0xFF:
            del p[0]
            self.stats.garbage_bytes += 1
        if len(p) < 4:
            return None
        length = p[3]
        if length < 2:
            del p[:4]
            self.stats.garbage_bytes += 4
            return None
        if len(p) < length + 4:
            return None
        packet = bytes(p[:length + 4])
        del p[:length + 4]
        return packet
