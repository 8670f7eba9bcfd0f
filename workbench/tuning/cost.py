"""The auto-tuner's cost: how badly a gain set handles a set of pushes on the simulated robot.

One disturbance is a ``PushSpec`` (direction, strength, timing; standing or walking) run on a
fresh simulated robot with the gains under test. Its cost is

    J = RMS(tilt - tilt before the push) over [push, end]   (degrees)
        + FALL_PENALTY * (1 + (end - fall time) / run length)   if the robot fell,

so staying upright matters most, an earlier fall is worse than a later one (which gives the
optimiser a slope even among gain sets that all fall), and among upright sets the one that
leans least and recovers soonest wins. A set's cost is the mean over its disturbances. The
training set is what the search sees; the held-out set uses other directions, strengths and
timings and is only ever evaluated for the report, never searched on. ``training_set(n,
seed)`` widens the training set by ``n`` disturbances drawn from a seeded generator
(``disturbances.draw``: random pushes, noise seeds and small body variations), none near a
held-out push; a ``Disturbance`` runs with its own noise seed and body, a plain ``PushSpec``
with the evaluation's seed on the nominal body. ``validation_set(n, seed)`` draws ``n`` more
from another stream, for the tuner's final choice.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import simrun
from .disturbances import VALIDATION_STREAM, AnyDisturbance, Disturbance, draw
from .experiments import PushSpec, Run

FALL_PENALTY = 100.0
RUN_S = 2.5

TRAINING: tuple[PushSpec, ...] = (
    PushSpec(11.0, 0.0, 0.1, 1.0, RUN_S),
    PushSpec(10.0, 90.0, 0.1, 1.0, RUN_S),
    PushSpec(11.0, 180.0, 0.1, 1.0, RUN_S),
    PushSpec(10.0, 270.0, 0.1, 1.0, RUN_S),
    PushSpec(6.0, 0.0, 0.1, 1.0, RUN_S, walking=True),
    PushSpec(6.0, 90.0, 0.1, 1.0, RUN_S, walking=True),
)
HOLDOUT: tuple[PushSpec, ...] = (
    PushSpec(10.5, 45.0, 0.1, 0.8, RUN_S),
    PushSpec(9.0, 135.0, 0.1, 1.2, RUN_S),
    PushSpec(11.5, 225.0, 0.1, 0.9, RUN_S),
    PushSpec(9.5, 315.0, 0.1, 1.1, RUN_S),
    PushSpec(7.0, 180.0, 0.1, 1.1, RUN_S, walking=True),
    PushSpec(5.0, 270.0, 0.1, 0.9, RUN_S, walking=True),
)




def training_set(extra: int = 0, seed: int = 0) -> tuple[AnyDisturbance, ...]:
    """The documented training pushes and ``extra`` drawn ones (seeded), none held out."""
    return TRAINING + draw(extra, seed, avoid=HOLDOUT, seconds=RUN_S)


def validation_set(count: int, seed: int = 0) -> tuple[AnyDisturbance, ...]:
    """``count`` disturbances drawn like the training ones but from a stream of their own
    (other pushes, noise seeds and bodies for the same seed), none near a held-out push: what
    the tuner's finalists are compared on (``validation.py``)."""
    return draw(count, seed, avoid=HOLDOUT, seconds=RUN_S, stream=VALIDATION_STREAM)


@dataclass(frozen=True)
class Evaluation:
    cost: float
    costs: tuple[float, ...]  # per disturbance
    falls: int


def disturbance_cost(run: Run) -> float:
    after = run.t >= run.event_s
    tilt = run.channels["truth.tilt_deg"]
    before = tilt[~after]
    baseline = float(before.mean()) if before.size else float(tilt[0])
    cost = float(np.sqrt(np.mean((tilt[after] - baseline) ** 2)))
    if run.fell and run.fall_time_s is not None:
        end = float(run.t[-1])
        cost += FALL_PENALTY * (1.0 + max(0.0, end - run.fall_time_s) / end)
    return cost


def evaluate(gains: Mapping[str, float], disturbances: Sequence[AnyDisturbance], *,
             seed: int = 0,
             library_path: Path | None = None, cancel: simrun.CancelToken | None = None,
             on_run: Callable[[Run], None] | None = None) -> Evaluation:
    """Mean cost of ``gains`` over ``disturbances`` (each on a fresh robot, same seed)."""
    if not disturbances:
        raise ValueError("a cost needs at least one disturbance")
    costs = []
    falls = 0
    for item in disturbances:
        if isinstance(item, Disturbance):
            spec, run_seed, body = item.push, (seed if item.seed is None else item.seed), item.body
        else:
            spec, run_seed, body = item, seed, None
        run = simrun.run(spec, gains, seed=run_seed, library_path=library_path, cancel=cancel,
                         truth=False, body=body)
        if on_run is not None:
            on_run(run)
        costs.append(disturbance_cost(run))
        falls += run.fell
    return Evaluation(float(np.mean(costs)), tuple(costs), falls)
