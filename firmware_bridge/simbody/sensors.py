"""The torso's three gyros and three accelerometers as the firmware's 10-bit ADC sees them.

True angular rate and specific force come from MuJoCo's gyro and accelerometer at the IMU
site; this module turns them into ADC counts the way the analogue parts would: a zero-rate
(zero-g) level near mid-scale, a scale factor, a fixed per-channel bias drawn once from the
seed, white noise on every sample, a slow random-walk drift of the gyro bias, quantisation to
integers and clipping to 0..1023. The figures are those of a typical analogue MEMS gyro
(5 mV per deg/s, 2.5 V null) and accelerometer (300 mV per g) on a 3.3 V, 10-bit ADC sampled
at 4 kHz, as the SH7211's ADC was. Everything random comes from one numpy Generator seeded at
construction, so a seed fixes every sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

ADC_MAX = 1023
ADC_VREF = 3.3
_COUNTS_PER_VOLT = (ADC_MAX + 1) / ADC_VREF
GRAVITY = 9.81

#: Channel order of every sample row: gyro x, y, z (roll, pitch, yaw rate), accel x, y, z.
CHANNELS = ("gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z")


@dataclass(frozen=True)
class ImuAdcSpec:
    sample_rate_hz: float = 4000.0
    gyro_volts_per_dps: float = 0.005
    gyro_null_volts: float = 1.65
    accel_volts_per_g: float = 0.300
    accel_zero_g_volts: float = 1.65
    gyro_bias_sigma_counts: float = 4.0  # part-to-part spread of the zero-rate level
    accel_bias_sigma_counts: float = 3.0
    gyro_noise_counts: float = 1.2  # white noise per sample (1 sigma)
    accel_noise_counts: float = 1.0
    # Random walk of the gyro bias: sigma after one second. At 0.3 counts/sqrt(s) the bias
    # wanders by about 2 counts (1.3 deg/s) per minute, why the balance PID avoids an I term.
    gyro_drift_counts_per_sqrt_s: float = 0.3

    @property
    def gyro_counts_per_rad_s(self) -> float:
        return self.gyro_volts_per_dps * _COUNTS_PER_VOLT * 180.0 / math.pi

    @property
    def accel_counts_per_m_s2(self) -> float:
        return self.accel_volts_per_g * _COUNTS_PER_VOLT / GRAVITY

    @property
    def gyro_zero_counts(self) -> float:
        return self.gyro_null_volts * _COUNTS_PER_VOLT

    @property
    def accel_zero_counts(self) -> float:
        return self.accel_zero_g_volts * _COUNTS_PER_VOLT


class ImuAdc:
    """Produces ADC samples of the six inertial channels from the true values."""

    def __init__(self, seed: int, spec: ImuAdcSpec | None = None) -> None:
        self.spec = spec or ImuAdcSpec()
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, 0x1A0C]))
        s = self.spec
        self.bias_counts = np.concatenate([
            self._rng.normal(0.0, s.gyro_bias_sigma_counts, 3),
            self._rng.normal(0.0, s.accel_bias_sigma_counts, 3),
        ])
        self.gyro_drift_counts = np.zeros(3)
        self._scale = np.array([s.gyro_counts_per_rad_s] * 3 + [s.accel_counts_per_m_s2] * 3)
        self._zero = np.array([s.gyro_zero_counts] * 3 + [s.accel_zero_counts] * 3)
        self._noise = np.array([s.gyro_noise_counts] * 3 + [s.accel_noise_counts] * 3)
        self._period = 1.0 / s.sample_rate_hz
        self._drift_step = s.gyro_drift_counts_per_sqrt_s * math.sqrt(self._period)
        self._next_sample_time = 0.0
        # Normal draws are made in blocks and handed out in order: the same stream as drawing
        # them sample by sample (a Generator's normals do not depend on the request sizes),
        # without the per-call cost of the generator for every 2 ms physics step. They are
        # kept already scaled (drift increments, white noise): element by element, the same
        # products as scaling them sample by sample.
        self._increments = np.empty((0, 3))
        self._white = np.empty((0, 6))
        self._draws_used = 0
        self._zero_bias_of: np.ndarray | None = None
        self._zero_bias = self._zero
        self._drift_block = np.zeros((0, 6))
        self._drift_start = self._drift_chunk = 0
        self._drift_carry: np.ndarray | None = None
        self._drift_of: np.ndarray | None = None

    @property
    def period_s(self) -> float:
        return self._period

    @property
    def next_sample_time_s(self) -> float:
        """When the next sample that ``sample_steps`` returns is taken."""
        return self._next_sample_time

    def restart(self, time_s: float) -> None:
        """Start sampling at ``time_s`` (after a reset of the world's clock)."""
        self._next_sample_time = time_s

    def sample_steps(self, step_end_s: Sequence[float] | np.ndarray, truth: np.ndarray,
                     out: np.ndarray | None = None) -> np.ndarray:
        """ADC samples due up to the last physics step, given each step's true values.

        ``step_end_s`` (m,) holds the end times of consecutive physics steps, ``truth`` (m, 6)
        the true gyro (rad/s) and accelerometer (m/s^2) values at those ends. The physics steps
        in 2 ms while the ADC samples every 0.25 ms, so a sample takes the value of the step it
        falls in (the noise still differs sample to sample). Returns an ``(n, 6)`` uint16
        array in :data:`CHANNELS` order; ``n`` may be 0. The random stream is consumed one
        sample at a time, so the samples do not depend on how the steps are batched. With
        ``out`` (uint16, ``(rows, 6)``) the samples are written there if they fit and the
        returned array is a view of it.
        """
        if len(step_end_s) == 0:
            return np.empty((0, 6), dtype=np.uint16)
        count = math.floor((step_end_s[-1] - self._next_sample_time) / self._period + 1e-9) + 1
        if count <= 0:
            return np.empty((0, 6), dtype=np.uint16)
        at = self._take_draws(count)
        if len(step_end_s) == 1:
            # The common case (one 2 ms physics step at a time): every sample sees one truth.
            base = self.zero_bias + truth[0] * self._scale
        else:
            times = self._next_sample_time + self._period * np.arange(count)
            which = np.minimum(np.searchsorted(step_end_s, times - 1e-12), len(step_end_s) - 1)
            base = self.zero_bias + truth[which] * self._scale
        self._next_sample_time += count * self._period
        # Gyro columns: (base + drift) + noise; accelerometer columns: (base + 0) + noise, which
        # is base + noise exactly.
        samples = base + self._drift(at, count)
        samples += self._white[at:at + count]
        np.rint(samples, out=samples)
        np.maximum(samples, 0.0, out=samples)  # np.clip(samples, 0, ADC_MAX), as ufuncs
        np.minimum(samples, float(ADC_MAX), out=samples)
        if out is None or len(out) < count:
            return samples.astype(np.uint16)
        np.copyto(out[:count], samples, casting="unsafe")
        return out[:count]

    def noise_step(self, step_end_s: float) -> tuple[int, np.ndarray, int, np.ndarray, int]:
        """What :meth:`sample_steps` adds for one physics step ending at ``step_end_s``, for
        a sampler elsewhere: the number of samples due, and their drift (gyro columns, zeros
        in the others) and white noise as ``(array, first row)`` of ``(rows, 6)`` float64
        arrays that stay as they are. Sample ``k`` is ``rint((zero_bias + truth * scale +
        drift[k]) + noise[k])`` clipped to 0..1023 (:attr:`zero_bias`, :attr:`scale`).
        Consumes the noise as ``sample_steps`` would."""
        count = math.floor((step_end_s - self._next_sample_time) / self._period + 1e-9) + 1
        if count <= 0:
            return 0, self._white, 0, self._white, 0
        at = self._take_draws(count)
        self._next_sample_time += count * self._period
        self._drift(at, count)
        return count, self._drift_block, at - self._drift_start, self._white, at

    @property
    def zero_bias(self) -> np.ndarray:
        """Per channel: the zero level plus this part's bias (counts)."""
        if self._zero_bias_of is not self.bias_counts:
            self._zero_bias = self._zero + self.bias_counts
            self._zero_bias_of = self.bias_counts
        return self._zero_bias

    @property
    def scale(self) -> np.ndarray:
        """Per channel: counts per rad/s (gyros) or per m/s^2 (accelerometers)."""
        return self._scale

    def _drift(self, at: int, count: int) -> np.ndarray:
        """(count, 6): the gyro bias drift of the samples from draw ``at`` in the gyro columns
        (zeros in the others), continuing from :attr:`gyro_drift_counts`, which it advances.

        Per call the drift is the running sum of the call's increments plus the drift before
        it. A block of such calls of the same size is computed at once, in the same additions
        and order (a running sum within each call, then each call's carry), so bit for bit
        the same numbers; a call of another size, or anything else unexpected, starts a new
        block."""
        block = self._drift_block
        offset = at - self._drift_start
        if not (count == self._drift_chunk and self.gyro_drift_counts is self._drift_carry
                and self._drift_of is self._increments and offset >= 0
                and offset % count == 0 and offset + count <= len(block)):
            chunks = max(1, min(256, (len(self._increments) - at) // count))
            increments = self._increments[at:at + chunks * count].reshape(chunks, count, 3)
            within = increments.cumsum(axis=1)
            carries = np.concatenate([self.gyro_drift_counts[None, :], within[:, -1, :]])
            carries = carries.cumsum(axis=0)[:chunks]
            block = np.zeros((chunks * count, 6))
            block[:, :3] = (within + carries[:, None, :]).reshape(chunks * count, 3)
            self._drift_block, self._drift_start, self._drift_chunk = block, at, count
            self._drift_of = self._increments
            offset = 0
        rows = block[offset:offset + count]
        self.gyro_drift_counts = self._drift_carry = rows[-1, :3]
        return rows

    def _take_draws(self, count: int) -> int:
        """Take ``count`` draws; returns where they start in the scaled draws."""
        if self._draws_used + count > len(self._white):
            fresh = self._rng.standard_normal((max(4096, count), 9))
            self._increments = np.concatenate(
                [self._increments[self._draws_used:], fresh[:, :3] * self._drift_step])
            self._white = np.concatenate(
                [self._white[self._draws_used:], fresh[:, 3:] * self._noise])
            self._draws_used = 0
        used = self._draws_used
        self._draws_used += count
        return used

    def counts_to_physical(self, counts: np.ndarray) -> np.ndarray:
        """Nominal conversion back (no bias): rad/s for gyros, m/s^2 for accelerometers."""
        return (np.asarray(counts, dtype=float) - self._zero) / self._scale
