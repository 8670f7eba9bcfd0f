"""What to tune, by name: the controllers' gains of the simulated firmware, for CLI and worker.

``tunable_gains`` discovers the controllers in the simulated firmware's registry
(``controllers.discover``), keeps those named (all when none are) and returns the chosen
terms of each (Kp and Kd by default: the integral of a rate error is a tilt feedback that the
firmware bounds tightly, and every extra dimension costs the simplex an evaluation).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from . import simrun
from .controllers import GAIN_TERMS, Controller, Gain, discover, select

DEFAULT_TERMS = ("kp", "kd")


def tunable_gains(controller_names: Sequence[str] = (), terms: Sequence[str] = DEFAULT_TERMS,
                  library_path: Path | None = None) -> tuple[list[Controller], list[Gain]]:
    bad = [t for t in terms if t not in GAIN_TERMS]
    if bad or not terms:
        raise ValueError(f"terms must be some of {', '.join(GAIN_TERMS)}, not {', '.join(bad)}")
    found = discover(simrun.parameter_infos(library_path))
    if not found:
        raise ValueError("the firmware registers no controllers (no parameter named *.kp)")
    chosen = select(found, controller_names) if controller_names else found
    gains = [c.gains[t] for c in chosen for t in terms if t in c.gains]
    return chosen, gains
