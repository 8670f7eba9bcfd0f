"""Serve the emulated Dynamixel servos to a firmware's servo UARTs over TCP.

QEMU connects each servo UART of the emulated board to a TCP socket (``-serial
tcp:HOST:PORT``); a :class:`ServoBridge` listens on one port per bus and puts the robot's servos
behind it: :class:`~firmware_bridge.simbody.dynamixel.DynamixelBus` objects with the servos of
``simbody.joints.JOINTS`` on the bus the joint table puts them on. Every received chunk is
handed to the bus with the host time it arrived, and each status packet the servos answer with
is sent back when its last byte would have left a 1 Mbaud line (the servos' return delay plus
the reply's bytes), so a query costs about what it costs on the robot. QEMU's UART itself has
no baud timing, so the request bytes take no time: the timing is approximate, and host
scheduling adds latency on top. There is no body: a servo with torque on reports its goal as its
present position (an ideal actuator), one with torque off stays where it is.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from .simbody import dynamixel as dxl
from .simbody.joints import BUS_COUNT, JOINTS

#: The simulated robot's servos answer after 2 us x 250 (``simbody.world.World``'s default).
DEFAULT_RETURN_DELAY = 250
DEFAULT_STATUS_RETURN_LEVEL = 1
ACCEPT_TIMEOUT_S = 20.0
RECV_SIZE = 4096


def ideal_servo_state(servo: dxl.ServoEmulator) -> dxl.PresentState:
    """Present values of an actuator that reaches its goal at once while torque is on."""
    if servo.torque_enabled:
        return dxl.PresentState(servo.goal_position, 0, 0)
    return dxl.PresentState(servo.get16(dxl.PRESENT_POSITION), 0, 0)


def robot_buses(return_delay: int = DEFAULT_RETURN_DELAY,
                status_return_level: int = DEFAULT_STATUS_RETURN_LEVEL) -> list[dxl.DynamixelBus]:
    """The robot's two buses with every joint's servo on it, as ``World`` wires them."""
    buses = [dxl.DynamixelBus([]) for _ in range(BUS_COUNT)]
    for j in JOINTS:
        servo = dxl.ServoEmulator(j.servo_id, j.servo_model, return_delay=return_delay,
                                  status_return_level=status_return_level)
        servo.sample_state = ideal_servo_state
        buses[j.bus].servos.append(servo)
    return buses


@dataclass
class LineStats:
    """What one bus's TCP line carried."""

    connected: bool = False
    bytes_in: int = 0
    bytes_out: int = 0
    replies: int = 0
    errors: list[str] = field(default_factory=list)


class ServoBridge:
    """One listening socket per bus; ``chardevs`` are the QEMU ``-serial`` arguments to use.

    Start it before QEMU (QEMU connects as a client at start-up and fails if nobody listens);
    ``close()`` ends the lines. Thread-safe for reading ``stats`` and the buses' counters.
    """

    def __init__(self, buses: Sequence[dxl.DynamixelBus] | None = None, *,
                 host: str = "127.0.0.1") -> None:
        self.buses = list(buses) if buses is not None else robot_buses()
        self.host = host
        self.stats = [LineStats() for _ in self.buses]
        self._lock = threading.Lock()  # one bus at a time touches the servos' tables
        self._closing = threading.Event()
        self._servers = [socket.create_server((host, 0)) for _ in self.buses]
        self._peers: list[socket.socket | None] = [None] * len(self.buses)
        self._threads = [
            threading.Thread(target=self._serve, args=(index,), name=f"servo-bus-{index}",
                             daemon=True)
            for index in range(len(self.buses))
        ]
        for thread in self._threads:
            thread.start()

    @property
    def ports(self) -> list[int]:
        return [int(server.getsockname()[1]) for server in self._servers]

    @property
    def chardevs(self) -> list[str]:
        # nodelay: QEMU sends the UART's bytes one by one; Nagle would hold them back.
        return [f"tcp:{self.host}:{port},nodelay=on" for port in self.ports]

    def wait_connected(self, timeout: float) -> bool:
        """True once every bus's UART has connected, False if ``timeout`` passed first."""
        deadline = time.monotonic() + timeout
        while not all(s.connected for s in self.stats):
            if time.monotonic() > deadline or self._closing.is_set():
                return False
            time.sleep(0.02)
        return True

    def _serve(self, index: int) -> None:
        server, stats, bus = self._servers[index], self.stats[index], self.buses[index]
        # Short accept timeouts so that close() is noticed; closing a socket does not wake a
        # thread blocked in accept() on Linux.
        server.settimeout(0.1)
        deadline = time.monotonic() + ACCEPT_TIMEOUT_S
        while True:
            try:
                peer, _ = server.accept()
                break
            except TimeoutError:
                if self._closing.is_set():
                    return
                if time.monotonic() > deadline:
                    stats.errors.append(f"bus {index}: nobody connected in {ACCEPT_TIMEOUT_S} s")
                    return
            except OSError as exc:
                if not self._closing.is_set():
                    stats.errors.append(f"bus {index}: no connection: {exc}")
                return
        peer.settimeout(None)
        self._peers[index] = peer
        stats.connected = True
        with peer:
            peer.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            while not self._closing.is_set():
                try:
                    data = peer.recv(RECV_SIZE)
                except OSError:
                    break
                if not data:
                    break
                arrived_us = time.monotonic() * 1e6
                stats.bytes_in += len(data)
                with self._lock:
                    replies = bus.transmit(data, arrived_us)
                for reply in replies:
                    # Hand the reply over when its last byte would have arrived on the wire.
                    wait_s = (reply.end_us - time.monotonic() * 1e6) / 1e6
                    if wait_s > 0:
                        time.sleep(wait_s)
                    try:
                        peer.sendall(reply.data)
                    except OSError:
                        return
                    stats.bytes_out += len(reply.data)
                    stats.replies += 1
        stats.connected = False

    def close(self) -> None:
        self._closing.set()
        for peer in self._peers:
            if peer is not None:
                with contextlib.suppress(OSError):
                    peer.shutdown(socket.SHUT_RDWR)
        for server in self._servers:
            server.close()
        for thread in self._threads:
            thread.join(timeout=2.0)

    def __enter__(self) -> ServoBridge:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
