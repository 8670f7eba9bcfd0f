"""The firmware's parameter table over the PC protocol: a target's ``params`` part.

``ParamClient`` speaks the PARAM_* requests (docs/protocol.md, "Parameters") through one
request engine: count, metadata, the whole list (pipelined), get and set by ID or name, and
save, load and defaults of the persistent ones. Names are resolved through the list, fetched
once on first use; a set encodes the value by the parameter's type and raises ``ValueError``
before anything is sent when it does not fit.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

from .api import ParamKey, ParamScalar
from .errors import ProtocolError, RemoteError
from .protocol import (
    Command,
    ParamInfo,
    ParamValue,
    Status,
    encode_param_id,
    encode_param_set,
)

if TYPE_CHECKING:
    from .engine import RequestEngine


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
