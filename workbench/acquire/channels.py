"""Numeric columns out of raw sample bytes: one plotted variable as a numpy vector.

A stream delivers samples as an ``(n, sample_size)`` byte matrix and a poll delivers each
variable's bytes; ``ChannelDecoder`` turns the bytes of one variable (integer, bool, enum,
float, pointer or bitfield, in the target's byte order) into ``float64`` values for a whole
block at once, with numpy views instead of a Python loop per sample. Bitfields are read as
their containing bytes and shifted and masked on the host, with sign extension for signed
fields, exactly as the introspection codec decodes a single value. ``resolve_channels`` turns
the C paths asked for (``ChannelSpec``) into ``Channel``s: node, decoder and run-time address.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from workbench.introspect.leaf_values import read_length
from workbench.introspect.program import IntrospectError, Node
from workbench.introspect.values import Codec

if TYPE_CHECKING:
    from .session import Session


class NotPlottable(ValueError):
    """The variable is not a number (a string, a struct, an odd-sized type)."""


@dataclass(frozen=True)
class ChannelDecoder:
    length: int  # bytes read for the variable
    dtype: np.dtype
    bit_offset: int | None = None
    bit_size: int | None = None
    signed: bool = False

    @classmethod
    def for_node(cls, node: Node, codec: Codec) -> ChannelDecoder:
        kind = Codec.leaf_kind(node.type)
        length = read_length(node)
        if kind == "other" or not length:
            raise NotPlottable(f"{node.path} is not a number ({node.type.spell()})")
        order = "<" if codec.byte_order == "little" else ">"
        signed = Codec.is_signed(node.type)
        if node.is_bitfield:
            if length > 8:
                raise NotPlottable(f"{node.path}: a bitfield across {length} bytes")
            return cls(length, np.dtype(np.uint8), node.bit_offset or 0, node.bit_size or 0,
                       signed)
        if kind == "float":
            if length not in (4, 8):
                raise NotPlottable(f"{node.path}: {length}-byte floats are not plotted")
            return cls(length, np.dtype(f"{order}f{length}"))
        if length not in (1, 2, 4, 8):
            raise NotPlottable(f"{node.path}: {length}-byte integers are not plotted")
        letter = "i" if signed and kind == "int" else "u"
        return cls(length, np.dtype(f"{order}{letter}{length}"), signed=signed)

    def decode(self, raw: np.ndarray, order: str = "little") -> np.ndarray:
        """Values of an ``(n, length)`` uint8 matrix as float64."""
        raw = np.ascontiguousarray(raw[:, : self.length])
        if self.bit_size is None:
            return raw.view(self.dtype).reshape(-1).astype(np.float64)
        # Assemble the containing bytes into one integer per sample, then shift and mask.
        weights = np.arange(self.length, dtype=np.uint64) * 8
        if order == "big":
            weights = weights[::-1]
        whole = (raw.astype(np.uint64) << weights).sum(axis=1, dtype=np.uint64)
        shift = (self.bit_offset or 0) if order == "little" else (
            self.length * 8 - (self.bit_offset or 0) - self.bit_size)
        mask = np.uint64((1 << self.bit_size) - 1)
        value = ((whole >> np.uint64(shift)) & mask).astype(np.int64)
        if self.signed:
            sign = np.int64(1 << (self.bit_size - 1))
            value = np.where(value & sign, value - (sign << 1), value)
        return value.astype(np.float64)

    def decode_bytes(self, data: bytes, order: str = "little") -> float:
        """One value from its bytes (a poll's result)."""
        return float(self.decode(np.frombuffer(data, dtype=np.uint8).reshape(1, -1), order)[0])


@dataclass(frozen=True)
class ChannelSpec:
    """A variable to acquire: its C path and the divider of the control rate to stream it at."""

    path: str
    divider: int = 1


@dataclass
class Channel:
    path: str
    divider: int
    node: Node
    decoder: ChannelDecoder
    address: int  # run-time address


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
