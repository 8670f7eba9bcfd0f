"""The request engine of a link over the PC protocol: handshake, requests, messages, statistics.

``RequestEngine`` takes an open pyserial port, starts a reader thread that decodes frames,
and does HELLO. Requests from any thread are matched to replies by (command, REQSEQ), so
several may be in flight at once; ``pipeline`` keeps up to ``PIPELINE_WINDOW`` of a long
transfer in flight. A request without a reply is resent after ``timeout`` (up to ``retries``
times), and at once when the firmware reports a dropped frame (FRAME_ERROR). Error replies
raise ``RemoteError``; a dead port raises ``LinkError`` in every waiting caller at once. LOG
and STATUS messages go to subscriptions (``messages.Subscription``), other unsolicited frames
(stream records) to the listeners of their command. A firmware that serves another client
answers HELLO with BUSY (the POSIX one over TCP): that ends the link at once as ``TargetBusy``,
"busy: another client is attached". What the requests mean, and checking each reply against
its request (``errors.BadReply``), is the business
of the parts built on it (``target``, ``params``, ``messages``, ``stream``, ``humanoid``).
"""

from __future__ import annotations

import contextlib
import logging
import socket
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import serial

from .codec import Frame, FrameDecoder, encode_frame
from .errors import BadReply, LinkError, ProtocolError, RemoteError, RequestTimeout, TargetBusy
from .links import close_link
from .messages import Notification, Subscription
from .protocol import (
    PROTOCOL_VERSION,
    Command,
    FrameErrorReport,
    Hello,
    LogMessage,
    Message,
    Reply,
    Status,
    StatusRecord,
    is_reply,
    parse_reply,
    status_name,
)

log = logging.getLogger(__name__)

PIPELINE_WINDOW = 8  # requests one caller keeps in flight when splitting a large transfer
READER_POLL_S = 0.05  # the reader's read timeout: how fast it notices close()
MIN_MAX_PAYLOAD = 128  # docs/protocol.md: every firmware takes DATA of at least this much
SEQ_RESTART_GAP = 128  # a SEQ jump this large means the peer restarted, not lost frames


@dataclass(frozen=True, slots=True)
class LinkStats:
    """Counters of one link, as seen from the PC."""

    tx_bytes: int
    rx_bytes: int
    tx_frames: int
    rx_frames: int
    crc_errors: int
    bad_frames: int
    garbage_bytes: int
    lost_frames: int
    retries: int
    timeouts: int
    frame_errors: int  # FRAME_ERROR reports received from the firmware
    unmatched_replies: int
    last_rtt_s: float | None
    mean_rtt_s: float | None


class _Pending:
    """One request waiting for its reply; guarded by the target's lock."""

    __slots__ = ("cmd", "cond", "data", "error", "keys", "reply", "resend", "sent_at")

    def __init__(self, cmd: int, data: bytes, lock: threading.Lock) -> None:
        self.cmd = cmd
        self.data = data
        self.cond = threading.Condition(lock)
        self.keys: list[tuple[int, int]] = []
        self.reply: Reply | None = None
        self.error: LinkError | None = None
        self.resend = False
        self.sent_at = 0.0

def _available(sock: socket.socket) -> bytes:
    """What a socket holds now, without waiting. pyserial's socket:// ``in_waiting`` says 1
    for "something", so the loop alone would read a byte per turn (two selects and a recv
    each: a 48-channel stream at 100 Hz took a third of a core, and a loaded host fell
    seconds behind it, its replies too). An end of file is left to the next ``read``."""
    try:
        return sock.recv(65536, socket.MSG_DONTWAIT)
    except (BlockingIOError, InterruptedError):
        return b""


class RequestEngine:
    """Requests and messages over one open port; see the module docstring. Thread-safe."""

    def __init__(
        self,
        port: serial.SerialBase,
        *,
        url: str = "",
        timeout: float = 1.0,
        retries: int = 2,
        on_message: Callable[[Notification], None] | None = None,
    ) -> None:
        self.url = url or str(getattr(port, "port", ""))
        self.timeout = timeout
        self.retries = retries
        self._port = port
        self._decoder = FrameDecoder()
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._pending: dict[tuple[int, int], _Pending] = {}
        self._subscribers: list[Subscription] = []
        self._frame_listeners: dict[int, list[Callable[[bytes], None]]] = {}
        self._tx_seq = 0
        self._rx_seq: int | None = None
        self._dead: LinkError | None = None
        self._closing = False
        self._shaken = False  # HELLO answered: a BUSY refusal of HELLO no longer ends the link
        self._counts = dict.fromkeys(
            ("tx_bytes", "rx_bytes", "tx_frames", "lost_frames", "retries", "timeouts",
             "frame_errors", "unmatched_replies"),
            0,
        )
        self._rtt_last: float | None = None
        self._rtt_sum = 0.0
        self._rtt_count = 0
        self.last_status: StatusRecord | None = None
        if on_message is not None:
            # Subscribed before the reader starts, so even messages sent ahead of HELLO count.
            self._subscribers.append(
                Subscription(self, on_message, logs=True, status=True, maxsize=1)
            )
        port.timeout = READER_POLL_S
        # No flush of old input: messages sent before HELLO (the start log) are wanted, and
        # stale replies cannot be mistaken for ours, since the stream is ordered: they are
        # all decoded before the HELLO reply arrives, and only HELLO is outstanding till then.
        self._reader = threading.Thread(target=self._read_loop, name="target-reader", daemon=True)
        self._reader.start()
        try:
            self.hello: Hello = self._handshake()
        except BaseException:
            self.close()
            raise
        self._shaken = True
        self._decoder.max_payload = self.hello.max_payload

    # --- subscriptions and listeners -------------------------------------------------------

    def subscribe(
        self,
        callback: Callable[[Notification], None] | None = None,
        *,
        logs: bool = True,
        status: bool = True,
        maxsize: int = 10_000,
    ) -> Subscription:
        """Receive LOG/STATUS messages; without ``callback`` they queue in ``.queue``."""
        sub = Subscription(self, callback, logs=logs, status=status, maxsize=maxsize)
        with self._lock:
            self._subscribers.append(sub)
        return sub

    def unsubscribe(self, sub: Subscription) -> None:
        with self._lock, contextlib.suppress(ValueError):
            self._subscribers.remove(sub)

    def listen(self, cmd: int, callback: Callable[[bytes], None]) -> None:
        """Hand the DATA of every unsolicited ``cmd`` frame to ``callback`` (reader thread).

        Used for stream records, which are too many for the LOG/STATUS subscriptions'
        per-message objects. Several listeners may share a command (the plots' streamer and
        a tuning experiment's both hear every record and keep their own streams' records).
        """
        with self._lock:
            listeners = self._frame_listeners.setdefault(cmd, [])
            if callback not in listeners:
                listeners.append(callback)

    def unlisten(self, cmd: int, callback: Callable[[bytes], None]) -> None:
        """Stop handing ``cmd`` frames to ``callback`` (nothing happens if it was not listening)."""
        with self._lock:
            listeners = self._frame_listeners.get(cmd, [])
            if callback in listeners:
                listeners.remove(callback)

    # --- requests --------------------------------------------------------------------------

    def request(self, cmd: int, data: bytes = b"", *, timeout: float | None = None) -> bytes:
        """Send one request and return its reply payload (raises on error status)."""
        return self._wait(self._submit(cmd, data), timeout)

    def pipeline(self, requests: Sequence[tuple[int, bytes]]) -> list[bytes]:
        """Run requests with up to PIPELINE_WINDOW in flight; their replies in order.

        A ``RemoteError`` carries the failed request's position in ``request_index``.
        """
        results: list[bytes] = []
        window: list[_Pending] = []
        try:
            for cmd, data in requests:
                if len(window) >= PIPELINE_WINDOW:
                    results.append(self._wait_indexed(window.pop(0), len(results)))
                window.append(self._submit(cmd, data))
            while window:
                results.append(self._wait_indexed(window.pop(0), len(results)))
        finally:
            for pending in window:
                self._forget(pending)
        return results

    def _wait_indexed(self, pending: _Pending, index: int) -> bytes:
        try:
            return self._wait(pending, None)
        except RemoteError as exc:
            exc.request_index = index
            raise

    def _submit(self, cmd: int, data: bytes) -> _Pending:
        pending = _Pending(cmd, bytes(data), self._lock)
        self._send(pending)
        return pending

    def _send(self, pending: _Pending) -> None:
        with self._send_lock:
            with self._lock:
                if self._dead is not None:
                    raise self._dead_error()
                seq = self._tx_seq
                self._tx_seq = (seq + 1) & 0xFF
                key = (pending.cmd, seq)
                stale = self._pending.get(key)
                if stale is not None:  # the SEQ wrapped while an old request still waits
                    stale.keys.remove(key)
                self._pending[key] = pending
                pending.keys.append(key)
                pending.sent_at = time.monotonic()
            wire = encode_frame(pending.cmd, seq, pending.data)
            try:
                self._port.write(wire)
            except (serial.SerialException, OSError, ValueError) as exc:
                error = self._fail(f"write failed: {exc}")
                raise error from exc
            with self._lock:
                self._counts["tx_bytes"] += len(wire)
                self._counts["tx_frames"] += 1

    def _wait(self, pending: _Pending, timeout: float | None) -> bytes:
        timeout = self.timeout if timeout is None else timeout
        timeout_resends = self.retries
        error_resends = self.retries
        try:
            while True:
                with self._lock:
                    deadline = pending.sent_at + timeout
                    while pending.reply is None and pending.error is None and not pending.resend:
                        remaining = deadline - time.monotonic()
                        if remaining <= 0:
                            break
                        pending.cond.wait(remaining)
                    if pending.reply is not None:
                        reply = pending.reply
                        rtt = time.monotonic() - pending.sent_at
                        break
                    if pending.error is not None:
                        raise self._dead_error()
                    if pending.resend:
                        pending.resend = False
                        if error_resends == 0:
                            continue
                        error_resends -= 1
                    elif timeout_resends == 0:
                        self._counts["timeouts"] += 1
                        raise RequestTimeout(
                            f"no reply to {_cmd_name(pending.cmd)} from {self.url} "
                            f"after {self.retries + 1} tries of {timeout:g} s"
                        )
                    else:
                        timeout_resends -= 1
                    self._counts["retries"] += 1
                self._send(pending)
        finally:
            self._forget(pending)
        with self._lock:
            self._rtt_last = rtt
            self._rtt_sum += rtt
            self._rtt_count += 1
        if reply.status != Status.OK:
            raise RemoteError(
                reply.status,
                f"{_cmd_name(pending.cmd)} refused by the firmware: {status_name(reply.status)}",
                reply.payload,
            )
        return reply.payload

    def _forget(self, pending: _Pending) -> None:
        with self._lock:
            for key in pending.keys:
                if self._pending.get(key) is pending:
                    del self._pending[key]
            pending.keys.clear()

    def write_raw(self, data: bytes) -> None:
        """Put bytes on the wire as they are, bypassing framing (fault injection, diagnostics)."""
        with self._send_lock:
            try:
                self._port.write(bytes(data))
            except (serial.SerialException, OSError, ValueError) as exc:
                raise self._fail(f"write failed: {exc}") from exc
            with self._lock:
                self._counts["tx_bytes"] += len(data)

    # --- reader thread -------------------------------------------------------------------

    def _read_loop(self) -> None:
        port = self._port
        sock = getattr(port, "_socket", None)  # pyserial's socket:// port
        while not self._closing:
            try:
                waiting = port.in_waiting
                data = port.read(max(1, min(waiting, 65536)))
                if data and sock is not None:
                    data += _available(sock)
            except Exception as exc:  # any failure of the port ends the link, loudly
                if not self._closing:
                    self._fail(f"link lost: {exc or type(exc).__name__}")
                return
            if not data:
                continue
            with self._lock:
                self._counts["rx_bytes"] += len(data)
            for frame in self._decoder.feed(data):
                try:
                    self._dispatch(frame)
                except ProtocolError as exc:
                    log.warning("malformed frame %#04x from %s: %s", frame.cmd, self.url, exc)

    def _dispatch(self, frame: Frame) -> None:
        self._track_seq(frame.seq)
        if is_reply(frame.cmd):
            reply = parse_reply(frame.cmd, frame.data)
            if (not self._shaken and reply.cmd == Command.HELLO
                    and reply.status == Status.BUSY):
                # The firmware serves another client and says so before closing (it may come
                # before our HELLO has even left): say that, not "link lost" or "no answer".
                self._fail("busy: another client is attached", TargetBusy)
                return
            with self._lock:
                pending = self._pending.get((reply.cmd, reply.reqseq))
                if pending is None:
                    self._counts["unmatched_replies"] += 1
                    return
                pending.reply = reply
                pending.cond.notify_all()
            return
        if frame.cmd == Message.LOG:
            self._notify(LogMessage.decode(frame.data))
        elif frame.cmd == Message.STATUS:
            record = StatusRecord.decode(frame.data)
            self.last_status = record
            self._notify(record)
        elif frame.cmd == Message.FRAME_ERROR:
            FrameErrorReport.decode(frame.data)
            with self._lock:
                self._counts["frame_errors"] += 1
                for pending in set(self._pending.values()):
                    if pending.reply is None:
                        pending.resend = True
                        pending.cond.notify_all()
        elif listeners := self._listeners_of(frame.cmd):
            for listener in listeners:
                try:
                    listener(frame.data)
                except Exception:  # a listener's bug must not kill the link's reader
                    log.exception("listener of frame %#04x failed", frame.cmd)
        else:
            log.debug("ignored frame %#04x from %s", frame.cmd, self.url)

    def _listeners_of(self, cmd: int) -> list[Callable[[bytes], None]]:
        with self._lock:
            return list(self._frame_listeners.get(cmd, ()))

    def _track_seq(self, seq: int) -> None:
        with self._lock:
            if self._rx_seq is not None:
                gap = (seq - self._rx_seq - 1) & 0xFF
                if 0 < gap < SEQ_RESTART_GAP:
                    self._counts["lost_frames"] += gap
            self._rx_seq = seq

    def _notify(self, item: Notification) -> None:
        with self._lock:
            subscribers = [sub for sub in self._subscribers if sub.wants(item)]
        for sub in subscribers:
            sub.deliver(item)

    def _fail(self, reason: str, kind: type[LinkError] = LinkError) -> LinkError:
        with self._lock:
            if self._dead is None:
                self._dead = kind(f"{self.url}: {reason}")
            for pending in self._pending.values():
                pending.error = self._dead
                pending.cond.notify_all()
            return self._dead_error()

    def _dead_error(self) -> LinkError:
        """A fresh copy of the link's end for each caller: one instance raised in several
        threads (or twice in one chain) shares its traceback, cause and context, so a chain
        loses the first notice of the loss (Python leaves a re-raised instance's context)."""
        dead = self._dead
        assert dead is not None
        return type(dead)(*dead.args)

    # --- life cycle --------------------------------------------------------------------

    def _handshake(self) -> Hello:
        try:
            payload = self.request(Command.HELLO)
        except RequestTimeout as exc:
            raise LinkError(
                f"{self.url}: no answer to HELLO ({self.retries + 1} tries of {self.timeout:g} s);"
                " is a firmware speaking protocol version 1 on this link?"
            ) from exc
        hello = Hello.decode(payload)
        if hello.protocol_version != PROTOCOL_VERSION:
            raise ProtocolError(
                f"{self.url}: firmware speaks protocol version {hello.protocol_version}, "
                f"this workbench version {PROTOCOL_VERSION}"
            )
        if hello.max_payload < MIN_MAX_PAYLOAD:
            raise BadReply("HELLO", f"max_payload {hello.max_payload} is below the protocol's "
                           f"{MIN_MAX_PAYLOAD} ({self.url})")
        return hello

    @property
    def alive(self) -> bool:
        return self._dead is None and not self._closing

    @property
    def stats(self) -> LinkStats:
        with self._lock:
            c = dict(self._counts)
            mean = self._rtt_sum / self._rtt_count if self._rtt_count else None
            last = self._rtt_last
        d = self._decoder.stats
        return LinkStats(
            tx_bytes=c["tx_bytes"],
            rx_bytes=c["rx_bytes"],
            tx_frames=c["tx_frames"],
            rx_frames=d.frames,
            crc_errors=d.crc_errors,
            bad_frames=d.bad_frames,
            garbage_bytes=d.garbage_bytes,
            lost_frames=c["lost_frames"],
            retries=c["retries"],
            timeouts=c["timeouts"],
            frame_errors=c["frame_errors"],
            unmatched_replies=c["unmatched_replies"],
            last_rtt_s=last,
            mean_rtt_s=mean,
        )

    def close(self) -> None:
        if self._closing:
            return
        self._closing = True
        self._fail("link closed")
        if threading.current_thread() is not self._reader:
            self._reader.join(timeout=2.0)
        close_link(self._port)

    def __enter__(self) -> RequestEngine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _cmd_name(cmd: int) -> str:
    try:
        return Command(cmd).name
    except ValueError:
        return f"command {cmd:#04x}"
