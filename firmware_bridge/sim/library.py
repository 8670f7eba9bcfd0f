"""ctypes binding of the simulated robot's C API (``fwsim_*`` in the firmware's sim platform).

The library keeps its firmware state in globals, and the dynamic loader hands every
``dlopen`` of one file the same copy, so a process can drive one simulated robot at a time.
``SimLibrary.claim`` enforces that: a second claim while the first is held fails with
``SimLibraryBusy`` instead of two users silently sharing (and corrupting) one firmware.
All calls must come from one thread at a time; the runner owns them while it runs.

The simulated body plugs in through three more calls: a bus handler (a ctypes callback the
library calls with every packet the firmware's bus master has finished transmitting), bus
replies with their start time, and batches of timestamped ADC samples. A fourth, where the
library has it (``has_canned_replies``), leaves standing answers to exact requests with the
library, which then answers them itself instead of calling the handler; a library built
before it simply lacks the symbol and every packet takes the callback.
"""

from __future__ import annotations

import ctypes
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..native import SIM_LIBRARY, native_path

#: ``handler(bus, data_pointer, length, end_us)``, called from inside ``advance_us``.
BUS_HANDLER = ctypes.CFUNCTYPE(
    None, ctypes.c_uint, ctypes.POINTER(ctypes.c_uint8), ctypes.c_size_t, ctypes.c_uint64
)
ADC_CHANNELS = 6
ADC_QUEUE = 1024  # FWSIM_ADC_QUEUE: samples the library holds
CANNED_MAX = 32  # FWSIM_CANNED_MAX: records per bus

_claim_lock = threading.Lock()
_claimed_by: SimLibrary | None = None


class SimLibraryError(RuntimeError):
    """The simulated robot's library could not be loaded or refused to start."""


class SimLibraryBusy(SimLibraryError):
    """Another user in this process already holds the simulated robot."""


class SimLibrary:
    """One claim on the process-wide simulated robot; ``release()`` (or ``with``) gives it back."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            lib = ctypes.CDLL(str(path))
        except OSError as exc:
            raise SimLibraryError(f"cannot load simulated robot {path}: {exc}") from exc
        lib.fwsim_init.argtypes = [ctypes.c_char_p]
        lib.fwsim_init.restype = ctypes.c_int
        lib.fwsim_advance_us.argtypes = [ctypes.c_uint32]
        lib.fwsim_advance_us.restype = None
        lib.fwsim_time_us.argtypes = []
        lib.fwsim_time_us.restype = ctypes.c_uint64
        lib.fwsim_pc_to_fw.argtypes = [ctypes.c_char_p, ctypes.c_size_t]
        lib.fwsim_pc_to_fw.restype = ctypes.c_size_t
        lib.fwsim_fw_to_pc.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
        lib.fwsim_fw_to_pc.restype = ctypes.c_size_t
        lib.fwsim_set_bus_handler.argtypes = [BUS_HANDLER]
        lib.fwsim_set_bus_handler.restype = None
        lib.fwsim_bus_reply.argtypes = [ctypes.c_uint, ctypes.c_char_p, ctypes.c_size_t,
                                        ctypes.c_uint64]
        lib.fwsim_bus_reply.restype = ctypes.c_int
        lib.fwsim_adc_feed.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_uint64,
                                       ctypes.c_uint32]
        lib.fwsim_adc_feed.restype = ctypes.c_size_t
        self._adc_sensed = getattr(lib, "fwsim_adc_feed_sensed", None)
        if self._adc_sensed is not None:
            self._adc_sensed.argtypes = [*[ctypes.c_void_p] * 5, ctypes.c_size_t,
                                         ctypes.c_uint64, ctypes.c_uint32]
            self._adc_sensed.restype = ctypes.c_size_t
        self._canned = getattr(lib, "fwsim_bus_canned", None)
        if self._canned is not None:
            self._canned.argtypes = [ctypes.c_uint, ctypes.c_char_p, ctypes.c_size_t,
                                     ctypes.c_size_t, ctypes.c_size_t,
                                     ctypes.POINTER(ctypes.c_uint32), ctypes.c_void_p]
            self._canned.restype = ctypes.c_int
            self._canned_tails = lib.fwsim_bus_canned_tails
            self._canned_tails.argtypes = [ctypes.c_uint, ctypes.c_void_p, ctypes.c_size_t,
                                           ctypes.c_void_p]
            self._canned_tails.restype = ctypes.c_int
        self._canned_servos = getattr(lib, "fwsim_bus_canned_servos", None)
        if self._canned_servos is not None:
            self._canned_servos.argtypes = [ctypes.c_uint, *[ctypes.c_void_p] * 6,
                                            ctypes.c_size_t, ctypes.c_size_t]
            self._canned_servos.restype = ctypes.c_int
            self._canned_present = lib.fwsim_bus_canned_present
            self._canned_present.argtypes = [ctypes.c_uint, ctypes.c_void_p]
            self._canned_present.restype = ctypes.c_int
        self._lib = lib
        self._bus_handler: ctypes._CFuncPtr | None = None  # kept alive while installed
        self._out = ctypes.create_string_buffer(4096)
        self._released = False

    @classmethod
    def claim(cls, path: Path | None = None) -> SimLibrary:
        """Load (once) and claim the simulated robot; ``SimLibraryBusy`` if already claimed."""
        global _claimed_by
        with _claim_lock:
            if _claimed_by is not None:
                raise SimLibraryBusy(
                    "the simulated robot is already open in this process "
                    "(one sim:// link at a time); close the other link first"
                )
            instance = cls(path if path is not None else native_path(SIM_LIBRARY))
            _claimed_by = instance
            return instance

    def release(self) -> None:
        global _claimed_by
        self.set_bus_handler(None)
        with _claim_lock:
            if _claimed_by is self:
                _claimed_by = None
            self._released = True

    def __enter__(self) -> SimLibrary:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def init(self, storage_path: str | None) -> None:
        """(Re)start the firmware with fresh state; ``None`` runs it without a storage file."""
        encoded = None if storage_path is None else str(storage_path).encode()
        rc = self._lib.fwsim_init(encoded)
        if rc != 0:
            raise SimLibraryError(f"fwsim_init({storage_path!r}) failed with code {rc}")

    def advance_us(self, us: int) -> None:
        self._lib.fwsim_advance_us(us)

    def time_us(self) -> int:
        return int(self._lib.fwsim_time_us())

    def pc_to_fw(self, data: bytes) -> int:
        """Offer bytes to the firmware's UART receiver; returns how many it accepted."""
        if not data:
            return 0
        return int(self._lib.fwsim_pc_to_fw(bytes(data), len(data)))

    def fw_to_pc(self) -> bytes:
        """Everything the firmware has transmitted since the last call."""
        out = bytearray()
        size = len(self._out)
        while True:
            n = int(self._lib.fwsim_fw_to_pc(self._out, size))
            out += self._out.raw[:n]
            if n < size:
                return bytes(out)

    # --- the body ------------------------------------------------------------------------

    def set_bus_handler(self, handler: Callable[[int, bytes, int], None] | None) -> None:
        """Install ``handler(bus, packet_bytes, end_us)`` for the firmware's bus transmissions
        (``None``: silent buses). Exceptions cannot cross the C boundary: the handler must
        catch its own."""
        if handler is None:
            self._bus_handler = None
            self._lib.fwsim_set_bus_handler(BUS_HANDLER())
            return

        def trampoline(bus: int, data: ctypes._Pointer, n: int, end_us: int) -> None:
            handler(bus, ctypes.string_at(data, n), end_us)

        self._bus_handler = BUS_HANDLER(trampoline)
        self._lib.fwsim_set_bus_handler(self._bus_handler)

    def bus_reply(self, bus: int, data: bytes, start_us: int) -> bool:
        """Queue a status packet whose first byte starts at ``start_us``; False if refused."""
        return self._lib.fwsim_bus_reply(bus, data, len(data), start_us) == 0

    @property
    def has_canned_replies(self) -> bool:
        """Whether this build can hold standing answers (:meth:`bus_canned`)."""
        return self._canned is not None

    def bus_canned(self, bus: int, records: bytes, count: int, request_len: int,
                   reply_len: int, delays_us: Sequence[int], hits_address: int | None) -> int:
        """Replace the bus's standing answers with ``count`` records (request bytes, then
        reply bytes; the reply starting ``delays_us[i]`` after the request's end); ``count``
        0 removes them. How often each record of the replaced set answered since the last
        report goes to the uint32 buffer at ``hits_address`` (the caller's, kept alive, room
        for the replaced count), if given; returns that count."""
        if self._canned is None:
            raise SimLibraryError(f"{self.path.name} has no fwsim_bus_canned")
        if not 0 <= count <= CANNED_MAX or len(records) != count * (request_len + reply_len):
            raise ValueError(f"bad canned replies: {count} records in {len(records)} bytes")
        delays = (ctypes.c_uint32 * max(1, count))(*delays_us)
        n = self._canned(bus, records, count, request_len, reply_len, delays, hits_address)
        if n < 0:
            raise SimLibraryError(f"fwsim_bus_canned refused bus {bus} ({count} records)")
        return int(n)

    def bus_canned_tails(self, bus: int, tails_address: int | None, tail_len: int,
                         hits_address: int | None) -> int:
        """Report the standing answers' use since the last report (to ``hits_address``, as
        :meth:`bus_canned`), then, if ``tails_address`` is given, replace the last
        ``tail_len`` bytes of every reply with the next ``tail_len`` bytes there (the
        caller's buffer). Returns the number of records."""
        n = self._canned_tails(bus, tails_address, tail_len, hits_address)
        if n < 0:
            raise SimLibraryError(f"fwsim_bus_canned_tails refused bus {bus} ({tail_len} bytes)")
        return n

    @property
    def has_adc_model(self) -> bool:
        """Whether this build computes ADC samples itself (:meth:`adc_feed_sensed`)."""
        return self._adc_sensed is not None

    def adc_feed_sensed(self, truth: int, offset: int, scale: int, drift: int, noise: int,
                        count: int, first_us: int, period_us: int) -> int:
        """``fwsim_adc_feed_sensed``: ``count`` samples computed in the library from the
        float64 buffers at these addresses (the caller's): truth, offset and scale (6 each),
        drift and noise (``count`` rows of 6). Returns how many fit."""
        return int(self._adc_sensed(truth, offset, scale, drift, noise, count, first_us,
                                    period_us))

    @property
    def has_live_servos(self) -> bool:
        """Whether this build computes standing replies itself (:meth:`bus_canned_servos`)."""
        return self._canned_servos is not None

    def bus_canned_servos(self, bus: int, sources: Sequence[int], index_address: int,
                          coefficients_address: int, overload_address: int, first: int,
                          length: int) -> int:
        """Make the bus's standing answers live servo replies (``fwsim_bus_canned_servos``):
        ``sources`` the addresses of the position, velocity and force arrays (float64), the
        others of the records' uint32 indices (3 each), float64 coefficients (4 each) and
        uint16 overload thresholds, all the caller's and kept alive. Returns the records."""
        if self._canned_servos is None:
            raise SimLibraryError(f"{self.path.name} has no fwsim_bus_canned_servos")
        n = self._canned_servos(bus, *sources, index_address, coefficients_address,
                                overload_address, first, length)
        if n < 0:
            raise SimLibraryError(f"fwsim_bus_canned_servos refused bus {bus}")
        return n

    def bus_canned_present(self, bus: int, present_address: int) -> int:
        """The values of each live record's last answer, as uint16 triples, to the caller's
        buffer at ``present_address``; returns the records."""
        n = self._canned_present(bus, present_address)
        if n < 0:
            raise SimLibraryError(f"fwsim_bus_canned_present refused bus {bus}")
        return n

    def adc_feed(self, samples: np.ndarray, first_us: int, period_us: int) -> int:
        """Queue ``(n, 6)`` ADC samples, the first at ``first_us``; returns how many fit."""
        block = np.ascontiguousarray(samples, dtype=np.uint16)
        if block.ndim != 2 or block.shape[1] != ADC_CHANNELS:
            raise ValueError(f"ADC samples must be (n, {ADC_CHANNELS}), got {block.shape}")
        if len(block) == 0:
            return 0
        return int(self._lib.fwsim_adc_feed(block.ctypes.data, len(block), first_us, period_us))

    def adc_feed_from(self, address: int, count: int, first_us: int, period_us: int) -> int:
        """:meth:`adc_feed` of ``count`` samples in the caller's C-contiguous ``(n, 6)``
        uint16 buffer at ``address`` (kept alive by the caller), without checks."""
        return int(self._lib.fwsim_adc_feed(address, count, first_us, period_us))
