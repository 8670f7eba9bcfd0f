"""Small variations of the simulated body: mass, friction, servo backlash, sensor bias.

A robot on the bench is never quite the model: a heavier battery, a slippery floor, worn gears,
another IMU part. ``BodyVariation`` says how one body differs from the nominal one, and
``apply`` changes a freshly built :class:`~.world.World` accordingly, before its first step:
every body's mass and rotational inertia times ``mass_scale`` (the servos' torque stays, so a
heavier robot is a weaker one), the sliding friction of every contact times
``ground_friction_scale`` (MuJoCo takes the larger of the two geoms', so scaling every geom
scales the foot-floor contact), the joints' gearbox friction times ``joint_friction_scale``, a
gear backlash of ``backlash_deg`` in every servo (:meth:`World.set_backlash`) and
``sensor_bias_counts`` added to the IMU's per-channel bias, in ADC counts (gyro x, y, z,
accelerometer x, y, z). The nominal variation changes nothing: a run with it is bit for bit a
run without.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .world import World


@dataclass(frozen=True)
class BodyVariation:
    mass_scale: float = 1.0
    ground_friction_scale: float = 1.0
    joint_friction_scale: float = 1.0
    backlash_deg: float = 0.0
    sensor_bias_counts: tuple[float, float, float, float, float, float] = (0.0,) * 6

    def __post_init__(self) -> None:
        for name in ("mass_scale", "ground_friction_scale", "joint_friction_scale"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.1 <= value <= 10.0):
                raise ValueError(f"{name} must be in 0.1..10, not {value}")
        if not (math.isfinite(self.backlash_deg) and 0.0 <= self.backlash_deg <= 10.0):
            raise ValueError(f"backlash must be in 0..10 degrees, not {self.backlash_deg}")
        if len(self.sensor_bias_counts) != 6 or not all(
                math.isfinite(b) and abs(b) <= 100.0 for b in self.sensor_bias_counts):
            raise ValueError("sensor bias: six finite counts within +-100")

    @property
    def nominal(self) -> bool:
        return self == BodyVariation()


def apply(world: World, variation: BodyVariation) -> None:
    """Change ``world`` (built, not yet stepped) as ``variation`` says."""
    if variation.nominal:
        return
    model = world.model
    if variation.mass_scale != 1.0:
        model.body_mass[:] = model.body_mass * variation.mass_scale
        model.body_inertia[:] = model.body_inertia * variation.mass_scale
    if variation.ground_friction_scale != 1.0:
        model.geom_friction[:, 0] = model.geom_friction[:, 0] * variation.ground_friction_scale
    if variation.joint_friction_scale != 1.0:
        model.dof_frictionloss[:] = model.dof_frictionloss * variation.joint_friction_scale
    if variation.backlash_deg > 0.0:
        world.set_backlash(math.radians(variation.backlash_deg))
    if any(variation.sensor_bias_counts):
        # A new array, not an update in place: the IMU recomputes its zero levels when its
        # bias array is another one.
        world.imu.bias_counts = world.imu.bias_counts + np.array(variation.sensor_bias_counts)
