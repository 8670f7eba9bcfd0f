"""A memory-only target for headless tests: the shape of a GDB server's, with a ticking clock.

``MemoryTarget`` holds a sparse byte image and answers ``read_memory``, ``read_many``,
``write_memory`` and ``masked_write`` like ``gdbremote.GdbRemoteTarget`` does: no handshake
(``hello`` is None), no parameters, no streaming. A ticker thread increments the firmware's
cycle counter in that image once per ``period_s``, as the control loop would, so polls are
stamped on a real cycle time base. ``freeze`` stops the counter (a target that answers but no
longer runs); ``kill`` makes every later request fail as a lost link does.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

from firmware_bridge.errors import LinkError
from firmware_bridge.protocol import Capability


class MemoryTarget:
    """A ``LinkTarget`` with memory only (its optional parts ``None``), in process."""

    capabilities = Capability.MEMORY | Capability.READ_MANY
    hello = None
    params = log = status = streams = body = stats = None
    elf_path = map_path = None
    byte_order = "little"
    address_size = 8
    max_payload = 256
    url = "memory://test"

    def __init__(self, counter_address: int, period_s: float = 0.01) -> None:
        self.counter_address = counter_address
        self.period_s = period_s
        self.image: dict[int, int] = {}
        self.lock = threading.Lock()
        self.reads = 0
        self._dead = False
        self._frozen = threading.Event()
        self._stop = threading.Event()
        self._ticker = threading.Thread(target=self._tick, name="memory-target-tick",
                                        daemon=True)
        self._ticker.start()

    @property
    def alive(self) -> bool:
        return not self._dead

    def _tick(self) -> None:
        cycle = 0
        while not self._stop.wait(self.period_s):
            if self._frozen.is_set():
                continue
            cycle += 1
            self.write_memory(self.counter_address, cycle.to_bytes(4, "little"), check=False)

    def freeze(self) -> None:
        self._frozen.set()

    def kill(self) -> None:
        self._dead = True

    def close(self) -> None:
        self._stop.set()
        self._ticker.join(timeout=5)

    def _check(self) -> None:
        if self._dead:
            raise LinkError(f"{self.url}: link lost: the test killed it")

    def read_memory(self, address: int, length: int) -> bytes:
        self._check()
        with self.lock:
            self.reads += 1
            return bytes(self.image.get(address + i, 0) for i in range(length))

    def read_many(self, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
        self._check()
        return [self.read_memory(a, n) for a, n in ranges]

    def write_memory(self, address: int, data: bytes, *, check: bool = True) -> None:
        if check:
            self._check()
        with self.lock:
            for i, byte in enumerate(data):
                self.image[address + i] = byte

    def masked_write(self, address: int, bits: bytes, mask: bytes) -> None:
        self._check()
        with self.lock:
            for i, (b, m) in enumerate(zip(bits, mask, strict=True)):
                old = self.image.get(address + i, 0)
                self.image[address + i] = (old & ~m) | (b & m)
