"""The Cortex-M board under QEMU, stopped and resumed at its lockstep breakpoint.

:class:`LockstepBoard` starts ``qemu-system-arm`` halted (``-S``) with ``-icount
shift=N,align=off,sleep=off``: every instruction takes 2^N ns of virtual time and an idle
core (WFI) jumps straight to the next timer deadline, so the virtual clock, and with it every
timer interrupt of the board, depends only on the instructions executed, never on how fast
the host runs QEMU. The gdbstub keeps one breakpoint on ``cm_hil_stop`` (a NOP); :meth:`resume`
continues the guest and returns the next stop with the hook's arguments (reason, argument,
timer-0 value, read from r0-r2 in one ``g`` packet). While the guest stands there, QEMU's
virtual clock stands still, so whatever the host writes into ``cm_hil`` takes effect at an
exact instruction of the firmware. The PC UART is a TCP server the host connects to; the
servo UARTs connect to the host's listeners (``servo_chardevs``). ``board_us`` is the virtual
time since the board started its timer, tracked from timer 0 (25 MHz, counting down, its
wrap every 171 s taken care of, and a stop that reports an earlier time than the last one
ignored: :func:`elapsed_counts`).
"""

from __future__ import annotations

import contextlib
import socket
import struct
import time
from dataclasses import dataclass
from pathlib import Path

from elftools.elf.elffile import ELFFile
from elftools.elf.sections import SymbolTableSection

from ..errors import LinkError
from ..gdbremote import RspConnection
from ..qemu import QemuBoard
from . import layout

#: 32 ns per instruction: 31 million instructions a second, about what a 25 MHz Cortex-M3
#: retires (its CPI is a little above 1), so cycle loads and overruns are the board's.
DEFAULT_SHIFT = 5
COUNTS_PER_US = 25
GDB_TIMEOUT_S = 30.0


def elapsed_counts(last_raw: int, raw: int) -> int:
    """Timer-0 counts from the stop at ``last_raw`` to the stop at ``raw`` (it counts down
    and wraps every 171 s); 0 for a stop that reports an earlier time than the last one.
    That happens: the board reads the timer, then calls the stop, and an interrupt between the
    two (the ADC's) stops first with a later time. Taken as a wrap, it would move board time
    on by 171.8 s, and the body with it (seen once in two minutes with the window attached).
    Stops come every few milliseconds, so a difference of over half a wrap is such a step
    back, never a real wrap."""
    delta = (last_raw - raw) & 0xFFFFFFFF
    return delta if delta < 0x80000000 else 0


# How long the host waits for PC UART bytes the board has already sent (a loaded host's
# loopback can be slow to deliver them; a board that sent them never takes them back).
PC_BYTES_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class Halt:
    reason: int
    arg: int
    raw: int
    pc_sent: int = 0  # bytes the PC UART had sent by this stop (modulo 2^32)


def elf_symbols(elf: Path, names: tuple[str, ...]) -> dict[str, tuple[int, int]]:
    """(address, size) of each named symbol (Thumb bit of functions cleared)."""
    found: dict[str, tuple[int, int]] = {}
    with open(elf, "rb") as handle:
        for section in ELFFile(handle).iter_sections():
            if not isinstance(section, SymbolTableSection):
                continue
            for name in names:
                for sym in section.get_symbol_by_name(name) or ():
                    addr = sym["st_value"]
                    if sym["st_info"]["type"] == "STT_FUNC":
                        addr &= ~1
                    found[name] = (addr, sym["st_size"])
    missing = [n for n in names if n not in found]
    if missing:
        raise LinkError(f"{elf} has no {', '.join(missing)}: not a lockstep-capable image")
    return found


class LockstepBoard:
    """QEMU + gdbstub + PC socket of one lockstep run; see the module docstring."""

    def __init__(self, elf: Path, *, servo_chardevs: list[str], shift: int = DEFAULT_SHIFT,
                 ) -> None:
        symbols = elf_symbols(elf, ("cm_hil", "cm_hil_stop"))
        self.block, size = symbols["cm_hil"]
        layout.check_size(size)
        self.halt_address = symbols["cm_hil_stop"][0]
        self._started = False
        self._pc_sent = self._pc_received = 0  # PC UART bytes, modulo 2^32
        self.shift = shift
        self.qemu = QemuBoard.start(
            elf, gdb=True, servo=servo_chardevs, serial_wait=False,
            icount=f"shift={shift},align=off,sleep=off", extra_args=["-S"])
        try:
            self.gdb = RspConnection.connect(self.qemu.host, int(self.qemu.gdb_port or 0),
                                             timeout=GDB_TIMEOUT_S)
            self.gdb.transact(b"qSupported")
            self.gdb.transact(b"?")
            self._ok(self.gdb.transact(f"Z0,{self.halt_address:x},2".encode()), "breakpoint")
            self.pc = socket.create_connection((self.qemu.host, self.qemu.port), timeout=5.0)
            self.pc.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.pc.setblocking(False)
        except BaseException:
            self.qemu.stop()
            raise
        self._last_raw = 0xFFFFFFFF
        self.counts = 0
        self.halts = 0

    @staticmethod
    def _ok(reply: bytes, what: str) -> None:
        if reply != b"OK":
            raise LinkError(f"gdbstub refused the {what}: {reply!r}")

    @property
    def board_us(self) -> float:
        return self.counts / COUNTS_PER_US

    def raw_at_us(self, us: float) -> int:
        """Timer 0's value at board time ``us`` (for due times the board compares with it)."""
        return (0xFFFFFFFF - round(us * COUNTS_PER_US)) & 0xFFFFFFFF

    def resume(self) -> Halt:
        """Continue to the next stop at the breakpoint."""
        # At the breakpoint (a NOP) continue from the instruction after it: continued in
        # place, QEMU would report the same breakpoint again without executing anything.
        # (Bit 0 set: QEMU takes it as the Thumb state, which an M-profile core must keep.)
        command = f"c{(self.halt_address + 2) | 1:x}".encode() if self._started else b"c"
        self._started = True
        reply = self.gdb.transact(command)
        if not reply.startswith(b"T05") and not reply.startswith(b"S05"):
            raise LinkError(f"the board stopped unexpectedly: {reply!r}")
        regs = bytes.fromhex(self.gdb.transact(b"g")[:32].decode())
        reason, arg, raw, pc_sent = struct.unpack("<IIII", regs)
        delta = elapsed_counts(self._last_raw, raw)
        if delta:  # not on a step back: the clock keeps the later time
            self.counts += delta
            self._last_raw = raw
        self.halts += 1
        self._pc_sent = pc_sent
        return Halt(reason, arg, raw, pc_sent)

    def read(self, address: int, length: int) -> bytes:
        reply = self.gdb.transact(f"m{address:x},{length:x}".encode())
        if reply.startswith(b"E") and len(reply) == 3:
            raise LinkError(f"gdbstub could not read {length} bytes at {address:#x}")
        return bytes.fromhex(reply.decode())

    def write(self, address: int, data: bytes) -> None:
        self._ok(self.gdb.transact(f"M{address:x},{len(data):x}:".encode() + data.hex().encode()),
                 f"write at {address:#x}")

    def write_block(self, offset: int, data: bytes) -> None:
        self.write(self.block + offset, data)

    def read_block(self, offset: int, length: int) -> bytes:
        return self.read(self.block + offset, length)

    def pc_send(self, data: bytes) -> None:
        self.pc.setblocking(True)
        try:
            self.pc.sendall(data)
        finally:
            self.pc.setblocking(False)

    def pc_take(self) -> bytes:
        """Everything the firmware sent on its PC UART up to the last stop. The stop says how
        many bytes that is, and this waits for the last of them: QEMU has written them to its
        socket by then, but on a loaded host they may not have reached ours yet, and a reply
        taken a stop later let the board run on into another cycle."""
        chunks = []
        deadline = time.monotonic() + PC_BYTES_TIMEOUT_S
        while True:
            missing = (self._pc_sent - self._pc_received) & 0xFFFFFFFF
            waiting = 0 < missing < 0x80000000
            try:
                if waiting:
                    self.pc.settimeout(max(0.001, deadline - time.monotonic()))
                chunk = self.pc.recv(65536)
            except BlockingIOError:
                break
            except TimeoutError:
                raise LinkError(f"the board's PC UART sent {missing} byte(s) that did not "
                                f"arrive within {PC_BYTES_TIMEOUT_S:g} s") from None
            finally:
                self.pc.setblocking(False)
            if not chunk:
                break
            self._pc_received = (self._pc_received + len(chunk)) & 0xFFFFFFFF
            chunks.append(chunk)
        return b"".join(chunks)

    def close(self) -> None:
        for closer in (self.pc.close, self.gdb.close):
            with contextlib.suppress(OSError, LinkError):
                closer()
        self.qemu.stop()
