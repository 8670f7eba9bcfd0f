"""What to tune, by name: the controllers' gains of the simulated firmware, for CLI and worker.

``tunable_gains`` discovers the controllers in the simulated firmware's registry
(``controllers.discover``), keeps those named (all when none are) and returns the chosen
terms of each (Kp and Kd by default: the integral of a rate error is a tilt feedback that the
firmware bounds tightly, and every extra dimension costs the simplex an evaluation), then any
other parameter named in ``extra`` (``balance.lean.gain``: a float parameter the firmware lets
be written, bounded by its registered range like every gain).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from firmware_bridge.params import ParamType

from . import simrun
from .controllers import GAIN_TERMS, Controller, Gain, discover, select

DEFAULT_TERMS = ("kp", "kd")


def tunable_gains(controller_names: Sequence[str] = (), terms: Sequence[str] = DEFAULT_TERMS,
                  library_path: Path | None = None, extra: Sequence[str] = ()
                  ) -> tuple[list[Controller], list[Gain]]:
    bad = [t for t in terms if t not in GAIN_TERMS]
    if bad or not terms:
        raise ValueError(f"terms must be some of {', '.join(GAIN_TERMS)}, not {', '.join(bad)}")
    infos = simrun.parameter_infos(library_path)
    found = discover(infos)
    if not found:
        raise ValueError("the firmware registers no controllers (no parameter named *.kp)")
    chosen = select(found, controller_names) if controller_names else found
    gains = [c.gains[t] for c in chosen for t in terms if t in c.gains]
    by_name = {i.name: i for i in infos}
    for name in extra:
        info = by_name.get(name.strip())
        if info is None:
            raise KeyError(f"unknown parameter {name.strip()!r}")
        if info.read_only or info.type != ParamType.F32 or info.maximum <= info.minimum:
            raise ValueError(f"{info.name} cannot be tuned (read-only, not a float or no range)")
        if all(g.name != info.name for g in gains):
            gains.append(Gain.from_info(info, info.name.rsplit(".", 1)[-1]))
    return chosen, gains


def search_units(gains: Sequence[Gain], start: np.ndarray) -> np.ndarray:
    """The optimisers' unit per gain: ``max(10 % of its start value, 0.2 % of its registered
    range)``, so that gains of very different sizes move alike."""
    return np.array([max(0.1 * abs(float(v)), 0.002 * (g.maximum - g.minimum))
                     for v, g in zip(start, gains, strict=True)])
