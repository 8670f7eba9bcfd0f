"""Exceptions raised by the firmware bridge.

Every failure a caller can meet while talking to a target is one of these, so that the CLI
and the GUI can report it in one clear line: ``LinkError`` when the bytes cannot get through
(port gone, process killed, no answer in time), ``RemoteError`` when the firmware answered with
an error code, ``ProtocolError`` when what came back makes no sense. Two of them say more:
``BadReply`` (a ``ProtocolError``) is a reply that contradicts its request or the handshake's
limits and names the command ("READ_MEM: reply of 1 byte(s) to a read of 20 at 0x1000");
``TargetBusy`` (a ``LinkError``) is a firmware that serves another client and said so.
"""

from __future__ import annotations


class TargetError(Exception):
    """Base class of every error about a target."""


class LinkError(TargetError):
    """The link is down or did not deliver: closed port, dead peer, unreachable address."""


class RequestTimeout(LinkError):
    """No reply arrived in time, after all retries."""


class ProtocolError(TargetError):
    """The peer sent something that does not follow the protocol (bad handshake, short reply)."""


class BadReply(ProtocolError):
    """A reply that contradicts its request or the handshake's limits (length, count, field).

    ``command`` names the request it answered, so the message can say which one lied.
    """

    def __init__(self, command: str, message: str) -> None:
        super().__init__(f"{command}: {message}")
        self.command = command


class TargetBusy(LinkError):
    """The target serves another client and refused this one (POSIX firmware over TCP)."""


class RemoteError(TargetError):
    """The firmware refused a request with a status code (see docs/protocol.md)."""

    def __init__(self, status: int, message: str, detail: bytes = b"") -> None:
        super().__init__(message)
        self.status = status
        self.detail = detail
        # Set when the request was one of several sent together (a split read, read-many):
        # its position among them, so the caller can name the range that failed.
        self.request_index: int | None = None
