"""Protocol requests to the lockstep board over its PC UART: :class:`HilLink`.

The same calls as :class:`~firmware_bridge.sim.direct.DirectLink` (``request``, ``status``,
``param_set``, ``read_memory``...), so a scenario drives both platforms alike. A request frame
is staged in the board's PC inbox while the guest stands at a stop and enters the PC UART's
receive ring as the guest resumes, at that exact instruction; the board keeps running in
lockstep (the body stepping with it) until the reply has come out of the UART. So a request
costs board time, as it would on a board, but the same in every run. Memory reads go through
the gdbstub while the guest is stopped: a consistent snapshot that costs the firmware nothing.
"""

from __future__ import annotations

from ..codec import FrameDecoder, encode_frame
from ..errors import ProtocolError, RemoteError
from ..protocol import Command, Hello, is_reply, parse_reply
from ..sim.direct import DirectLink
from .robot import HilRobot

#: Stops to wait for a reply: a few ms of board time is plenty for the main loop to answer.
REPLY_STOPS = 2000


class HilLink(DirectLink):
    """Synchronous requests to one :class:`HilRobot`'s firmware."""

    max_payload = 1024

    def __init__(self, robot: HilRobot) -> None:
        self.robot = robot
        self.library = None  # type: ignore[assignment]  # no in-process library here
        self._decoder = FrameDecoder()
        self._seq = 0
        self.messages_dropped = 0
        self._params = None
        self.hello = Hello.decode(self.request(Command.HELLO))

    def request(self, cmd: int, data: bytes = b"") -> bytes:
        seq = self._seq
        self._seq = (seq + 1) & 0xFF
        self.robot.pc_send(encode_frame(cmd, seq, data))
        for _ in range(REPLY_STOPS):
            self.robot.run_once()
            for frame in self._decoder.feed(self.robot.pc_take()):
                if not is_reply(frame.cmd):
                    self.messages_dropped += 1
                    continue
                reply = parse_reply(frame.cmd, frame.data)
                if reply.reqseq != seq:
                    continue
                if reply.status != 0:
                    raise RemoteError(reply.status, f"request {cmd:#04x} failed")
                return reply.payload
        raise ProtocolError(f"no reply to request {cmd:#04x} from the board")

    def read_memory(self, address: int, length: int) -> bytes:
        return self.robot.read_memory(address, length)
