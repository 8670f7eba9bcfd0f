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
from .errors import BadReply, RemoteError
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
        ptype = _param_type(r.u8(), "PARAM_INFO")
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
            name=_param_name(r),
            unit=r.text8(),
            description=r.text8(),
        )._checked(r)

    def _checked(self, r: PayloadReader) -> ParamInfo:
        r.done()
        if not self.name:
            raise BadReply("PARAM_INFO", f"parameter {self.id} has an empty name")
        return self


def _param_name(r: PayloadReader) -> str:
    name = r.text8()
    if not name.isascii() or not name.isprintable():
        raise BadReply("PARAM_INFO", f"parameter name {name!r} is not printable ASCII")
    return name


@dataclass(frozen=True, slots=True)
class ParamValue:
    id: int
    type: ParamType
    value: bool | int | float

    @classmethod
    def decode(cls, payload: bytes, command: str = "PARAM value") -> ParamValue:
        r = PayloadReader(payload, command)
        pid = r.u16()
        ptype = _param_type(r.u8(), command)
        value = cls(pid, ptype, ptype.decode(r.take(ptype.size)))
        r.done()
        return value

    def expect(self, command: str, pid: int, ptype: ParamType | None) -> ParamValue:
        """This value, if it answers a request about ``pid`` (of ``ptype``, where known)."""
        if self.id != pid:
            raise BadReply(command, f"reply about parameter {self.id}, asked about {pid}")
        if ptype is not None and self.type is not ptype:
            raise BadReply(command, f"parameter {pid} is of type {self.type.name.lower()} here, "
                           f"{ptype.name.lower()} in its PARAM_INFO")
        return self


def _param_type(code: int, command: str) -> ParamType:
    try:
        return ParamType(code)
    except ValueError:
        raise BadReply(command, f"unknown parameter type {code}") from None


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
            raise BadReply("PARAM_COUNT", f"reply of {len(reply)} byte(s), expected 2")
        return int.from_bytes(reply, "little")

    def info(self, key: ParamKey) -> ParamInfo:
        """Metadata and current value of one parameter, by ID or name."""
        if isinstance(key, str):
            key = self._by_name_of(key).id
        info = ParamInfo.decode(self._engine.request(Command.PARAM_INFO, encode_param_id(key)))
        if info.id != key:
            raise BadReply("PARAM_INFO", f"reply about parameter {info.id}, asked about {key}")
        with self._lock:
            self._by_id[info.id] = info
        return info

    def list(self) -> list[ParamInfo]:
        count = self.count()
        if count:
            # Ask for the last ID first: a count the table does not have ends here, after one
            # request, not after as many as the count claims.
            try:
                self.info(count - 1)
            except RemoteError as exc:
                if exc.status != Status.UNKNOWN_PARAM:
                    raise
                raise BadReply("PARAM_COUNT", f"the firmware counts {count} parameters but "
                               f"has no parameter {count - 1}") from None
        requests = [(Command.PARAM_INFO, encode_param_id(i)) for i in range(count)]
        infos = [ParamInfo.decode(payload) for payload in self._engine.pipeline(requests)]
        names: set[str] = set()
        for pid, info in enumerate(infos):
            if info.id != pid:
                raise BadReply("PARAM_INFO", f"reply about parameter {info.id}, asked about {pid}")
            if info.name in names:
                raise BadReply("PARAM_INFO", f"two parameters are named {info.name!r}")
            names.add(info.name)
        with self._lock:
            self._by_id = {info.id: info for info in infos}
            self._by_name = {info.name: info for info in infos}
        return infos

    def get(self, key: ParamKey) -> ParamScalar:
        pid = self._id_of(key)
        reply = self._engine.request(Command.PARAM_GET, encode_param_id(pid))
        with self._lock:
            info = self._by_id.get(pid)
        known = info.type if info is not None else None
        return ParamValue.decode(reply, "PARAM_GET").expect("PARAM_GET", pid, known).value

    def set(self, key: ParamKey, value: ParamScalar) -> ParamScalar:
        """Set a parameter; returns the value as stored. ``ValueError`` if it cannot be encoded."""
        pid = self._id_of(key)
        with self._lock:
            info = self._by_id.get(pid)
        if info is None:
            info = self.info(pid)
        payload = encode_param_set(pid, info.type, value)
        reply = ParamValue.decode(self._engine.request(Command.PARAM_SET, payload), "PARAM_SET")
        return reply.expect("PARAM_SET", pid, info.type).value

    def save(self) -> None:
        """Write the persistent parameters to the firmware's storage."""
        _expect_empty("PARAM_SAVE", self._engine.request(Command.PARAM_SAVE))

    def load(self) -> None:
        """Read the persistent parameters back from storage."""
        _expect_empty("PARAM_LOAD", self._engine.request(Command.PARAM_LOAD))

    def defaults(self) -> None:
        """Set every parameter to its default (storage is untouched until ``save``)."""
        _expect_empty("PARAM_DEFAULTS", self._engine.request(Command.PARAM_DEFAULTS))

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


def _expect_empty(command: str, reply: bytes) -> None:
    if reply:
        raise BadReply(command, f"reply carries {len(reply)} byte(s), expected none")
