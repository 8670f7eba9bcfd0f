"""CMA-ES over the chosen gains (the ``cma`` package), a generation evaluated as one batch.

The search runs in coordinates of a fraction of each gain's registered range, ``u = (x -
minimum) / (maximum - minimum)``, bounded to [0, 1] by ``cma``'s boundary handling, from the
start gains with a step of ``SIGMA0`` of every range, so gains of very different sizes move
alike. The seed fixes ``cma``'s sampling (``cma`` reads a seed of 0 as "from the clock", so it
is given ``seed + 1``). The start point is evaluated first, on its own; each generation is
then asked for, evaluated through the ``Evaluator`` as one batch (in parallel on a pool or a
cluster) and told back, until the budget is spent; a last generation cut short by the budget
is evaluated but not told (``cma`` needs whole generations).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from .controllers import Gain

if TYPE_CHECKING:
    from .autotune import Evaluator

SIGMA0 = 0.03  # of each registered range


def _import_cma() -> ModuleType:
    with warnings.catch_warnings():
        # cma warns at import that matplotlib is missing (only its plots need it).
        warnings.simplefilter("ignore")
        import cma
    return cma


def cma_search(gains: Sequence[Gain], x0: np.ndarray, seed: int, ev: Evaluator,
               popsize: int | None = None) -> None:
    cma = _import_cma()
    lower = np.array([g.minimum for g in gains])
    upper = np.array([g.maximum for g in gains])
    span = upper - lower

    def to_gains(u: np.ndarray) -> dict[str, float]:
        values = np.clip(lower + np.asarray(u) * span, lower, upper)
        return {n: float(v) for n, v in zip(ev.names, values, strict=True)}

    u0 = (x0 - lower) / span
    ev.costs([to_gains(u0)])  # the start, first, as every search reports it
    options = {"seed": seed + 1, "bounds": [[0.0] * len(gains), [1.0] * len(gains)],
               "verbose": -9, "maxfevals": 10**9}
    if popsize is not None:
        options["popsize"] = popsize
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cma's notes on its own settings, not our errors
        es = cma.CMAEvolutionStrategy(u0.tolist(), SIGMA0, options)
        while ev.remaining > 0 and not es.stop():
            population = es.ask()
            values = ev.costs([to_gains(u) for u in population])
            if len(values) < len(population):
                break
            es.tell(population, values)
