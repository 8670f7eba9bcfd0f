"""The auto-tuner's final choice on a validation set: the finalists of a search, re-evaluated.

The set with the lowest training cost is the winner of some hundreds of evaluations on the
same disturbances, so its training cost is biased low: part of its lead is luck with those
pushes, noise seeds and bodies (the search overfits them). With a validation set (drawn from
the training distribution with a seed of its own, none near a held-out push,
``cost.validation_set``), the search keeps ``FINALISTS`` evaluations of its budget back, then
evaluates the start and the best distinct sets found (those no worse than the start on the
training set) on the validation disturbances and returns the one that is best there (ties:
the lower training cost). The start is always a finalist, so the result is never worse than
the start on the training set nor on the validation set. The held-out set is never seen.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .disturbances import AnyDisturbance

if TYPE_CHECKING:
    from .autotune import Evaluator

FINALISTS = 5  # the start and the four best distinct sets; each one evaluation of the budget


@dataclass(frozen=True)
class Finalist:
    gains: dict[str, float]
    training_cost: float
    validation_cost: float


def finalists(candidates: Sequence[dict[str, float]], training_costs: Sequence[float],
              count: int = FINALISTS) -> list[tuple[dict[str, float], float]]:
    """The start (the first candidate) and the ``count - 1`` best distinct others no worse
    than it on the training set, with their training costs, best first after the start."""
    if not candidates:
        return []
    start, start_cost = candidates[0], training_costs[0]
    chosen = [(start, start_cost)]
    seen = {tuple(sorted(start.items()))}
    order = sorted(range(1, len(candidates)), key=lambda i: (training_costs[i], i))
    for i in order:
        if len(chosen) >= count or training_costs[i] > start_cost:
            break
        key = tuple(sorted(candidates[i].items()))
        if key not in seen:
            seen.add(key)
            chosen.append((candidates[i], training_costs[i]))
    return chosen


def choose(ev: Evaluator, validation: Sequence[AnyDisturbance], count: int = FINALISTS
           ) -> list[Finalist]:
    """Every finalist's validation cost (uncounted by ``ev``: the caller kept the budget
    back), the chosen one first."""
    todo = finalists(ev.candidates, ev.history, count)
    values = ev.costs([g for g, _ in todo], validation, count=False)
    out = [Finalist(dict(g), t, v) for (g, t), v in zip(todo, values, strict=True)]
    return sorted(out, key=lambda f: (f.validation_cost, f.training_cost))
