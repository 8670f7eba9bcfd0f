"""Reading, showing and classifying single variables for the tree and the watch list.

A *leaf* is what one table cell shows: a scalar, enum, pointer, bitfield or a ``char`` array
(shown as a string). These helpers turn the bytes read for a leaf into its value and format
it in one of the display formats (decimal, hex, binary, float, enum name), optionally scaled,
using the codec of the introspection ``Session``, and say whether a node may be edited.
"""

from __future__ import annotations

import math
from typing import Any

from workbench.introspect.program import Node
from workbench.introspect.values import Codec, decode_string

FORMATS = ("auto", "decimal", "hex", "binary", "float", "enum")


def read_length(node: Node) -> int | None:
    """Bytes to read for ``node``: a bitfield's containing bytes, else its size."""
    if node.is_bitfield:
        return ((node.bit_offset or 0) + (node.bit_size or 0) + 7) // 8
    return node.size


def is_char_array(node: Node) -> bool:
    """Whether the node is text: an array of plain ``char`` (see ``Codec.is_text_array``)."""
    return Codec.is_text_array(node.type)


def is_leaf(node: Node) -> bool:
    """Whether one cell can show (and one edit can write) the whole node."""
    return is_char_array(node) or Codec.leaf_kind(node.type) != "other"


def is_read_only(node: Node) -> bool:
    return bool(node.variable.read_only or node.type.is_read_only)


def is_editable(node: Node) -> bool:
    return is_leaf(node) and not is_read_only(node) and node.address is not None


def decode_leaf(codec: Codec, node: Node, data: bytes) -> Any:
    """The value of a leaf from the bytes read at its address (``read_length`` of them)."""
    if node.is_bitfield:
        return codec.decode_bits(node.type, data, node.bit_offset or 0, node.bit_size or 0)
    if is_char_array(node):
        return decode_string(data)
    return codec.decode(node.type, data[: node.size or 0])


def numeric(value: Any) -> float | None:
    """The value as a number for scaling and min/max, or ``None`` for strings."""
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, int | float):
        return float(value)
    return None


def format_leaf(
    codec: Codec,
    node: Node,
    value: Any,
    fmt: str = "auto",
    scale: float = 1.0,
    offset: float = 0.0,
) -> str:
    """Text of ``value`` in display format ``fmt``; scale and offset apply to numbers."""
    if isinstance(value, str):
        return repr(value)
    kind = Codec.leaf_kind(node.type)
    scaled = scale != 1.0 or offset != 0.0
    if fmt in ("hex", "binary") and isinstance(value, int | bool) and not scaled:
        bits = node.bit_size or (node.size or 1) * 8
        raw = int(value) & ((1 << bits) - 1)  # two's complement for negatives
        if fmt == "hex":
            return f"0x{raw:0{(bits + 3) // 4}x}"
        return f"0b{raw:0{bits}b}"
    if scaled and (number := numeric(value)) is not None:
        return _float_text(number * scale + offset)
    if fmt == "float" and (number := numeric(value)) is not None:
        return _float_text(number)
    if fmt == "decimal" and kind in ("enum", "bool", "pointer"):
        return str(int(value))
    if fmt == "enum" and kind != "enum":
        fmt = "auto"
    if kind == "float":
        return _float_text(float(value))
    return codec.format(node.type, value)


def _float_text(number: float) -> str:
    if math.isnan(number) or math.isinf(number):
        return str(number)
    return f"{number:.6g}"
