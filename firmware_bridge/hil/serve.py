"""The lockstep board's PC UART as a local TCP port, for the window or the CLI: :class:`PcServer`.

A thread keeps the board and the body going in lockstep, as fast as the host runs them (board
time, not wall-clock time, paces the firmware), and carries the bytes of one TCP client at a
time: what the client sends is staged in the board's PC inbox at the next stop (the board takes
at most ``layout.PC_SIZE`` bytes a stop), what the firmware sends on its PC UART goes to the
client; without a client it is dropped, as on an unplugged UART. ``url`` is the ``socket://``
URL to open. Pushes and the other disturbances of :class:`~.robot.HilRobot` stay callable from
other threads.
"""

from __future__ import annotations

import contextlib
import select
import socket
import threading

from . import layout
from .robot import HilRobot


class PcServer:
    """Runs ``robot`` on a thread and serves its PC UART on ``host:port`` (0: any port)."""

    def __init__(self, robot: HilRobot, host: str = "127.0.0.1", port: int = 0) -> None:
        self.robot = robot
        self.server = socket.create_server((host, port))
        self.server.setblocking(False)
        self.host = host
        self.client: socket.socket | None = None
        self.failure: BaseException | None = None
        self._to_board = bytearray()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="hil-pc-server", daemon=True)

    @property
    def url(self) -> str:
        return f"socket://{self.host}:{self.server.getsockname()[1]}"

    def start(self) -> PcServer:
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self._serve_client()
                self.robot.run_once()
                out = self.robot.pc_take()
                if out and self.client is not None:
                    try:
                        self.client.sendall(out)
                    except OSError:
                        self._drop_client()
        except BaseException as exc:  # the caller hears of it through failure / alive
            self.failure = exc

    def _serve_client(self) -> None:
        if self.client is None:
            with contextlib.suppress(BlockingIOError):
                self.client, _ = self.server.accept()
                self.client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        if self.client is not None:
            readable, _, _ = select.select([self.client], [], [], 0)
            if readable:
                try:
                    data = self.client.recv(65536)
                except OSError:
                    data = b""
                if not data:
                    self._drop_client()
                else:
                    self._to_board += data
        if self._to_board:
            chunk = bytes(self._to_board[: layout.PC_SIZE])
            self.robot.pc_send(chunk)
            del self._to_board[: len(chunk)]

    def _drop_client(self) -> None:
        if self.client is not None:
            self.client.close()
        self.client = None
        self._to_board.clear()

    def wait(self, timeout: float) -> None:
        """Return when the thread has ended or ``timeout`` passed."""
        self._thread.join(timeout)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive() and self.failure is None

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=10.0)
        self._drop_client()
        self.server.close()
