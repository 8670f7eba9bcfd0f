"""The auto-tuner: Nelder-Mead (``scipy.optimize.minimize``) over chosen gains, on the sim.

The search runs in scaled coordinates, one unit per gain being ``max(10 % of its start value,
0.2 % of its registered range)``, within the registered ranges (bounded Nelder-Mead), so gains
of very different sizes move alike. The seed fixes the simulated sensor noise and the signs of
the first simplex's steps; with the same seed, budget and firmware a search repeats exactly.
Every evaluation (the mean cost over the training disturbances, ``cost.py``) is counted against
``budget``; the start point is the first. ``progress`` hears each evaluation with the best set
so far; ``cancel`` stops between disturbances, keeping the best set found. Afterwards the
start and the best set are both evaluated on the held-out disturbances.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize

from . import cost as costs
from .controllers import Gain
from .experiments import PushSpec
from .simrun import Cancelled, CancelToken


@dataclass(frozen=True)
class Progress:
    evaluations: int
    budget: int
    cost: float  # of this evaluation
    best_cost: float
    best_gains: dict[str, float]
    elapsed_s: float


@dataclass
class TuneResult:
    start_gains: dict[str, float]
    gains: dict[str, float]  # best found
    default_cost: float  # training cost of the start (the defaults unless told otherwise)
    tuned_cost: float
    default_holdout_cost: float | None
    tuned_holdout_cost: float | None
    evaluations: int
    elapsed_s: float
    cancelled: bool = False
    history: list[float] = field(default_factory=list)

    @property
    def evaluations_per_minute(self) -> float:
        return self.evaluations * 60.0 / self.elapsed_s if self.elapsed_s > 0 else 0.0

    def as_json(self) -> dict[str, Any]:
        return {"default_cost": self.default_cost, "tuned_cost": self.tuned_cost,
                "default_holdout_cost": self.default_holdout_cost,
                "tuned_holdout_cost": self.tuned_holdout_cost, "gains": self.gains,
                "start_gains": self.start_gains, "evaluations": self.evaluations,
                "elapsed_s": round(self.elapsed_s, 3),
                "evaluations_per_minute": round(self.evaluations_per_minute, 2),
                "cancelled": self.cancelled, "history": self.history}


class _BudgetSpent(Exception):
    pass


def tune(gains: Sequence[Gain], *, budget: int = 40, seed: int = 0,
         start: Mapping[str, float] | None = None,
         training: Sequence[PushSpec] = costs.TRAINING,
         holdout: Sequence[PushSpec] | None = costs.HOLDOUT,
         progress: Callable[[Progress], None] | None = None,
         cancel: CancelToken | None = None, library_path: Path | None = None) -> TuneResult:
    """Search ``gains`` (from ``start``, default their registered defaults)."""
    if not gains:
        raise ValueError("nothing to tune: no gains chosen")
    if budget < 1:
        raise ValueError(f"the budget must be at least one evaluation, not {budget}")
    names = [g.name for g in gains]
    x0 = np.array([g.clamp((start or {}).get(g.name, g.default)) for g in gains])
    scale = np.array([max(0.1 * abs(v), 0.002 * (g.maximum - g.minimum))
                      for v, g in zip(x0, gains, strict=True)])
    lower = np.array([g.minimum for g in gains])
    upper = np.array([g.maximum for g in gains])
    rng = np.random.default_rng(seed)
    signs = rng.choice([-1.0, 1.0], size=len(gains))
    # A step that would leave the range goes the other way instead.
    signs = np.where(x0 + signs * scale > upper, -1.0, signs)
    signs = np.where(x0 + signs * scale < lower, 1.0, signs)
    simplex = np.vstack([np.zeros(len(gains)), np.diag(signs)])
    bounds = list(zip((lower - x0) / scale, (upper - x0) / scale, strict=True))
    history: list[float] = []
    best: dict[str, Any] = {"cost": np.inf, "gains": dict(zip(names, x0.tolist(), strict=True))}
    t0 = time.perf_counter()

    def to_gains(z: np.ndarray) -> dict[str, float]:
        values = np.clip(x0 + np.asarray(z) * scale, lower, upper)
        return {n: float(v) for n, v in zip(names, values, strict=True)}

    def objective(z: np.ndarray) -> float:
        if len(history) >= budget:
            raise _BudgetSpent
        candidate = to_gains(z)
        value = costs.evaluate(candidate, training, seed=seed, library_path=library_path,
                               cancel=cancel).cost
        history.append(value)
        if value < best["cost"]:
            best.update(cost=value, gains=candidate)
        if progress is not None:
            progress(Progress(len(history), budget, value, best["cost"], dict(best["gains"]),
                              time.perf_counter() - t0))
        return value

    cancelled = False
    try:
        minimize(objective, np.zeros(len(gains)), method="Nelder-Mead", bounds=bounds,
                 options={"initial_simplex": simplex, "maxfev": budget, "xatol": 1e-3,
                          "fatol": 1e-3})
    except _BudgetSpent:
        pass
    except Cancelled:
        cancelled = True
    elapsed = time.perf_counter() - t0
    start_gains = to_gains(np.zeros(len(gains)))
    if not history:  # cancelled before the first evaluation finished
        return TuneResult(start_gains, start_gains, float("nan"), float("nan"), None, None, 0,
                          elapsed, True, history)
    default_holdout = tuned_holdout = None
    if holdout and not cancelled:
        default_holdout = costs.evaluate(start_gains, holdout, seed=seed,
                                         library_path=library_path, cancel=cancel).cost
        tuned_holdout = costs.evaluate(best["gains"], holdout, seed=seed,
                                       library_path=library_path, cancel=cancel).cost
    return TuneResult(start_gains, dict(best["gains"]), history[0], float(best["cost"]),
                      default_holdout, tuned_holdout, len(history), elapsed, cancelled,
                      history)
