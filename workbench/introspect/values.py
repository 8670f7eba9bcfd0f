"""Decoding, encoding and parsing of scalar values by C type and target byte order.

The leaf kinds are integers (any width, signed or not), ``bool``, ``char``, ``float``, ``double``,
``long double`` (x87 80-bit extended on x86, IEEE binary64 or binary128 elsewhere; x86's
``__float128`` is binary128 too), all read and written through a Python ``float``, so a value
beyond double precision is rounded to the nearest double on the way in and out), enums (shown
and accepted by name), pointers (hex) and bitfields, plus ``char`` arrays as strings. ``parse``
turns what a user typed into a value and refuses, with ``ValueInputError``, anything out of range
or of the wrong kind, before a single byte is encoded. Bitfield writes are expressed as the
value/mask pair of the protocol's masked write, in the target's byte order.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .types import (
    ATE_BOOLEAN,
    ATE_FLOAT,
    ATE_SIGNED_CHAR,
    ATE_UNSIGNED_CHAR,
    SIGNED_ENCODINGS,
    CType,
)

if TYPE_CHECKING:
    from decimal import Decimal

Scalar = int | float | bool | str


class ValueInputError(ValueError):
    """What the user typed does not fit the variable's type; nothing was written."""


@dataclass(frozen=True)
class Codec:
    byte_order: str  # "little" or "big"
    x87_long_double: bool = False

    # ----- classification -----
    @staticmethod
    def leaf_kind(ctype: CType) -> str:
        """int, bool, float, enum, pointer, or other (not a scalar)."""
        t = ctype.strip()
        if t.kind == "base":
            if t.encoding == ATE_BOOLEAN:
                return "bool"
            if t.encoding == ATE_FLOAT:
                return "float"
            return "int"
        if t.kind in ("enum", "pointer"):
            return t.kind
        return "other"

    @staticmethod
    def is_char(ctype: CType) -> bool:
        t = ctype.strip()
        return t.kind == "base" and t.size == 1 and (
            t.encoding in (ATE_SIGNED_CHAR, ATE_UNSIGNED_CHAR) or t.name == "char"
        )

    @staticmethod
    def is_text_array(ctype: CType) -> bool:
        """Whether an array reads as a string: its elements are ``char`` as written.

        A ``uint8_t`` array is a byte buffer, not a string, even though ``uint8_t`` is an
        ``unsigned char`` underneath, so an element type reached through a typedef does not count.
        """
        stripped = ctype.strip()
        if stripped.kind != "array" or stripped.target is None:
            return False
        element = stripped.target
        while element.kind == "qual" and element.target is not None:
            element = element.target
        return element.kind == "base" and Codec.is_char(element)

    @staticmethod
    def is_signed(ctype: CType) -> bool:
        t = ctype.strip()
        if t.kind == "enum":
            return t.signed
        return t.kind == "base" and t.encoding in SIGNED_ENCODINGS

    # ----- decode -----
    def _is_x87(self, ctype: CType, size: int) -> bool:
        """x87 extended precision: x86's ``long double`` (``__float128`` is IEEE binary128)."""
        if not self.x87_long_double or size not in (10, 12, 16):
            return False
        return size != 16 or "128" not in ctype.strip().name

    def decode(self, ctype: CType, data: bytes) -> Scalar:
        kind = self.leaf_kind(ctype)
        if kind == "float":
            return self._decode_float(data, self._is_x87(ctype, len(data)))
        raw = int.from_bytes(data, self.byte_order, signed=self.is_signed(ctype))
        if kind == "bool":
            return raw != 0
        return raw

    def decode_bits(self, ctype: CType, data: bytes, bit_offset: int, bit_size: int) -> Scalar:
        """A bitfield's value from the bytes starting at its containing byte."""
        raw = self._extract(data, bit_offset, bit_size)
        if self.is_signed(ctype) and raw >> (bit_size - 1) & 1:
            raw -= 1 << bit_size
        if self.leaf_kind(ctype) == "bool":
            return raw != 0
        return raw

    def _extract(self, data: bytes, bit_offset: int, bit_size: int) -> int:
        whole = int.from_bytes(data, self.byte_order)
        # Big-endian bit positions count from the MSB of the first byte.
        little = self.byte_order == "little"
        shift = bit_offset if little else len(data) * 8 - bit_offset - bit_size
        return (whole >> shift) & ((1 << bit_size) - 1)

    def _decode_float(self, data: bytes, x87: bool) -> float:
        order = "<" if self.byte_order == "little" else ">"
        if len(data) == 4:
            return struct.unpack(order + "f", data)[0]
        if len(data) == 8:
            return struct.unpack(order + "d", data)[0]
        if x87:
            return _x87_to_float(data[:10] if self.byte_order == "little" else data[-10:],
                                 self.byte_order)
        if len(data) == 16:
            return _binary128_to_float(data, self.byte_order)
        raise ValueInputError(f"cannot decode a {len(data)}-byte floating-point value")

    # ----- encode -----
    def encode(self, ctype: CType, value: Scalar) -> bytes:
        size = ctype.byte_size or 0
        kind = self.leaf_kind(ctype)
        if kind == "float":
            order = "<" if self.byte_order == "little" else ">"
            if size == 4:
                return struct.pack(order + "f", float(value))
            if size == 8:
                return struct.pack(order + "d", float(value))
            if self._is_x87(ctype, size):
                ext = _float_to_x87(float(value), self.byte_order)
                return ext + bytes(size - 10) if self.byte_order == "little" else bytes(
                    size - 10) + ext
            if size == 16:
                return _float_to_binary128(float(value), self.byte_order)
            raise ValueInputError(
                f"cannot encode a {size}-byte floating-point value ({ctype.spell()}): only 4-, "
                "8- and 16-byte IEEE formats and x87 extended precision are supported"
            )
        number = int(value)
        return number.to_bytes(size, self.byte_order, signed=number < 0)

    def bitfield_masks(
        self, value: int, bit_offset: int, bit_size: int, width: int
    ) -> tuple[bytes, bytes]:
        """Value and mask bytes of a masked write of ``width`` bytes at the containing byte."""
        little = self.byte_order == "little"
        shift = bit_offset if little else width * 8 - bit_offset - bit_size
        field_mask = ((1 << bit_size) - 1) << shift
        bits = (value & ((1 << bit_size) - 1)) << shift
        return bits.to_bytes(width, self.byte_order), field_mask.to_bytes(width, self.byte_order)

    # ----- user input -----
    def parse(self, ctype: CType, text: str, bit_size: int | None = None) -> Scalar:
        """Parse what a user typed for a leaf of this type; raise ``ValueInputError`` if wrong."""
        text = text.strip()
        kind = self.leaf_kind(ctype)
        t = ctype.strip()
        spelled = ctype.spell()
        if kind == "bool":
            lowered = text.lower()
            if lowered in ("true", "1"):
                return True
            if lowered in ("false", "0"):
                return False
            raise ValueInputError(f"{text!r} is not a bool (true/false/1/0)")
        if kind == "float":
            try:
                number = float(text)
            except ValueError:
                raise ValueInputError(f"{text!r} is not a number for {spelled}") from None
            if (t.size == 4 and math.isfinite(number)
                    and abs(number) > struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]):
                raise ValueInputError(f"{text} is out of range for {spelled}")
            return number
        if kind == "enum":
            by_name = {name: value for value, name in t.enumerators.items()}
            if text in by_name:
                return by_name[text]
            number = _parse_int(text, spelled, names=sorted(by_name))
            bits = (t.size or 4) * 8
        elif kind == "pointer":
            number = _parse_int(text, spelled)
            bits = (t.size or 8) * 8
            if not 0 <= number < 1 << bits:
                raise ValueInputError(f"{text} is out of range for {spelled}")
            return number
        elif kind == "int":
            if self.is_char(ctype) and len(text) == 3 and text[0] == text[2] == "'":
                number = ord(text[1])
            else:
                number = _parse_int(text, spelled)
            bits = (t.size or 4) * 8
        else:
            raise ValueInputError(f"a value of type {spelled} cannot be written as a whole")
        if bit_size is not None:
            bits = bit_size
        signed = self.is_signed(ctype)
        low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
        if not low <= number <= high:
            raise ValueInputError(
                f"{text} is out of range for {spelled}"
                + (f" : {bit_size}" if bit_size is not None else "")
                + f" ({low}..{high})"
            )
        return number

    def inexact(self, ctype: CType, text: str, value: Scalar) -> str | None:
        """Why a floating-point leaf cannot hold what was typed, naming what it will hold.

        ``None`` when the type holds it as well as its precision allows: ``0.1`` into a
        ``float`` is fine (rounded to the nearest float, as C does). Reported: an integer the
        significand cannot hold (``16777217`` into a ``float``), and a value below the normal
        range that underflows to zero or keeps fewer significant bits than the type's normal
        precision (``1e-50`` into a ``float``); a ``long double`` is written through a double.
        """
        if self.leaf_kind(ctype) != "float" or not math.isfinite(float(value)):
            return None
        from decimal import Decimal  # for writes only: a listing does without it

        spelled = ctype.spell()
        stored = float(self.decode(ctype, self.encode(ctype, value)))
        typed = _exact_number(text)
        if typed is None:
            return None
        if _is_integer_literal(text) and Decimal(stored) != typed:
            return f"{text} is an integer {spelled} cannot hold exactly: it is stored as {stored!r}"
        if typed != 0 and stored == 0:
            return f"{text} underflows {spelled}: it is stored as {stored!r}"
        precision = 24 if (ctype.byte_size or 0) == 4 else 53
        if typed != 0 and abs((Decimal(stored) - typed) / typed) > Decimal(2) ** -precision:
            return (f"{text} is below the normal range of {spelled} and loses precision: "
                    f"it is stored as {stored!r}")
        return None

    def format(self, ctype: CType, value: Scalar) -> str:
        kind = self.leaf_kind(ctype)
        t = ctype.strip()
        if kind == "enum" and isinstance(value, int):
            name = t.enumerators.get(value)
            return name if name is not None else f"{value} (no enumerator)"
        if kind == "pointer" and isinstance(value, int):
            return f"0x{value:x}"
        if kind == "bool":
            return "true" if value else "false"
        if kind == "float":
            return repr(float(value))
        return str(value)


def decode_string(data: bytes) -> str:
    """A ``char`` array's text: up to the first NUL, undecodable bytes escaped."""
    end = data.find(b"\0")
    chunk = data if end < 0 else data[:end]
    return chunk.decode("utf-8", "backslashreplace")


def encode_string(text: str, size: int) -> bytes:
    """A string for a ``char[size]``: it must fit with its terminating NUL."""
    raw = text.encode("utf-8")
    if len(raw) >= size:
        raise ValueInputError(
            f"string of {len(raw)} bytes does not fit in char[{size}] with its NUL"
        )
    return raw + bytes(size - len(raw))


def _exact_number(text: str) -> Decimal | None:
    """The decimal value as typed (not rounded to a double), or None if it is not one."""
    from decimal import Decimal, InvalidOperation

    try:
        number = Decimal(text.strip().replace("_", ""))
    except InvalidOperation:
        return None
    return number if number.is_finite() else None


def _is_integer_literal(text: str) -> bool:
    try:
        int(text.strip().replace("_", ""), 10)
    except ValueError:
        return False
    return True


def _parse_int(text: str, spelled: str, names: list[str] | None = None) -> int:
    cleaned = text.replace("_", "")
    try:
        return int(cleaned, 0)
    except ValueError:
        pass
    hint = f"; names: {', '.join(names)}" if names else ""
    raise ValueInputError(f"{text!r} is not an integer for {spelled}{hint}")


def _x87_to_float(data: bytes, order: str) -> float:
    value = int.from_bytes(data, order)
    mantissa = value & ((1 << 64) - 1)
    exponent = (value >> 64) & 0x7FFF
    sign = -1.0 if value >> 79 else 1.0
    if exponent == 0x7FFF:
        return sign * math.inf if mantissa << 1 == 0 else math.nan
    if exponent == 0:
        return sign * math.ldexp(mantissa, -16382 - 63)
    return sign * math.ldexp(mantissa, exponent - 16383 - 63)


def _float_to_x87(number: float, order: str) -> bytes:
    sign = 1 if math.copysign(1.0, number) < 0 else 0
    if math.isnan(number):
        value = (0x7FFF << 64) | (0xC000 << 48)
    elif math.isinf(number):
        value = (0x7FFF << 64) | (1 << 63)
    elif number == 0:
        value = 0
    else:
        # frexp: number = fraction * 2**exponent with 0.5 <= fraction < 1.
        fraction, exponent = math.frexp(abs(number))
        mantissa = int(fraction * (1 << 64))
        value = ((exponent - 1 + 16383) << 64) | mantissa
    value |= sign << 79
    return value.to_bytes(10, order)


def _float_to_binary128(number: float, order: str) -> bytes:
    """IEEE 754 binary128 of a double: exact, since every double is a normal binary128."""
    sign = 1 if math.copysign(1.0, number) < 0 else 0
    if math.isnan(number):
        value = (0x7FFF << 112) | (1 << 111)  # the quiet NaN
    elif math.isinf(number):
        value = 0x7FFF << 112
    elif number == 0:
        value = 0
    else:
        fraction, exponent = math.frexp(abs(number))  # fraction in [0.5, 1): 53 bits at most
        significand = int(math.ldexp(fraction, 113))  # exact: 113 bits hold the 53
        value = ((exponent - 1 + 16383) << 112) | (significand & ((1 << 112) - 1))
    value |= sign << 127
    return value.to_bytes(16, order)


def _binary128_to_float(data: bytes, order: str) -> float:
    value = int.from_bytes(data, order)
    mantissa = value & ((1 << 112) - 1)
    exponent = (value >> 112) & 0x7FFF
    sign = -1.0 if value >> 127 else 1.0
    if exponent == 0x7FFF:
        return sign * math.inf if mantissa == 0 else math.nan
    if exponent == 0:
        return sign * math.ldexp(mantissa, -16382 - 112)
    return sign * math.ldexp(mantissa | (1 << 112), exponent - 16383 - 112)
