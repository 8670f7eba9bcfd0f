"""Response metrics of one recorded signal around an event (a push, a step, a pulse).

All from a time vector ``t`` and values ``v`` and the event time ``t0``, in the signal's unit:

- baseline: mean of the samples before ``t0`` (the first sample when there are none);
- peak: the largest deviation from the baseline after ``t0`` (signed) and when it came;
- final: the value the response should settle to: ``baseline + step`` (0 for a push or a
  pulse, which should return to where they started);
- overshoot (%): for a step, how far the signal went past the final value in the step's
  direction, per unit of step; for a push or pulse, the largest swing to the other side of
  the baseline after the peak, per unit of peak;
- settling time: from ``t0`` until the signal enters ``final ± band`` for good (``band``
  defaults to 5 % of the step or of the peak); None when it is still outside at the end;
- RMS of ``v - final`` over ``[t0, t0 + window_s]``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

SETTLE_FRACTION = 0.05


@dataclass(frozen=True)
class Response:
    baseline: float
    peak: float  # signed deviation from baseline
    peak_time_s: float  # after t0
    overshoot_pct: float
    settling_time_s: float | None
    rms: float
    band: float

    def as_json(self) -> dict[str, float | None]:
        return {k: (None if v is None else round(float(v), 6)) for k, v in asdict(self).items()}


def response(t: np.ndarray, v: np.ndarray, t0: float, *, step: float = 0.0,
             band: float | None = None, window_s: float | None = None) -> Response:
    """Metrics of ``v(t)`` for an event at ``t0``; ``ValueError`` when nothing follows ``t0``."""
    t = np.asarray(t, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    if t.shape != v.shape or t.ndim != 1:
        raise ValueError("t and v must be vectors of the same length")
    after = t >= t0
    if not after.any():
        raise ValueError(f"no samples at or after the event time {t0:g} s")
    before = ~after
    baseline = float(v[before].mean()) if before.any() else float(v[0])
    ta, va = t[after], v[after]
    dev = va - baseline
    k = int(np.argmax(np.abs(dev)))
    peak = float(dev[k])
    final = baseline + step
    if step != 0.0:
        beyond = (va - final) * math.copysign(1.0, step)
        overshoot = max(0.0, float(beyond.max())) / abs(step) * 100.0
        scale = abs(step)
    else:
        opposite = -dev[k:] * math.copysign(1.0, peak) if peak != 0.0 else np.zeros(1)
        overshoot = max(0.0, float(opposite.max())) / abs(peak) * 100.0 if peak else 0.0
        scale = abs(peak)
    if band is None:
        band = SETTLE_FRACTION * scale
    outside = np.flatnonzero(np.abs(va - final) > band)
    if outside.size == 0:
        settling: float | None = 0.0
    elif outside[-1] == va.size - 1:
        settling = None
    else:
        settling = float(ta[outside[-1] + 1] - t0)
    end = t0 + window_s if window_s is not None else ta[-1]
    window = (ta <= end + 1e-12)
    rms = float(np.sqrt(np.mean((va[window] - final) ** 2)))
    return Response(baseline, peak, float(ta[k] - t0), overshoot, settling, rms, float(band))
