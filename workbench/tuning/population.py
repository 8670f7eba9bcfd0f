"""CMA-ES over the chosen gains (the ``cma`` package), a generation evaluated as one batch.

The search runs in the same scaled coordinates as Nelder-Mead (``search.search_units``: one
unit per gain is ``max(10 % of its start value, 0.2 % of its registered range)``), ``z = (x -
start) / unit``, bounded by the registered ranges through ``cma``'s boundary handling, from
the start gains with a first step of ``SIGMA0`` units; ``cma`` widens or narrows the step as
the search goes. Not a fraction of each range: the ranges are much wider than the region where
the robot stands (a derivative gain of 0.004 of a registered ±0.2 already makes it fall), and a
first step of 3 % of them put every first generation among the falls. The seed fixes ``cma``'s
sampling (``cma`` reads a seed of 0 as "from the clock", so it is given ``seed + 1``). The
start point is evaluated first, on its own; each generation is then asked for, evaluated
through the ``Evaluator`` as one batch (in parallel on a pool or a cluster) and told back,
until the budget is spent; a last generation cut short by the budget is evaluated but not
told (``cma`` needs whole generations).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from .controllers import Gain
from .search import search_units

if TYPE_CHECKING:
    from .autotune import Evaluator

SIGMA0 = 2.0  # search units (``search_units``)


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
    unit = search_units(gains, x0)

    def to_gains(z: np.ndarray) -> dict[str, float]:
        values = np.clip(x0 + np.asarray(z) * unit, lower, upper)
        return {n: float(v) for n, v in zip(ev.names, values, strict=True)}

    ev.costs([to_gains(np.zeros(len(gains)))])  # the start, first, as every search reports it
    options = {"seed": seed + 1,
               "bounds": [((lower - x0) / unit).tolist(), ((upper - x0) / unit).tolist()],
               "verbose": -9, "maxfevals": 10**9}
    if popsize is not None:
        options["popsize"] = popsize
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cma's notes on its own settings, not our errors
        es = cma.CMAEvolutionStrategy([0.0] * len(gains), SIGMA0, options)
        while ev.remaining > 0 and not es.stop():
            population = es.ask()
            values = ev.costs([to_gains(z) for z in population])
            if len(values) < len(population):
                break
            es.tell(population, values)
