"""The auto-tuner: CMA-ES or bounded Nelder-Mead over chosen gains, on the simulated robot.

Two optimisers search within the registered ranges. ``nelder-mead`` (``scipy.optimize``)
runs in scaled coordinates, one unit per gain being ``max(10 % of its start value, 0.2 % of
its registered range)`` (``search.search_units``), so gains of very different sizes move
alike; the seed fixes the signs of the first simplex's steps, whose corners are evaluated
together. ``cma`` (the ``cma`` package, ``population.py``) samples a generation of
candidates at a time in the same units, bounded by the ranges, seeded. The seed also fixes
the simulated sensor noise (of the pushes without a seed of their own); with the same seed,
budget, optimiser, training set and firmware a search repeats exactly, whichever executor
runs it. Evaluations (the mean cost over the training disturbances,
``cost.py``) go through ``executor`` (``executors.py``: a process pool, a Dask client; none
runs them here, one at a time), a batch at a time, and are recorded in submission order, so
the history does not depend on which worker finishes first. Every evaluation counts against
``budget``; the start point is the first. ``progress`` hears each evaluation with the best set
so far; ``cancel`` stops the search (between disturbances here, between evaluations on an
executor), keeping the best set found. With a ``validation`` set, the last evaluations of the
budget go to the finalists of the search on it, and the one best there is returned
(``validation.py``: against the winner's luck with the training pushes). Afterwards the start
and the returned set are both evaluated on the held-out disturbances.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize

from . import cost as costs
from .controllers import Gain
from .disturbances import AnyDisturbance
from .executors import evaluate_task
from .run_records import RunSaver
from .search import search_units
from .simrun import Cancelled, CancelToken
from .validation import FINALISTS, choose

OPTIMIZERS = ("cma", "nelder-mead")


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
    optimizer: str = "nelder-mead"
    training_pushes: int = 0
    validation_pushes: int = 0
    default_validation_cost: float | None = None
    tuned_validation_cost: float | None = None
    best_training_gains: dict[str, float] | None = None  # when validation chose another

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
                "cancelled": self.cancelled, "history": self.history,
                "optimizer": self.optimizer, "training_pushes": self.training_pushes,
                "validation_pushes": self.validation_pushes,
                "default_validation_cost": self.default_validation_cost,
                "tuned_validation_cost": self.tuned_validation_cost,
                "best_training_gains": self.best_training_gains}


class BudgetSpent(Exception):
    pass


class Evaluator:
    """Runs batches of candidate gain sets, counts them against the budget, keeps the best."""

    def __init__(self, names: Sequence[str], start: dict[str, float], budget: int, seed: int,
                 training: Sequence[AnyDisturbance], executor: Executor | None,
                 library_path: Path | None, cancel: CancelToken | None,
                 progress: Callable[[Progress], None] | None) -> None:
        self.names = list(names)
        self.budget = budget
        self.seed = seed
        self.training = tuple(training)
        self.executor = executor
        self.library_path = library_path
        self.cancel = cancel
        self.progress = progress
        self.history: list[float] = []
        self.candidates: list[dict[str, float]] = []  # what each history entry evaluated
        self.record_dir: Path | None = None  # each evaluation's runs saved here, if set
        self._batches = 0
        self.best_cost = float("inf")
        self.best_gains = dict(start)
        self.t0 = time.perf_counter()

    @property
    def remaining(self) -> int:
        return self.budget - len(self.history)

    def costs(self, candidates: Sequence[dict[str, float]],
              disturbances: Sequence[AnyDisturbance] | None = None, count: bool = True
              ) -> list[float]:
        """The costs of ``candidates`` (cut to the budget left when counted), in order."""
        todo = list(candidates)
        if count:
            if self.remaining <= 0:
                raise BudgetSpent
            todo = todo[:self.remaining]
        specs = self.training if disturbances is None else tuple(disturbances)
        values = []
        # Recorded as each result arrives, in order: progress (and a cancel it triggers) sees
        # every evaluation before the next one is recorded.
        for candidate, value in zip(todo, self._evaluate(todo, specs), strict=False):
            values.append(value)
            if count:
                self._record(candidate, value)
        return values

    def _evaluate(self, todo: list[dict[str, float]], specs: tuple[AnyDisturbance, ...]
                  ) -> Iterator[float]:
        self._batches += 1
        first = len(self.history) + 1
        names = [f"eval-{first + i:04d}" if specs is self.training
                 else f"batch{self._batches:03d}-{i + 1}" for i in range(len(todo))]
        record = None if self.record_dir is None else str(self.record_dir)
        if self.executor is None:
            for c, name in zip(todo, names, strict=True):
                saver = RunSaver(record, name) if record is not None else None
                yield costs.evaluate(c, specs, seed=self.seed, library_path=self.library_path,
                                     cancel=self.cancel, on_run=saver).cost
            return
        path = None if self.library_path is None else str(self.library_path)
        futures: list[Any] = [self.executor.submit(evaluate_task, c, specs, self.seed, path,
                                                   record, name)
                              for c, name in zip(todo, names, strict=True)]
        try:
            for future in futures:
                yield float(self._result(future).cost)
        finally:
            for f in futures:
                f.cancel()

    def _result(self, future: Any) -> costs.Evaluation:
        # Polled with a timeout, not concurrent.futures.wait: a Dask future is not a
        # concurrent.futures.Future, but both take result(timeout=...).
        while True:
            if self.cancel is not None and self.cancel.cancelled:
                raise Cancelled("cancelled")
            try:
                return future.result(timeout=0.2)
            except TimeoutError:
                continue

    def _record(self, candidate: dict[str, float], value: float) -> None:
        self.history.append(value)
        self.candidates.append(dict(candidate))
        if value < self.best_cost:
            self.best_cost = value
            self.best_gains = dict(candidate)
        if self.progress is not None:
            self.progress(Progress(len(self.history), self.budget, value, self.best_cost,
                                   dict(self.best_gains), time.perf_counter() - self.t0))


def tune(gains: Sequence[Gain], *, budget: int = 40, seed: int = 0,
         start: Mapping[str, float] | None = None,
         training: Sequence[AnyDisturbance] = costs.TRAINING,
         holdout: Sequence[AnyDisturbance] | None = costs.HOLDOUT,
         progress: Callable[[Progress], None] | None = None,
         cancel: CancelToken | None = None, library_path: Path | None = None,
         executor: Executor | None = None, optimizer: str = "nelder-mead",
         record_dir: Path | None = None,
         validation: Sequence[AnyDisturbance] = ()) -> TuneResult:
    """Search ``gains`` (from ``start``, default their registered defaults); with
    ``record_dir`` every run of every evaluation is saved there as a recording
    (``eval-NNNN-K-….mcap`` on the training pushes, ``batchNNN-…`` on the others); with
    ``validation`` the last ``FINALISTS`` evaluations of the budget choose among the best
    sets found on those disturbances (``validation.py``)."""
    if not gains:
        raise ValueError("nothing to tune: no gains chosen")
    if budget < 1:
        raise ValueError(f"the budget must be at least one evaluation, not {budget}")
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"the optimizer must be one of {', '.join(OPTIMIZERS)}, "
                         f"not {optimizer!r}")
    if optimizer == "cma" and len(gains) < 2:
        raise ValueError("CMA-ES needs at least two gains; use nelder-mead for one")
    kept = FINALISTS if validation else 0
    if budget <= kept:
        raise ValueError(f"with a validation set the budget must exceed {kept} evaluations "
                         f"(the finalists'), not {budget}")
    names = [g.name for g in gains]
    x0 = np.array([g.clamp((start or {}).get(g.name, g.default)) for g in gains])
    start_gains = {n: float(v) for n, v in zip(names, x0, strict=True)}
    ev = Evaluator(names, start_gains, budget - kept, seed, training, executor, library_path,
                   cancel, progress)
    ev.record_dir = record_dir
    cancelled = False
    try:
        if optimizer == "cma":
            from .population import cma_search
            cma_search(gains, x0, seed, ev)
        else:
            _nelder_mead(gains, x0, seed, ev)
    except BudgetSpent:
        pass
    except Cancelled:
        cancelled = True
    elapsed = time.perf_counter() - ev.t0
    if not ev.history:  # cancelled before the first evaluation finished
        return TuneResult(start_gains, start_gains, float("nan"), float("nan"), None, None, 0,
                          elapsed, True, [], optimizer, len(training))
    chosen, chosen_cost, evaluations = dict(ev.best_gains), float(ev.best_cost), len(ev.history)
    extra: dict[str, Any] = {}
    if validation and not cancelled:
        try:
            finals = choose(ev, validation)
        except Cancelled:
            cancelled, finals = True, []
        if finals:
            start_final = next(f for f in finals if f.gains == start_gains)
            chosen, chosen_cost = finals[0].gains, finals[0].training_cost
            evaluations += len(finals)
            extra = {"validation_pushes": len(validation),
                     "default_validation_cost": start_final.validation_cost,
                     "tuned_validation_cost": finals[0].validation_cost,
                     "best_training_gains": (dict(ev.best_gains)
                                             if chosen != ev.best_gains else None)}
        elapsed = time.perf_counter() - ev.t0
    default_holdout = tuned_holdout = None
    if holdout and not cancelled:
        default_holdout, tuned_holdout = ev.costs([start_gains, chosen], holdout, count=False)
    return TuneResult(start_gains, chosen, ev.history[0], chosen_cost, default_holdout,
                      tuned_holdout, evaluations, elapsed, cancelled, list(ev.history),
                      optimizer, len(training), **extra)


def _nelder_mead(gains: Sequence[Gain], x0: np.ndarray, seed: int, ev: Evaluator) -> None:
    scale = search_units(gains, x0)
    lower = np.array([g.minimum for g in gains])
    upper = np.array([g.maximum for g in gains])
    rng = np.random.default_rng(seed)
    signs = rng.choice([-1.0, 1.0], size=len(gains))
    # A step that would leave the range goes the other way instead.
    signs = np.where(x0 + signs * scale > upper, -1.0, signs)
    signs = np.where(x0 + signs * scale < lower, 1.0, signs)
    simplex = np.vstack([np.zeros(len(gains)), np.diag(signs)])
    bounds = list(zip((lower - x0) / scale, (upper - x0) / scale, strict=True))

    def to_gains(z: np.ndarray) -> dict[str, float]:
        values = np.clip(x0 + np.asarray(z) * scale, lower, upper)
        return {n: float(v) for n, v in zip(ev.names, values, strict=True)}

    # The simplex's corners do not depend on each other: evaluate them as one batch (in
    # parallel on a pool), then answer the optimiser's first calls from these results.
    known: dict[tuple[float, ...], float] = {}
    corners = [to_gains(z) for z in simplex]
    for z, value in zip(simplex, ev.costs(corners), strict=False):
        known[tuple(to_gains(z).values())] = value

    def objective(z: np.ndarray) -> float:
        key = tuple(to_gains(z).values())
        if key in known:
            return known.pop(key)
        return ev.costs([to_gains(z)])[0]

    minimize(objective, np.zeros(len(gains)), method="Nelder-Mead", bounds=bounds,
             options={"initial_simplex": simplex, "maxfev": ev.budget,
                      "xatol": 1e-3, "fatol": 1e-3})
