"""Robotis Dynamixel protocol 1.0 as the RX-28 / RX-64 speak it: packets and control table.

An instruction packet is ``FF FF ID LEN INSTR params CHK``, a status packet ``FF FF ID LEN ERR
params CHK``, with ``LEN`` counting the bytes after it and ``CHK`` the inverted low byte of the
sum of ID, LEN, instruction (or error) and parameters. This module holds the instruction codes,
the error bits, the control table's addresses (as in the Robotis e-manual; multi-byte values
little-endian) and the functions that build and check packets; the emulated servos and their
bus (:mod:`.dynamixel`) and the benchmarks and tests that play a bus master share them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

BROADCAST_ID = 0xFE

PING = 0x01
READ = 0x02
WRITE = 0x03
REG_WRITE = 0x04
ACTION = 0x05
RESET = 0x06
SYNC_WRITE = 0x83

ERR_VOLTAGE = 0x01
ERR_ANGLE = 0x02
ERR_OVERHEAT = 0x04
ERR_RANGE = 0x08
ERR_CHECKSUM = 0x10
ERR_OVERLOAD = 0x20
ERR_INSTRUCTION = 0x40

# Control table addresses (RX-28 and RX-64 share the layout).
MODEL_NUMBER = 0
FIRMWARE_VERSION = 2
ID = 3
BAUD_RATE = 4
RETURN_DELAY = 5
CW_ANGLE_LIMIT = 6
CCW_ANGLE_LIMIT = 8
TEMPERATURE_LIMIT = 11
LOW_VOLTAGE_LIMIT = 12
HIGH_VOLTAGE_LIMIT = 13
MAX_TORQUE = 14
STATUS_RETURN_LEVEL = 16
ALARM_LED = 17
ALARM_SHUTDOWN = 18
TORQUE_ENABLE = 24
LED = 25
CW_COMPLIANCE_MARGIN = 26
CCW_COMPLIANCE_MARGIN = 27
CW_COMPLIANCE_SLOPE = 28
CCW_COMPLIANCE_SLOPE = 29
GOAL_POSITION = 30
MOVING_SPEED = 32
TORQUE_LIMIT = 34
PRESENT_POSITION = 36
PRESENT_SPEED = 38
PRESENT_LOAD = 40
PRESENT_VOLTAGE = 42
PRESENT_TEMPERATURE = 43
REGISTERED = 44
MOVING = 46
LOCK = 47
PUNCH = 48
TABLE_SIZE = 50

MODEL_NUMBERS = {"RX-28": 28, "RX-64": 64}


def checksum(body: bytes | Sequence[int]) -> int:
    """~(ID + LEN + INSTR/ERR + params) & 0xFF over the bytes after FF FF."""
    return ~sum(body) & 0xFF


def build_packet(servo_id: int, instruction: int, params: bytes = b"") -> bytes:
    """An instruction (or status) packet: FF FF ID LEN INSTR params CHK."""
    if not 0 <= servo_id <= BROADCAST_ID:
        raise ValueError(f"servo ID {servo_id} outside 0..254")
    if len(params) > 253:
        raise ValueError("too many parameters for one packet")
    body = bytes([servo_id, len(params) + 2, instruction]) + bytes(params)
    return b"\xff\xff" + body + bytes([checksum(body)])


def sync_write(address: int, blocks: dict[int, bytes]) -> bytes:
    """SYNC_WRITE of equally long data blocks to several servos."""
    lengths = {len(b) for b in blocks.values()}
    if len(lengths) != 1:
        raise ValueError("SYNC_WRITE blocks must all have the same length")
    (length,) = lengths
    params = bytearray([address, length])
    for servo_id, data in blocks.items():
        params.append(servo_id)
        params += data
    return build_packet(BROADCAST_ID, SYNC_WRITE, bytes(params))


@dataclass(frozen=True)
class StatusPacket:
    servo_id: int
    error: int
    params: bytes


def parse_status(packet: bytes) -> StatusPacket:
    """Decode one complete status packet; ValueError if it is not one."""
    if len(packet) < 6 or packet[:2] != b"\xff\xff" or packet[3] + 4 != len(packet):
        raise ValueError(f"not a status packet: {packet.hex(' ')}")
    if checksum(packet[2:-1]) != packet[-1]:
        raise ValueError(f"bad checksum in {packet.hex(' ')}")
    return StatusPacket(packet[2], packet[4], bytes(packet[5:-1]))


__all__ = [name for name in dir() if name.isupper() and not name.startswith("_")] + [
    "StatusPacket", "build_packet", "checksum", "parse_status", "sync_write"]
