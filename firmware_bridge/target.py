"""A live firmware reached over the PC protocol: handshake, requests, messages, statistics.

``open_target(url)`` opens the link, starts a reader thread that decodes frames, and does
HELLO. Requests from any thread are matched to replies by (command, REQSEQ), so several may
be in flight at once; long reads and read-many are split to fit ``max_payload`` and sent as a
pipeline. A request without a reply is resent after ``timeout`` (up to ``retries`` times), and
at once when the firmware reports a dropped frame (FRAME_ERROR). Error replies raise
``RemoteError``; a dead port raises ``LinkError`` in every waiting caller at once. LOG and
STATUS messages go to subscribers (callbacks or queues).
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import serial

from .api import ByteOrder
from .codec import Frame, FrameDecoder, encode_frame
from .errors import LinkError, ProtocolError, RemoteError, RequestTimeout
from .links import DEFAULT_BAUDRATE, close_link, open_link
from .protocol import (
    PROTOCOL_VERSION,
    Command,
    FrameErrorReport,
    HeadPath,
    Hello,
    LogLevel,
    LogMessage,
    MemRegion,
    Message,
    MotionCommand,
    MotionModule,
    MotionState,
    ParamInfo,
    ParamValue,
    Reply,
    SpecialActionInfo,
    Status,
    StatusRecord,
    decode_mem_regions,
    decode_walk,
    encode_calibrate_gyro,
    encode_head_path,
    encode_masked_write,
    encode_param_id,
    encode_param_set,
    encode_read_many,
    encode_read_mem,
    encode_select,
    encode_special_action,
    encode_walk,
    encode_write_mem,
    is_reply,
    parse_reply,
    status_name,
)

log = logging.getLogger(__name__)

PIPELINE_WINDOW = 8  # requests one caller keeps in flight when splitting a large transfer
READER_POLL_S = 0.05  # the reader's read timeout: how fast it notices close()
SEQ_RESTART_GAP = 128  # a SEQ jump this large means the peer restarted, not lost frames

ParamKey = int | str
ParamScalar = bool | int | float
Notification = LogMessage | StatusRecord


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


class Subscription:
    """Receives LOG and/or STATUS messages: by ``callback`` (reader thread) or in ``queue``."""

    def __init__(
        self,
        target: Target,
        callback: Callable[[Notification], None] | None,
        *,
        logs: bool,
        status: bool,
        maxsize: int,
    ) -> None:
        self._target = target
        self.callback = callback
        self.logs = logs
        self.status = status
        self.queue: queue.Queue[Notification] = queue.Queue(maxsize)
        self.dropped = 0

    def wants(self, item: Notification) -> bool:
        return self.logs if isinstance(item, LogMessage) else self.status

    def deliver(self, item: Notification) -> None:
        if self.callback is not None:
            try:
                self.callback(item)
            except Exception:  # a subscriber's bug must not kill the link's reader
                log.exception("subscriber callback failed")
            return
        try:
            self.queue.put_nowait(item)
        except queue.Full:
            self.dropped += 1

    def get(self, timeout: float | None = None) -> Notification | None:
        """The next message, or ``None`` after ``timeout`` seconds."""
        try:
            return self.queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def close(self) -> None:
        self._target.unsubscribe(self)

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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


class Target:
    """A firmware over one open port; see the module docstring. Thread-safe."""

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
        self._counts = dict.fromkeys(
            ("tx_bytes", "rx_bytes", "tx_frames", "lost_frames", "retries", "timeouts",
             "frame_errors", "unmatched_replies"),
            0,
        )
        self._rtt_last: float | None = None
        self._rtt_sum = 0.0
        self._rtt_count = 0
        self._params_by_id: dict[int, ParamInfo] = {}
        self._params_by_name: dict[str, ParamInfo] | None = None
        self.last_status: StatusRecord | None = None
        self.elf_path: Path | None = getattr(port, "elf_path", None)
        self.map_path: Path | None = getattr(port, "map_path", None)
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
            self.hello = self._handshake()
        except BaseException:
            self.close()
            raise
        self._decoder.max_payload = self.hello.max_payload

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
        requests = [
            (Command.READ_MEM, encode_read_mem(a, min(chunk, end - a), self.address_size))
            for a in range(address, end, chunk)
        ]
        return b"".join(self._pipeline(requests))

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
        self._pipeline(requests)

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
            payloads = self._pipeline(requests)
        except RemoteError as exc:
            index = exc.request_index
            if exc.status == Status.OUT_OF_RANGE and exc.detail and index is not None:
                batch = multi[index]
                bad = batch[exc.detail[0]] if exc.detail[0] < len(batch) else None
                if bad is not None:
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
                raise ProtocolError(f"READ_MANY reply of {len(payload)} bytes, expected {expected}")
            offset = 0
            for i in batch:
                results[i] = payload[offset : offset + ranges[i][1]]
                offset += ranges[i][1]
        return results

    def masked_write(self, address: int, value: bytes, mask: bytes) -> bytes:
        data = encode_masked_write(address, bytes(value), bytes(mask), self.address_size)
        result = self.request(Command.MASKED_WRITE, data)
        if len(result) != len(value):
            raise ProtocolError(f"MASKED_WRITE reply of {len(result)} bytes, expected {len(value)}")
        return result

    def mem_regions(self) -> list[MemRegion]:
        return decode_mem_regions(self.request(Command.MEM_REGIONS), self.address_size)

    # --- status and log --------------------------------------------------------------------

    def status(self) -> StatusRecord:
        record = StatusRecord.decode(self.request(Command.STATUS_GET))
        self.last_status = record
        return record

    def set_log_level(self, level: LogLevel | int | str) -> None:
        self.request(Command.SET_LOG_LEVEL, bytes([int(LogLevel.parse(level))]))

    def set_status_period(self, period_ms: int) -> int:
        """Ask for STATUS every ``period_ms`` (0 stops); returns the period applied."""
        if not 0 <= period_ms <= 0xFFFF:
            raise ValueError(f"status period {period_ms} ms out of range 0..65535")
        reply = self.request(Command.SET_STATUS_PERIOD, period_ms.to_bytes(2, "little"))
        if len(reply) != 2:
            raise ProtocolError(f"SET_STATUS_PERIOD reply of {len(reply)} bytes, expected 2")
        return int.from_bytes(reply, "little")

    # --- motion and robot commands (docs/protocol.md, "Motion commands") ------------------

    def select_module(self, module: MotionModule | int) -> tuple[int, int]:
        """Request a motion module; returns (active, requested) after the request."""
        reply = self.request(MotionCommand.SELECT, encode_select(module))
        return reply[0], reply[1]

    def walk(self, vx: float, vy: float = 0.0, vyaw: float = 0.0) -> tuple[float, float, float]:
        """Walk at vx, vy (m/s) and vyaw (rad/s); returns the velocity as clamped."""
        return decode_walk(self.request(MotionCommand.WALK, encode_walk(vx, vy, vyaw)))

    def stop_motion(self) -> tuple[int, int]:
        """Stop walking and return to standing; returns (active, requested)."""
        reply = self.request(MotionCommand.STOP)
        return reply[0], reply[1]

    def special_action(self, action: int | str) -> int:
        """Play a built-in action by ID or name; returns its ID."""
        return self.request(MotionCommand.SPECIAL_ACTION, encode_special_action(action))[0]

    def special_action_info(self, action_id: int) -> SpecialActionInfo:
        return SpecialActionInfo.decode(
            self.request(MotionCommand.SPECIAL_INFO, bytes([action_id])))

    def head_path(self, path: HeadPath | int, pan_deg: float = 0.0, tilt_deg: float = 0.0,
                  time_ms: int = 500) -> int:
        return self.request(MotionCommand.HEAD_PATH,
                            encode_head_path(path, pan_deg, tilt_deg, time_ms))[0]

    def set_torque(self, on: bool) -> bool:
        return bool(self.request(MotionCommand.TORQUE, bytes([1 if on else 0]))[0])

    def calibrate_gyro(self, cycles: int = 100) -> None:
        """Start a gyro zero-rate calibration over ``cycles`` control cycles (keep still)."""
        self.request(MotionCommand.CALIBRATE_GYRO, encode_calibrate_gyro(cycles))

    def emergency_stop(self) -> None:
        """Torque off at once and no motion module until ``set_torque(True)``."""
        self.request(MotionCommand.EMERGENCY_STOP)

    def motion_state(self) -> MotionState:
        return MotionState.decode(self.request(MotionCommand.STATE))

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

    # --- parameters --------------------------------------------------------------------------

    def param_count(self) -> int:
        reply = self.request(Command.PARAM_COUNT)
        if len(reply) != 2:
            raise ProtocolError(f"PARAM_COUNT reply of {len(reply)} bytes, expected 2")
        return int.from_bytes(reply, "little")

    def param_info(self, key: ParamKey) -> ParamInfo:
        """Metadata and current value of one parameter, by ID or name."""
        if isinstance(key, str):
            key = self._param_by_name(key).id
        info = ParamInfo.decode(self.request(Command.PARAM_INFO, encode_param_id(key)))
        self._params_by_id[info.id] = info
        return info

    def param_list(self) -> list[ParamInfo]:
        count = self.param_count()
        requests = [(Command.PARAM_INFO, encode_param_id(i)) for i in range(count)]
        infos = [ParamInfo.decode(payload) for payload in self._pipeline(requests)]
        with self._lock:
            self._params_by_id = {info.id: info for info in infos}
            self._params_by_name = {info.name: info for info in infos}
        return infos

    def param_get(self, key: ParamKey) -> ParamScalar:
        pid = self._param_id(key)
        return ParamValue.decode(self.request(Command.PARAM_GET, encode_param_id(pid))).value

    def param_set(self, key: ParamKey, value: ParamScalar) -> ParamScalar:
        """Set a parameter; returns the value as stored. ``ValueError`` if it cannot be encoded."""
        pid = self._param_id(key)
        info = self._params_by_id.get(pid) or self.param_info(pid)
        payload = encode_param_set(pid, info.type, value)
        return ParamValue.decode(self.request(Command.PARAM_SET, payload)).value

    def param_save(self) -> None:
        self.request(Command.PARAM_SAVE)

    def param_load(self) -> None:
        self.request(Command.PARAM_LOAD)

    def param_defaults(self) -> None:
        self.request(Command.PARAM_DEFAULTS)

    def _param_id(self, key: ParamKey) -> int:
        return self._param_by_name(key).id if isinstance(key, str) else int(key)

    def _param_by_name(self, name: str) -> ParamInfo:
        if self._params_by_name is None:
            self.param_list()
        assert self._params_by_name is not None
        try:
            return self._params_by_name[name]
        except KeyError:
            raise RemoteError(Status.UNKNOWN_PARAM, f"no parameter named {name!r}") from None

    # --- requests --------------------------------------------------------------------------

    def request(self, cmd: int, data: bytes = b"", *, timeout: float | None = None) -> bytes:
        """Send one request and return its reply payload (raises on error status)."""
        return self._wait(self._submit(cmd, data), timeout)

    def _pipeline(self, requests: Sequence[tuple[int, bytes]]) -> list[bytes]:
        """Run requests with up to PIPELINE_WINDOW in flight; results in order."""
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
                    raise self._dead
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
                        raise pending.error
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
        while not self._closing:
            try:
                waiting = port.in_waiting
                data = port.read(max(1, min(waiting, 65536)))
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

    def _fail(self, reason: str) -> LinkError:
        with self._lock:
            if self._dead is None:
                self._dead = LinkError(f"{self.url}: {reason}")
            for pending in self._pending.values():
                pending.error = self._dead
                pending.cond.notify_all()
            return self._dead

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
        if hello.max_payload < 16:
            raise ProtocolError(f"{self.url}: HELLO max_payload {hello.max_payload} is too small")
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

    def __enter__(self) -> Target:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _cmd_name(cmd: int) -> str:
    try:
        return Command(cmd).name
    except ValueError:
        return f"command {cmd:#04x}"


def open_target(
    url: str,
    *,
    timeout: float = 1.0,
    retries: int = 2,
    baudrate: int = DEFAULT_BAUDRATE,
    on_message: Callable[[Notification], None] | None = None,
) -> Target:
    """Open ``url`` (see ``links.open_link``) and shake hands; use as a context manager.

    ``on_message`` receives every LOG and STATUS message from the first byte on (on the
    reader thread), including those sent before the handshake completes.
    """
    port = open_link(url, baudrate=baudrate, timeout=READER_POLL_S)
    try:
        return Target(port, url=url, timeout=timeout, retries=retries, on_message=on_message)
    except BaseException:
        close_link(port)
        raise
