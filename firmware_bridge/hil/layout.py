"""The board's lockstep block ``cm_hil`` (firmware/platform/cortex_m/cm_hil.h), byte by byte.

The host writes the block through the gdbstub while the guest stands at its breakpoint, so
the offsets must match the C struct exactly; :func:`check_size` compares them with the size
the ELF gives the symbol, which catches a struct changed on one side only.
"""

from __future__ import annotations

import struct

MAGIC = 0x4C494821
ADC_QUEUE = 16
ADC_CHANNELS = 8
RX_SIZE = 128
PC_SIZE = 1024
BUSES = 2

HALT_BOOT, HALT_CYCLE, HALT_ADC, HALT_BUS = 1, 2, 3, 4

OFF_MAGIC = 0
OFF_ENABLED = 4
OFF_HALTS = 8
OFF_ADC_HEAD = 12
OFF_ADC_COUNT = 16
OFF_PC_LEN = 20
OFF_ADC = 24
RX_STRIDE = 16 + RX_SIZE
OFF_RX = OFF_ADC + ADC_QUEUE * ADC_CHANNELS * 2
OFF_PC = OFF_RX + BUSES * RX_STRIDE
SIZE = OFF_PC + PC_SIZE


class LayoutError(RuntimeError):
    """The image's ``cm_hil`` is not the block this host knows."""


def check_size(symbol_size: int) -> None:
    if symbol_size != SIZE:
        raise LayoutError(f"cm_hil has {symbol_size} bytes in the ELF, the host expects {SIZE}: "
                          "cm_hil.h and firmware_bridge/hil/layout.py disagree")


def adc_block(rows: list[list[int]] | list[tuple[int, ...]], pc_len: int) -> bytes:
    """head = 0, count, pc_len, then the rows (channels past the given ones at mid-scale)."""
    if len(rows) > ADC_QUEUE:
        raise ValueError(f"at most {ADC_QUEUE} ADC samples at once, not {len(rows)}")
    out = bytearray(struct.pack("<III", 0, len(rows), pc_len))
    for row in rows:
        values = [int(v) for v in row][:ADC_CHANNELS]
        values += [512] * (ADC_CHANNELS - len(values))
        out += struct.pack(f"<{ADC_CHANNELS}H", *values)
    return bytes(out)


def rx_block(due_raw: int, data: bytes) -> bytes:
    """A staged reply: due, len, next = 0, armed = 1, then the bytes."""
    if len(data) > RX_SIZE:
        raise ValueError(f"a staged reply holds at most {RX_SIZE} bytes, not {len(data)}")
    return struct.pack("<IIII", due_raw & 0xFFFFFFFF, len(data), 0, 1) + data


def rx_offset(bus: int) -> int:
    return OFF_RX + bus * RX_STRIDE
