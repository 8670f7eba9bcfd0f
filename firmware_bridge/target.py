"""A firmware over the PC protocol: the request engine plus memory access and the optional parts.

``Target`` is what the ``sim://``, ``socket://`` and serial schemes open (see
``firmware_bridge.schemes.open_target``): a ``RequestEngine`` (handshake, requests, messages,
statistics) that implements ``api.LinkTarget``. Memory reads and writes are split to fit
``max_payload`` and pipelined; read-many packs as many ranges per request as fit. The parts the
firmware announces in HELLO are there, the others are ``None``: ``params`` (``ParamClient``),
``log`` (``LogClient``), ``status`` (``StatusClient``) and ``streams`` (``StreamService``).
Behind ``sim://`` the simulated body is ``body``. The humanoid's motion commands are an
extension: ``firmware_bridge.humanoid.motion_for(target)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import serial

from .api import ByteOrder
from .engine import PIPELINE_WINDOW, READER_POLL_S, LinkStats, RequestEngine
from .errors import BadReply, RemoteError
from .messages import LogClient, Notification, StatusClient, Subscription
from .params import ParamClient
from .protocol import (
    Capability,
    Command,
    MemRegion,
    Status,
    decode_mem_regions,
    encode_masked_write,
    encode_read_many,
    encode_read_mem,
    encode_write_mem,
)
from .stream import StreamService

if TYPE_CHECKING:
    from .sim.robot import SimRobot

__all__ = [
    "PIPELINE_WINDOW", "READER_POLL_S", "LinkStats", "Notification", "Subscription", "Target",
]

_FROM_PORT: Any = object()  # "not given": take it from the port, which may name it (sim://)


class Target(RequestEngine):
    """A firmware over one open port; see the module docstring. Thread-safe."""

    def __init__(
        self,
        port: serial.SerialBase,
        *,
        url: str = "",
        timeout: float = 1.0,
        retries: int = 2,
        on_message: Callable[[Notification], None] | None = None,
        body: SimRobot | None = _FROM_PORT,
        elf_path: Path | None = _FROM_PORT,
        map_path: Path | None = _FROM_PORT,
    ) -> None:
        self.body: SimRobot | None = getattr(port, "robot", None) if body is _FROM_PORT else body
        self.elf_path: Path | None = (getattr(port, "elf_path", None) if elf_path is _FROM_PORT
                                      else elf_path)
        self.map_path: Path | None = (getattr(port, "map_path", None) if map_path is _FROM_PORT
                                      else map_path)
        super().__init__(port, url=url, timeout=timeout, retries=retries, on_message=on_message)
        announced = self.hello.capabilities
        self.params: ParamClient | None = (
            ParamClient(self) if announced & Capability.PARAMETERS else None)
        self.log: LogClient | None = LogClient(self) if announced & Capability.LOG else None
        self.status: StatusClient | None = (
            StatusClient(self) if announced & Capability.STATUS else None)
        self.streams: StreamService | None = (
            StreamService(self) if announced & Capability.STREAMING else None)

    @property
    def capabilities(self) -> Capability:
        """What HELLO announces, plus ``SIMULATED_BODY`` when the link runs a body."""
        caps = Capability(self.hello.capabilities)
        if self.body is not None:  # the body is there whether or not the firmware says so
            caps |= Capability.SIMULATED_BODY
        return caps

    # --- MemoryTarget --------------------------------------------------------------------

    @property
    def byte_order(self) -> ByteOrder:
        return self.hello.byte_order

    @property
    def address_size(self) -> int:
        return self.hello.address_size

    @property
    def max_payload(self) -> int:
        return self.hello.max_payload

    def read_memory(self, address: int, length: int) -> bytes:
        if length < 0:
            raise ValueError(f"negative length {length}")
        if length == 0:
            return b""
        chunk = self.max_payload - 2
        end = address + length
        spans = [(a, min(chunk, end - a)) for a in range(address, end, chunk)]
        requests = [(Command.READ_MEM, encode_read_mem(a, n, self.address_size)) for a, n in spans]
        payloads = self.pipeline(requests)
        for (a, n), payload in zip(spans, payloads, strict=True):
            if len(payload) != n:  # a short reply must not pass for the values asked for
                raise BadReply("READ_MEM", f"reply of {len(payload)} byte(s) to a read of {n} "
                               f"at {a:#x}")
        return b"".join(payloads)

    def write_memory(self, address: int, data: bytes) -> None:
        data = bytes(data)
        if not data:
            return
        chunk = self.max_payload - self.address_size
        size = self.address_size
        requests = [
            (Command.WRITE_MEM, encode_write_mem(address + i, data[i : i + chunk], size))
            for i in range(0, len(data), chunk)
        ]
        for payload in self.pipeline(requests):
            if payload:
                raise BadReply("WRITE_MEM", f"reply carries {len(payload)} byte(s), expected none")

    def read_many(self, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
        """Read ranges in as few READ_MANY requests as ``max_payload`` allows, in order."""
        ranges = [(int(a), int(n)) for a, n in ranges]
        if any(n < 0 for _, n in ranges):
            raise ValueError("negative length in read_many")
        per_entry = self.address_size + 2
        reply_room = self.max_payload - 2
        batches: list[list[int]] = []  # indices into ranges; a lone oversize range reads alone
        current: list[int] = []
        used = 0
        for index, (_, length) in enumerate(ranges):
            if length > reply_room:
                if current:
                    batches.append(current)
                batches.append([index])
                current, used = [], 0
                continue
            full = (
                len(current) == 255
                or 1 + (len(current) + 1) * per_entry > self.max_payload
                or used + length > reply_room
            )
            if current and full:
                batches.append(current)
                current, used = [], 0
            current.append(index)
            used += length
        if current:
            batches.append(current)

        results: list[bytes] = [b""] * len(ranges)
        requests = []
        multi: list[list[int]] = []
        for batch in batches:
            if len(batch) == 1 and ranges[batch[0]][1] > reply_room:
                address, length = ranges[batch[0]]
                results[batch[0]] = self.read_memory(address, length)
                continue
            requests.append(
                (Command.READ_MANY, encode_read_many([ranges[i] for i in batch], self.address_size))
            )
            multi.append(batch)
        try:
            payloads = self.pipeline(requests)
        except RemoteError as exc:
            index = exc.request_index
            if exc.status == Status.OUT_OF_RANGE and exc.detail and index is not None:
                batch = multi[index]
                if exc.detail[0] >= len(batch):
                    raise BadReply("READ_MANY", f"OUT_OF_RANGE names range #{exc.detail[0]} "
                                   f"of a request of {len(batch)}") from None
                bad = batch[exc.detail[0]]
                address, length = ranges[bad]
                raise RemoteError(
                    exc.status,
                    f"read-many range #{bad} ({length} bytes at {address:#x}) is out of range",
                    bytes([bad & 0xFF]),
                ) from None
            raise
        for batch, payload in zip(multi, payloads, strict=True):
            expected = sum(ranges[i][1] for i in batch)
            if len(payload) != expected:
                raise BadReply("READ_MANY", f"reply of {len(payload)} byte(s) to {len(batch)} "
                               f"range(s) of {expected} byte(s) in all")
            offset = 0
            for i in batch:
                results[i] = payload[offset : offset + ranges[i][1]]
                offset += ranges[i][1]
        return results

    def masked_write(self, address: int, value: bytes, mask: bytes) -> bytes:
        data = encode_masked_write(address, bytes(value), bytes(mask), self.address_size)
        result = self.request(Command.MASKED_WRITE, data)
        if len(result) != len(value):
            raise BadReply("MASKED_WRITE", f"reply of {len(result)} byte(s), expected {len(value)}")
        return result

    def mem_regions(self) -> list[MemRegion]:
        """The memory regions the firmware lets us read or write (MEM_REGIONS)."""
        return decode_mem_regions(self.request(Command.MEM_REGIONS), self.address_size)
