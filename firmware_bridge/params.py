"""The firmware's parameter table over the PC protocol: its codecs and a target's ``params`` part.

The codecs translate PARAM_* payloads: a parameter's type (``ParamType``, how its value is
packed), its metadata (``ParamInfo``) and a value (``ParamValue``). ``ParamClient`` speaks the
requests (docs/protocol.md, "Parameters") through one request engine: count, metadata, the
whole list (pipelined), get and set by ID or name, and save, load and defaults of the
persistent ones. Names are resolved through the list, fetched once on first use; a set encodes
the value by the parameter's type and raises ``ValueError`` before anything is sent when it
does not fit.
"""

from __future__ import annotations

import enum
import math
import struct
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .api import ParamKey, ParamScalar
from .errors import ProtocolError, RemoteError
from .protocol import Command, PayloadReader, Status

if TYPE_CHECKING:
    from .engine import RequestEngine


class ParamType(enum.IntEnum):
    BOOL = 0
    U8 = 1
    I8 = 2
    U16 = 3
    I16 = 4
    U32 = 5
    I32 = 6
    F32 = 7

    @property
    def struct(self) -> struct.Struct:
        return _PARAM_STRUCTS[self]

    @property
    def size(self) -> int:
        return _PARAM_STRUCTS[self].size

    @property
    def is_float(self) -> bool:
        return self is ParamType.F32

    def decode(self, raw: bytes) -> bool | int | float:
        (value,) = self.struct.unpack(raw)
        return bool(value) if self is ParamType.BOOL else value

    def encode(self, value: bool | int | float) -> bytes:
        """The value's wire bytes; ``ValueError`` if it does not fit the type."""
        if self is ParamType.F32:
            number = float(value)
            if math.isnan(number):
                raise ValueError("NaN is not a valid parameter value")
            try:
                return self.struct.pack(number)
            except (struct.error, OverflowError) as exc:
                raise ValueError(f"{value!r} does not fit a 32-bit float") from exc
        if isinstance(value, float):
            if not value.is_integer():
                raise ValueError(f"{value!r} is not an integer ({self.name.lower()} parameter)")
            value = int(value)
        if self is ParamType.BOOL and value not in (0, 1):
            raise ValueError(f"{value!r} is not a boolean (0 or 1)")
        try:
            return self.struct.pack(int(value))
        except struct.error as exc:
            raise ValueError(f"{value!r} does not fit type {self.name.lower()}") from exc


_PARAM_STRUCTS = {
    ParamType.BOOL: struct.Struct("<B"),
    ParamType.U8: struct.Struct("<B"),
    ParamType.I8: struct.Struct("<b"),
    ParamType.U16: struct.Struct("<H"),
    ParamType.I16: struct.Struct("<h"),
    ParamType.U32: struct.Struct("<I"),
    ParamType.I32: struct.Struct("<i"),
    ParamType.F32: struct.Struct("<f"),
}


@dataclass(frozen=True, slots=True)
class ParamInfo:
    id: int
    type: ParamType
    read_only: bool
    persistent: bool
    value: bool | int | float
    minimum: bool | int | float
    maximum: bool | int | float
    default: bool | int | float
    name: str
    unit: str
    description: str

    @classmethod
    def decode(cls, payload: bytes) -> ParamInfo:
        r = PayloadReader(payload, "PARAM_INFO")
        pid = r.u16()
        ptype = _param_type(r.u8())
        flags = r.u8()
        value, minimum, maximum, default = (ptype.decode(r.take(ptype.size)) for _ in range(4))
        return cls(
            id=pid,
            type=ptype,
            read_only=bool(flags & 1),
            persistent=bool(flags & 2),
            value=value,
            minimum=minimum,
            maximum=maximum,
            default=default,
            name=r.text8(),
            unit=r.text8(),
            description=r.text8(),
        )


@dataclass(frozen=True, slots=True)
class ParamValue:
    id: int
    type: ParamType
    value: bool | int | float

    @classmethod
    def decode(cls, payload: bytes) -> ParamValue:
        r = PayloadReader(payload, "PARAM value")
        pid = r.u16()
        ptype = _param_type(r.u8())
        return cls(pid, ptype, ptype.decode(r.take(ptype.size)))


def _param_type(code: int) -> ParamType:
    try:
        return ParamType(code)
    except ValueError:
        raise ProtocolError(f"unknown parameter type {code}") from None


def encode_param_id(pid: int) -> bytes:
    if not 0 <= pid <= 0xFFFF:
        raise ValueError(f"parameter id {pid} out of range")
    return struct.pack("<H", pid)


def encode_param_set(pid: int, ptype: ParamType, value: bool | int | float) -> bytes:
    return encode_param_id(pid) + ptype.encode(value)


class ParamClient:
    """Parameters of one target; see the module docstring. Thread-safe."""

    def __init__(self, engine: RequestEngine) -> None:
        self._engine = engine
        self._lock = threading.Lock()
        self._by_id: dict[int, ParamInfo] = {}
        self._by_name: dict[str, ParamInfo] | None = None

    def count(self) -> int:
        reply = self._engine.request(Command.PARAM_COUNT)
        if len(reply) != 2:
            raise ProtocolError(f"PARAM_COUNT reply of {len(reply)} bytes, expected 2")
        return int.from_bytes(reply, "little")

    def info(self, key: ParamKey) -> ParamInfo:
        """Metadata and current value of one parameter, by ID or name."""
        if isinstance(key, str):
            key = self._by_name_of(key).id
        info = ParamInfo.decode(self._engine.request(Command.PARAM_INFO, encode_param_id(key)))
        with self._lock:
            self._by_id[info.id] = info
        return info

    def list(self) -> list[ParamInfo]:
        count = self.count()
        requests = [(Command.PARAM_INFO, encode_param_id(i)) for i in range(count)]
        infos = [ParamInfo.decode(payload) for payload in self._engine.pipeline(requests)]
        with self._lock:
            self._by_id = {info.id: info for info in infos}
            self._by_name = {info.name: info for info in infos}
        return infos

    def get(self, key: ParamKey) -> ParamScalar:
        pid = self._id_of(key)
        reply = self._engine.request(Command.PARAM_GET, encode_param_id(pid))
        return ParamValue.decode(reply).value

    def set(self, key: ParamKey, value: ParamScalar) -> ParamScalar:
        """Set a parameter; returns the value as stored. ``ValueError`` if it cannot be encoded."""
        pid = self._id_of(key)
        with self._lock:
            info = self._by_id.get(pid)
        if info is None:
            info = self.info(pid)
        payload = encode_param_set(pid, info.type, value)
        return ParamValue.decode(self._engine.request(Command.PARAM_SET, payload)).value

    def save(self) -> None:
        """Write the persistent parameters to the firmware's storage."""
        self._engine.request(Command.PARAM_SAVE)

    def load(self) -> None:
        """Read the persistent parameters back from storage."""
        self._engine.request(Command.PARAM_LOAD)

    def defaults(self) -> None:
        """Set every parameter to its default (storage is untouched until ``save``)."""
        self._engine.request(Command.PARAM_DEFAULTS)

    def _id_of(self, key: ParamKey) -> int:
        return self._by_name_of(key).id if isinstance(key, str) else int(key)

    def _by_name_of(self, name: str) -> ParamInfo:
        if self._by_name is None:
            self.list()
        assert self._by_name is not None
        try:
            return self._by_name[name]
        except KeyError:
            raise RemoteError(Status.UNKNOWN_PARAM, f"no parameter named {name!r}") from None
