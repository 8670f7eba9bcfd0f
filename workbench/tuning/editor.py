"""Editing gains: clamping to registered ranges, linked partners, undo and redo, defaults.

``GainEditor`` holds the value of every tunable parameter of a set of controllers and turns
each user action into the parameter writes it implies, so the GUI only sends them. A linked
pair (``balance.ankle_pitch`` with ``balance.ankle_roll``) shares edits: setting a gain of
one sets the same gain of the other to the same value. Every action (one edit with its linked
partner, a revert, a loaded gain set) is one undo step; a new action clears the redo stack.
Values the firmware stores differently (float rounding) are recorded with ``confirm`` so the
editor never drifts from the target.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .controllers import Controller, Gain

UNDO_DEPTH = 200


@dataclass(frozen=True)
class Step:
    """One undoable action: the values it changed, before and after."""

    label: str
    before: dict[str, float]
    after: dict[str, float]


class GainEditor:
    def __init__(self, controllers: Sequence[Controller], values: Mapping[str, float]) -> None:
        self.controllers = {c.name: c for c in controllers}
        self.gains: dict[str, Gain] = {}
        self._owner: dict[str, tuple[str, str]] = {}  # gain name -> (controller, term)
        for c in controllers:
            tunables = dict(c.gains)
            if c.output_limit is not None:
                tunables["output_limit"] = c.output_limit
            for term, gain in tunables.items():
                self.gains[gain.name] = gain
                self._owner.setdefault(gain.name, (c.name, term))
        missing = [n for n in self.gains if n not in values]
        if missing:
            raise KeyError(f"no current value for {', '.join(missing)}")
        self.values = {n: float(values[n]) for n in self.gains}
        self._links: set[frozenset[str]] = set()
        self._undo: list[Step] = []
        self._redo: list[Step] = []

    # ----- links -----
    def link(self, a: str, b: str, on: bool = True) -> None:
        for name in (a, b):
            if name not in self.controllers:
                raise KeyError(f"unknown controller {name!r}")
        if a == b:
            raise ValueError("a controller cannot be linked to itself")
        pair = frozenset((a, b))
        if on:
            self._links.add(pair)
        else:
            self._links.discard(pair)

    def is_linked(self, a: str, b: str) -> bool:
        return frozenset((a, b)) in self._links

    def partners_of(self, controller: str) -> list[str]:
        """Every controller an edit of ``controller`` reaches (links are transitive)."""
        seen, todo = {controller}, [controller]
        while todo:
            current = todo.pop()
            for pair in self._links:
                if current in pair:
                    (other,) = pair - {current}
                    if other not in seen:
                        seen.add(other)
                        todo.append(other)
        seen.discard(controller)
        return sorted(seen)

    # ----- actions -----
    def set(self, name: str, value: float) -> dict[str, float]:
        """Set one gain (and its linked partners'); returns the writes to send."""
        if name not in self.gains:
            raise KeyError(f"{name!r} is not a tunable gain of these controllers")
        if not math.isfinite(float(value)):
            raise ValueError(f"{name}: {value!r} is not a finite number")
        controller, term = self._owner[name]
        wanted = {name: self.gains[name].clamp(value)}
        for other in self.partners_of(controller):
            partner = self._gain_of(other, term)
            if partner is not None and partner.name != name:
                wanted[partner.name] = partner.clamp(value)
        return self._commit(f"set {name}", wanted)

    def set_many(self, values: Mapping[str, float], label: str = "load") -> dict[str, float]:
        """Set several gains as one step (a gain set); unknown names raise ``KeyError``."""
        unknown = [n for n in values if n not in self.gains]
        if unknown:
            raise KeyError(f"not tunable here: {', '.join(unknown)}")
        return self._commit(label, {n: self.gains[n].clamp(v) for n, v in values.items()})

    def revert_to_defaults(self) -> dict[str, float]:
        return self._commit("defaults", {n: g.default for n, g in self.gains.items()})

    def undo(self) -> dict[str, float]:
        """Writes that undo the last step (empty when there is nothing to undo)."""
        if not self._undo:
            return {}
        step = self._undo.pop()
        self._redo.append(step)
        self.values.update(step.before)
        return dict(step.before)

    def redo(self) -> dict[str, float]:
        if not self._redo:
            return {}
        step = self._redo.pop()
        self._undo.append(step)
        self.values.update(step.after)
        return dict(step.after)

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def confirm(self, name: str, stored: float) -> None:
        """Record the value the firmware actually stored for ``name`` (no undo step)."""
        if name in self.values:
            self.values[name] = float(stored)

    def snapshot(self) -> dict[str, float]:
        return dict(self.values)

    # ----- internals -----
    def _gain_of(self, controller: str, term: str) -> Gain | None:
        c = self.controllers[controller]
        return c.output_limit if term == "output_limit" else c.gains.get(term)

    def _commit(self, label: str, wanted: dict[str, float]) -> dict[str, float]:
        changed = {n: v for n, v in wanted.items() if v != self.values[n]}
        if not changed:
            return {}
        step = Step(label, {n: self.values[n] for n in changed}, changed)
        self._undo.append(step)
        del self._undo[:-UNDO_DEPTH]
        self._redo.clear()
        self.values.update(changed)
        return dict(changed)
