"""The simulated body's plain records: its ground truth at one instant, and a push on it.

:class:`GroundTruth` is what :meth:`.world.World.ground_truth` reports straight from the
simulator (never through firmware memory); :class:`Push` is a force on the torso over a time
span, optionally building up linearly, as :meth:`.world.World.push` applies it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GroundTruth:
    time_s: float
    torso_position: tuple[float, float, float]  # m, world frame
    torso_quaternion: tuple[float, float, float, float]  # w, x, y, z
    roll_deg: float
    pitch_deg: float  # positive: leaning forward
    yaw_deg: float
    tilt_deg: float  # angle between the torso's up axis and the vertical
    height_m: float  # of the pelvis centre above the floor
    left_foot_contact: bool
    right_foot_contact: bool
    fallen: bool
    fall_time_s: float | None  # first time fallen since the last reset, None if not
    impact_time_s: float | None  # first ground contact of torso, pelvis or head since reset


@dataclass(frozen=True)
class Push:
    force: np.ndarray  # N, world frame, once fully risen
    start_s: float
    end_s: float
    rise_s: float = 0.0  # the force grows linearly from 0 over this time, then holds

    def force_at(self, time_s: float) -> np.ndarray:
        if self.rise_s <= 0.0 or time_s >= self.start_s + self.rise_s:
            return self.force
        return self.force * ((time_s - self.start_s) / self.rise_s)
