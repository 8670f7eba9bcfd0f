"""The value axis of a live plot following its data, with hysteresis so it rarely moves.

Re-scaling the value axis on every frame costs a new set of ticks and labels each time and
makes the plot jitter. ``follow_range`` keeps the current range while the data stays inside
it and still fills a fair share of it, and otherwise proposes a new one with headroom, so a
slowly growing signal moves the axis now and then rather than every frame.
"""

from __future__ import annotations

#: Headroom added on each side when the range is changed, as a share of the data's span.
HEADROOM = 0.1
#: The range is tightened once the data fills less than this share of it.
MIN_FILL = 0.4


def follow_range(current: tuple[float, float] | None, lo: float, hi: float
                 ) -> tuple[float, float] | None:
    """A new (low, high) for data spanning ``lo..hi``, or None when ``current`` still fits."""
    if hi < lo:
        raise ValueError(f"data range {lo}..{hi} is reversed")
    span = hi - lo
    if span == 0.0:  # a constant: give it a visible band around its value
        span = max(abs(hi) * 0.1, 1e-9)
        lo, hi = lo - span / 2, hi + span / 2
    if current is not None:
        c_lo, c_hi = current
        if c_lo <= lo and hi <= c_hi and span >= MIN_FILL * (c_hi - c_lo):
            return None
    return lo - HEADROOM * span, hi + HEADROOM * span
