"""A wider training set for the auto-tuner: pushes and body variations from a seeded generator.

A ``Disturbance`` is a push (``PushSpec``) run with its own sensor-noise seed on a body that
may differ a little from the nominal one (``BodyVariation``: mass, ground and gearbox
friction, servo backlash, IMU bias). ``draw(count, seed, avoid)`` draws ``count`` of them from
``numpy``'s generator seeded with ``seed``: a direction anywhere around, a strength and an
instant within the envelope of the documented pushes (``RANGES``), standing or (one in three)
walking, a noise seed, and a variation within ``VARIATION``. A draw that comes near one of
``avoid`` (the held-out pushes: the same mode, direction within ``NEAR_DEG``, force within
``NEAR_N`` and instant within ``NEAR_S``) is drawn again, so the held-out set stays disjoint
from what the search sees, not only different by a hair. The same ``count`` and ``seed``
give the same disturbances; a larger ``count`` extends a smaller one's list.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from firmware_bridge.simbody.variations import BodyVariation

from .experiments import PushSpec

# Strength (N over 0.1 s) and instant (s) of a drawn push: about the documented sets' envelope.
RANGES = {"standing_n": (8.5, 11.5), "walking_n": (4.5, 7.0), "at_s": (0.8, 1.2)}
WALKING_SHARE = 1 / 3
PUSH_S = 0.1
# Variations: uniform within these (sensor bias: per channel, counts).
VARIATION = {"mass_scale": 0.05, "ground_friction_scale": 0.2, "joint_friction_scale": 0.3,
             "backlash_deg": (0.0, 0.4), "sensor_bias_counts": 3.0}
# How near a drawn push may come to one of ``avoid`` before it is drawn again.
NEAR_DEG, NEAR_N, NEAR_S = 15.0, 1.5, 0.15
SEED_SPACE = 2**31  # drawn noise seeds, far from the small seeds a user passes


@dataclass(frozen=True)
class Disturbance:
    push: PushSpec
    seed: int | None = None  # the run's sensor-noise seed; None: the evaluation's
    body: BodyVariation = field(default_factory=BodyVariation)

    @property
    def label(self) -> str:
        return self.push.label


#: What a cost evaluates: a plain push (the evaluation's seed, the nominal body) or one drawn.
AnyDisturbance = PushSpec | Disturbance


def near(a: PushSpec, b: PushSpec) -> bool:
    """Whether two pushes are too alike to count one as held out from the other."""
    turn = abs((a.direction_deg - b.direction_deg + 180.0) % 360.0 - 180.0)
    return (a.walking == b.walking and turn < NEAR_DEG and abs(a.force_n - b.force_n) < NEAR_N
            and abs(a.at_s - b.at_s) < NEAR_S)


def push_of(item: AnyDisturbance) -> PushSpec:
    return item.push if isinstance(item, Disturbance) else item


TRAINING_STREAM, VALIDATION_STREAM = 0x7D15, 0x7A11


def draw(count: int, seed: int, avoid: Sequence[AnyDisturbance] = (),
         seconds: float = 2.5, stream: int = TRAINING_STREAM) -> tuple[Disturbance, ...]:
    """``count`` disturbances from a generator seeded with ``seed``, none near ``avoid``
    (``stream`` tells the training draws from the validation ones of the same seed)."""
    if count < 0:
        raise ValueError(f"the number of disturbances must not be negative, not {count}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, stream]))
    avoided = [push_of(a) for a in avoid]
    out: list[Disturbance] = []
    while len(out) < count:
        walking = bool(rng.random() < WALKING_SHARE)
        low, high = RANGES["walking_n" if walking else "standing_n"]
        push = PushSpec(round(float(rng.uniform(low, high)), 3),
                        round(float(rng.uniform(0.0, 360.0)), 2), PUSH_S,
                        round(float(rng.uniform(*RANGES["at_s"])), 2), seconds, walking)
        body = _variation(rng)
        noise_seed = int(rng.integers(1000, SEED_SPACE))
        if any(near(push, a) for a in avoided):
            continue
        out.append(Disturbance(push, noise_seed, body))
    return tuple(out)


def _variation(rng: np.random.Generator) -> BodyVariation:
    v = VARIATION
    scale = {k: round(1.0 + float(rng.uniform(-v[k], v[k])), 4)
             for k in ("mass_scale", "ground_friction_scale", "joint_friction_scale")}
    bias = tuple(round(float(b), 3) for b in rng.uniform(-v["sensor_bias_counts"],
                                                         v["sensor_bias_counts"], 6))
    return BodyVariation(backlash_deg=round(float(rng.uniform(*v["backlash_deg"])), 3),
                         sensor_bias_counts=bias, **scale)  # type: ignore[arg-type]
