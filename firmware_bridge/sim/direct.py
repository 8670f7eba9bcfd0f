"""Protocol requests to the simulated robot without a thread or a clock: for scripted runs.

A scenario has to act at exact simulated times, which a link with its own pacing thread cannot
promise. :class:`DirectLink` writes a request frame into the library's UART FIFO, lets the
firmware's main loop run without moving virtual time (``advance_us(0)``), and decodes the reply
from the output FIFO, so a parameter write lands at the instant the timeline says, the same in
every run. Unsolicited LOG and STATUS frames met on the way are counted and dropped. Errors
raise the same exceptions as :class:`~firmware_bridge.target.Target`.
"""

from __future__ import annotations

from ..codec import FrameDecoder, encode_frame
from ..errors import ProtocolError, RemoteError
from ..params import ParamInfo, ParamValue, encode_param_id, encode_param_set
from ..protocol import (
    Command,
    Hello,
    StatusRecord,
    encode_masked_write,
    encode_read_mem,
    is_reply,
    parse_reply,
)
from .library import SimLibrary

ParamScalar = bool | int | float


class DirectLink:
    """Synchronous requests straight into one initialised :class:`SimLibrary`."""

    def __init__(self, library: SimLibrary) -> None:
        self.library = library
        self._decoder = FrameDecoder()
        self._seq = 0
        self.messages_dropped = 0
        self._params: dict[str, ParamInfo] | None = None
        self.hello = Hello.decode(self.request(Command.HELLO))

    def request(self, cmd: int, data: bytes = b"") -> bytes:
        """One request; its reply payload, or ``RemoteError`` for an error status."""
        seq = self._seq
        self._seq = (seq + 1) & 0xFF
        wire = encode_frame(cmd, seq, data)
        if self.library.pc_to_fw(wire) != len(wire):
            raise ProtocolError("the firmware's receive FIFO is full")
        # Two passes of the main loop at the same instant: one takes the request, the next
        # flushes anything it could not send at once.
        for _ in range(2):
            self.library.advance_us(0)
            for frame in self._decoder.feed(self.library.fw_to_pc()):
                if not is_reply(frame.cmd):
                    self.messages_dropped += 1
                    continue
                reply = parse_reply(frame.cmd, frame.data)
                if reply.reqseq != seq:
                    continue
                if reply.status != 0:
                    raise RemoteError(reply.status, f"request {cmd:#04x} failed")
                return reply.payload
        raise ProtocolError(f"no reply to request {cmd:#04x}")

    def status(self) -> StatusRecord:
        return StatusRecord.decode(self.request(Command.STATUS_GET))

    def param_info(self, name: str) -> ParamInfo:
        if self._params is None:
            count = int.from_bytes(self.request(Command.PARAM_COUNT), "little")
            infos = [ParamInfo.decode(self.request(Command.PARAM_INFO, encode_param_id(i)))
                     for i in range(count)]
            self._params = {info.name: info for info in infos}
        try:
            return self._params[name]
        except KeyError:
            raise KeyError(f"the firmware has no parameter named {name!r}") from None

    def param_set(self, name: str, value: ParamScalar) -> ParamScalar:
        info = self.param_info(name)
        payload = encode_param_set(info.id, info.type, value)
        return ParamValue.decode(self.request(Command.PARAM_SET, payload)).value

    def param_get(self, name: str) -> ParamScalar:
        info = self.param_info(name)
        return ParamValue.decode(self.request(Command.PARAM_GET, encode_param_id(info.id))).value

    def read_memory(self, address: int, length: int) -> bytes:
        data = encode_read_mem(address, length, self.hello.address_size)
        return self.request(Command.READ_MEM, data)

    def masked_write(self, address: int, value: bytes, mask: bytes) -> bytes:
        data = encode_masked_write(address, value, mask, self.hello.address_size)
        return self.request(Command.MASKED_WRITE, data)
