"""Finding the firmware's PID controllers in its parameter registry, by a naming convention.

A controller is any name prefix ``P`` with a registered ``P.kp``; ``P.ki`` and ``P.kd`` are
its other gains when registered. ``P.enable`` and ``P.output_limit`` belong to it when they
exist, else the nearest ancestor's (``balance.enable`` switches every ``balance.*``
controller). Nothing here knows a controller by name: a firmware that registers
``arm.elbow.kp`` gets an ``arm.elbow`` row. Ranges come from the registered min/max, so the
panel and the optimiser can never ask for a value the firmware would refuse. Links pair
controllers whose names differ only in one word of a known pair (left/right, pitch/roll).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from firmware_bridge.params import ParamInfo

GAIN_TERMS = ("kp", "ki", "kd")
#: Words whose swap makes two controllers partners (edited together when linked).
PARTNER_WORDS = (("left", "right"), ("pitch", "roll"))


@dataclass(frozen=True)
class Gain:
    """One tunable parameter: its registered name, range, default and unit."""

    name: str
    term: str  # kp, ki, kd, output_limit (or enable)
    minimum: float
    maximum: float
    default: float
    unit: str = ""
    description: str = ""

    def clamp(self, value: float) -> float:
        return min(self.maximum, max(self.minimum, float(value)))

    @classmethod
    def from_info(cls, info: ParamInfo, term: str) -> Gain:
        return cls(info.name, term, float(info.minimum), float(info.maximum),
                   float(info.default), info.unit, info.description)


@dataclass(frozen=True)
class Controller:
    name: str  # the prefix, e.g. "balance.ankle_pitch"
    gains: dict[str, Gain]  # by term: kp always, ki/kd when registered
    enable: str | None = None  # parameter name (possibly shared with siblings)
    output_limit: Gain | None = None

    @property
    def group(self) -> str:
        return self.name.rsplit(".", 1)[0] if "." in self.name else ""

    @property
    def short_name(self) -> str:
        return self.name.rsplit(".", 1)[-1]

    def gain_names(self) -> list[str]:
        return [g.name for g in self.gains.values()]


def discover(infos: Iterable[ParamInfo]) -> list[Controller]:
    """Every controller the registry describes, in registration order."""
    by_name = {info.name: info for info in infos}
    controllers = []
    for name, info in by_name.items():
        if not name.endswith(".kp") or info.read_only:
            continue
        prefix = name[: -len(".kp")]
        gains = {}
        for term in GAIN_TERMS:
            found = by_name.get(f"{prefix}.{term}")
            if found is not None and not found.read_only:
                gains[term] = Gain.from_info(found, term)
        enable = _inherited(by_name, prefix, "enable")
        limit = _inherited(by_name, prefix, "output_limit")
        controllers.append(Controller(
            prefix, gains, enable,
            Gain.from_info(by_name[limit], "output_limit") if limit is not None else None))
    return controllers


def _inherited(by_name: dict[str, ParamInfo], prefix: str, leaf: str) -> str | None:
    parts = prefix.split(".")
    for n in range(len(parts), 0, -1):
        candidate = ".".join([*parts[:n], leaf])
        if candidate in by_name and not by_name[candidate].read_only:
            return candidate
    return None


def select(controllers: Sequence[Controller], names: Iterable[str]) -> list[Controller]:
    """The controllers named (full name, or the last part when unambiguous); ``KeyError`` names
    the unknown or ambiguous one and lists what exists."""
    chosen = []
    for wanted in names:
        wanted = wanted.strip()
        matches = [c for c in controllers if c.name == wanted] or \
            [c for c in controllers if c.short_name == wanted]
        if len(matches) != 1:
            known = ", ".join(c.name for c in controllers) or "none"
            what = "ambiguous" if matches else "unknown"
            raise KeyError(f"{what} controller {wanted!r} (controllers: {known})")
        if matches[0] not in chosen:
            chosen.append(matches[0])
    return chosen


def partner_name(name: str, pair: tuple[str, str]) -> str | None:
    """``name`` with one word of ``pair`` swapped for the other, or None if it has neither."""
    words = name.replace(".", "._").split("_")
    a, b = pair
    for i, word in enumerate(words):
        stripped = word.rstrip(".")
        if stripped in (a, b):
            swapped = b if stripped == a else a
            words[i] = swapped + word[len(stripped):]
            return "_".join(words).replace("._", ".")
    return None


def partners(controllers: Sequence[Controller],
             pairs: Sequence[tuple[str, str]] = PARTNER_WORDS) -> list[tuple[str, str]]:
    """Controller pairs that can be linked, each once (left/right, pitch/roll...)."""
    names = {c.name for c in controllers}
    found: list[tuple[str, str]] = []
    for c in controllers:
        for pair in pairs:
            other = partner_name(c.name, pair)
            if other in names and (other, c.name) not in found and other != c.name:
                found.append((c.name, other))
    return found
