"""Typed reads and writes by C access path on a live or offline target.

``Session`` joins a ``Program`` to a ``MemoryTarget`` (opened by URL with
``firmware_bridge.schemes.open_target``): it adds the load bias (``hello.anchor_address``
minus the anchor symbol's ELF value, or a memory-only target's ``load_bias``), refuses a
target whose build-id differs from the ELF's unless forced, reads any node (a struct or array
comes back as a nested dict or list), and writes leaves: the value is parsed and range-checked
first, read-only variables are refused before anything is sent, bitfields go out as a masked
write, and every write is verified by reading it back. NaN and infinities are refused unless
allowed, enum values that name no enumerator unless forced; a value the type cannot hold
exactly, and a write into a variable that backs a registered parameter (found in the ELF's
``param_def_t`` tables, see ``param_table``), are let through with a warning. Paths may
follow pointers (``p->x``, ``*p``, ``(*p).x``, ``p[3]``): the pointer is read from the target
in its byte order and width, and its value, a run-time address, is used as it is (the load bias
applies to ELF addresses only). ``follow`` does one such step for a tree that opens a pointer node.
"""

from __future__ import annotations

import math
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any

from firmware_bridge.api import MemoryTarget
from firmware_bridge.errors import RemoteError
from workbench.introspect.program import IntrospectError, Node, Program
from workbench.introspect.values import Codec, ValueInputError, decode_string, encode_string

from .param_table import BackedParameter, backed_parameters, overlapping


class BuildMismatch(IntrospectError):
    """The running firmware is not the build the ELF describes."""


class WriteRefused(IntrospectError):
    """A write was refused before anything was sent (read-only, not a leaf, bad value)."""


@dataclass(frozen=True)
class WriteCheck:
    """A value checked for a write: what will be encoded, and what the user should hear."""

    value: Any  # the parsed scalar, or the encoded bytes of a string
    warnings: list[str]


class WriteNotVerified(IntrospectError):
    """The value read back after a write differs from the value written."""


def load_bias(program: Program, hello: Any) -> int:
    if hello is None:
        return 0
    symbol = getattr(hello, "anchor_symbol", "") or ""
    if not symbol:
        return 0
    value = program.symbols.get(symbol)
    if value is None:
        raise BuildMismatch(f"the ELF has no symbol {symbol!r} (the target's anchor)")
    return int(hello.anchor_address) - value


class Session(AbstractContextManager):
    """Reads and writes variables of ``program`` on ``target``."""

    def __init__(self, program: Program, target: MemoryTarget, *, force: bool = False) -> None:
        self.program = program
        self.target = target
        hello = getattr(target, "hello", None)
        build_id = bytes(getattr(hello, "build_id", b"") or b"") if hello is not None else b""
        if build_id and program.build_id and build_id != program.build_id and not force:
            raise BuildMismatch(
                f"target runs build {build_id.hex()}, the ELF is build {program.build_id.hex()}; "
                "use --force to go on anyway"
            )
        # Without a handshake's anchor, a memory-only link may know it (gdbserver's auxv).
        self.bias = load_bias(program, hello) if hello is not None else getattr(
            target, "load_bias", 0)
        order = getattr(target, "byte_order", program.byte_order)
        self.codec = Codec(order, program.codec.x87_long_double)
        self._parameters: list[BackedParameter] | None = None  # read on the first write
        self.last_warnings: list[str] = []  # of the last write

    def __exit__(self, *exc: object) -> None:
        return None

    # ----- reads -----
    def runtime_address(self, node: Node) -> int:
        """Where ``node`` lives on the target: its ELF address plus the load bias."""
        if node.address is None:
            raise IntrospectError(f"{node.path} has no storage ({node.variable.storage})")
        return node.address + self.bias

    def _read(self, address: int, length: int) -> bytes:
        chunk = max(1, self.target.max_payload - 16)
        parts = []
        for start in range(0, length, chunk):
            parts.append(self.target.read_memory(address + start, min(chunk, length - start)))
        return b"".join(parts)

    def resolve(self, path: str) -> Node:
        """The node at ``path``, following pointers through the target where the path says so."""
        return self.program.resolve(path, follow=self.follow)

    def pointer_value(self, node: Node) -> int:
        """The run-time address a pointer node holds, read from the target."""
        self.program.pointer_target(node)  # refuses void and function pointers first
        size = node.size or self.program.address_size
        return int.from_bytes(self._read(self.runtime_address(node), size), self.codec.byte_order)

    def follow(self, node: Node, index: int = 0) -> Node:
        """The object pointer ``node`` points to (``index`` elements further on, as ``p[i]``).

        Raises ``IntrospectError`` for a pointer that cannot be followed (``void *``, function
        pointer, incomplete type), is NULL, or points where the target has no memory.
        """
        value = self.pointer_value(node)
        pointee = self.program.pointee(node, value, self.bias, index)
        try:
            self._read(self.runtime_address(pointee), 1)
        except RemoteError as exc:
            raise IntrospectError(
                f"{node.path} points to 0x{value:x}, which the target cannot read ({exc})"
            ) from None
        return pointee

    def read(self, path: str, max_elements: int = 256) -> Any:
        return self.read_node(self.resolve(path), max_elements)

    def read_node(self, node: Node, max_elements: int = 256) -> Any:
        """The value of ``node``: a scalar, a string, or a nested dict/list for a struct/array."""
        length = _bitfield_width(node) if node.is_bitfield else node.size
        if length is None:
            raise IntrospectError(f"{node.path} has an incomplete type ({node.type.spell()})")
        try:
            data = self._read(self.runtime_address(node), length)
        except RemoteError as exc:
            if not node.through_pointer:
                raise
            raise IntrospectError(f"{node.path}: the target cannot read it ({exc})") from None
        return self._decode(node, data, node.address or 0, max_elements)

    def _decode(self, node: Node, data: bytes, base: int, max_elements: int = 256) -> Any:
        """Value of ``node`` from ``data``, whose first byte is at ELF address ``base``."""
        start = (node.address or 0) - base
        stripped = node.type.strip()
        if node.is_bitfield:
            width = _bitfield_width(node)
            return self.codec.decode_bits(
                node.type, data[start : start + width], node.bit_offset or 0, node.bit_size or 0
            )
        if self.codec.is_text_array(node.type):
            return decode_string(data[start : start + (node.size or 0)])
        if stripped.kind == "array":
            return [self._decode(c, data, base, max_elements)
                    for c in self.program.children(node, max_elements)]
        if stripped.kind in ("struct", "union"):
            return {c.path.rsplit(".", 1)[1]: self._decode(c, data, base, max_elements)
                    for c in self.program.children(node, max_elements)}
        return self.codec.decode(node.type, data[start : start + (node.size or 0)])

    def format(self, path: str | Node, value: Any) -> str:
        node = path if isinstance(path, Node) else self.resolve(path)
        if isinstance(value, dict | list | str):
            return str(value)
        return self.codec.format(node.type, value)

    # ----- writes -----
    def check(
        self, node: Node, text: str, *, allow_nonfinite: bool = False, force: bool = False
    ) -> WriteCheck:
        """Parse and check ``text`` for ``node`` without sending anything.

        Raises ``WriteRefused`` for a read-only node, a value of the wrong kind or out of range,
        NaN or an infinity (unless ``allow_nonfinite``) and an enum value that names no
        enumerator (unless ``force``). Warns (in the result) when the type cannot hold the
        value exactly and when the node shares bytes with a registered parameter's variable:
        writing it directly sidesteps the parameter's range check.
        """
        var = node.variable
        if var.read_only or self.program.type_of(var).is_read_only or node.type.is_read_only:
            raise WriteRefused(f"{node.path} is read-only ({var.section or 'const'}); not written")
        warnings = self._parameter_warnings(node)
        if self.codec.is_text_array(node.type):
            try:
                return WriteCheck(encode_string(_unquote(text), node.size or 0), warnings)
            except ValueInputError as exc:
                raise WriteRefused(f"{node.path}: {exc}; not written") from None
        kind = Codec.leaf_kind(node.type)
        if kind == "other":
            raise WriteRefused(f"{node.path} is a {node.type.spell()}; write one of its leaves")
        try:
            value = self.codec.parse(node.type, text, node.bit_size)
        except ValueInputError as exc:
            raise WriteRefused(f"{node.path}: {exc}; not written") from None
        if kind == "float" and not math.isfinite(value) and not allow_nonfinite:
            typed = text.strip().lower().lstrip("+-")
            why = ("is not a finite number" if typed in ("nan", "inf", "infinity")
                   else f"is out of range for {node.type.spell()}")
            raise WriteRefused(
                f"{node.path}: {text.strip()} {why}; not written "
                "(--allow-nonfinite lets it through)"
            )
        if kind == "enum" and not force:
            names = node.type.strip().enumerators
            if value not in names:
                raise WriteRefused(
                    f"{node.path}: {value} is not a value of {node.type.spell()} "
                    f"({', '.join(names.values()) or 'no enumerators'}); not written "
                    "(--force writes it anyway)"
                )
        inexact = self.codec.inexact(node.type, text, value)
        if inexact is not None:
            warnings.append(f"{node.path}: {inexact}")
        return WriteCheck(value, warnings)

    def backing_parameters(self, node: Node) -> list[BackedParameter]:
        """The registered parameters whose variable shares a byte with ``node``."""
        if self._parameters is None:
            self._parameters = backed_parameters(self.program)
        if node.address is None:
            return []
        size = _bitfield_width(node) if node.is_bitfield else (node.size or 1)
        return overlapping(self._parameters, node.address, size)

    def _parameter_warnings(self, node: Node) -> list[str]:
        found = self.backing_parameters(node)
        if not found:
            return []
        names = ", ".join(p.name for p in found)
        noun = "parameter" if len(found) == 1 else "parameters"
        return [f"{node.path} backs the registered {noun} {names}: this write bypasses its "
                "range check (`workbench params URL NAME=VALUE` checks it)"]

    def write(
        self, path: str, text: str, *, allow_nonfinite: bool = False, force: bool = False
    ) -> Any:
        """Parse, check, write and verify; return the value read back.

        The check's warnings are left in ``last_warnings``.
        """
        return self.write_node(
            self.resolve(path), text, allow_nonfinite=allow_nonfinite, force=force
        )

    def write_node(
        self, node: Node, text: str, *, allow_nonfinite: bool = False, force: bool = False
    ) -> Any:
        """Like ``write`` for a node already resolved (e.g. one reached by ``follow``)."""
        path = node.path
        checked = self.check(node, text, allow_nonfinite=allow_nonfinite, force=force)
        self.last_warnings = checked.warnings
        address = self.runtime_address(node)
        if self.codec.is_text_array(node.type):
            data = checked.value
            self.target.write_memory(address, data)
            return self._verify(path, data, self.target.read_memory(address, len(data)))
        value = checked.value
        if node.is_bitfield:
            width = _bitfield_width(node)
            if width > 8:
                raise WriteRefused(f"{node.path} spans {width} bytes; a masked write takes 8")
            bits, mask = self.codec.bitfield_masks(
                int(value), node.bit_offset or 0, node.bit_size or 0, width
            )
            self.target.masked_write(address, bits, mask)
            back = self.target.read_memory(address, width)
            got = self.codec.decode_bits(node.type, back, node.bit_offset or 0, node.bit_size or 0)
            if got != value:
                raise WriteNotVerified(f"{node.path}: wrote {value}, read back {got}")
            return got
        data = self.codec.encode(node.type, value)
        self.target.write_memory(address, data)
        back = self.target.read_memory(address, len(data))
        self._verify(path, data, back)
        return self.codec.decode(node.type, back)

    @staticmethod
    def _verify(path: str, sent: bytes, back: bytes) -> bytes:
        if sent != back:
            raise WriteNotVerified(f"{path}: wrote {sent.hex()}, read back {back.hex()}")
        return back


def _bitfield_width(node: Node) -> int:
    return ((node.bit_offset or 0) + (node.bit_size or 0) + 7) // 8


def _unquote(text: str) -> str:
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "\"'":
        return text[1:-1]
    return text
