"""A scenario's metrics: ground truth and firmware samples gathered every cycle, then summed up.

:class:`RunMetrics` takes the simulator's ground truth once per 10 ms cycle (never firmware
memory: tilt, height, heading, falls and impacts) and what the runner read from the firmware
at the end of the cycle (the head reflex's trigger counter, the servo and motion-module joint
targets); ``values`` turns both into the metrics named in ``spec.METRICS`` and ``check``
compares one with a scenario's expectation. What each metric means is in ``docs/scenarios.md``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from firmware_bridge.sim.robot import SimRobot
from firmware_bridge.sim.runner import CYCLE_US
from firmware_bridge.simbody import JOINT_NAMES

UPRIGHT_TILT_DEG = 25.0
UPRIGHT_HEIGHT_M = 0.2
# Joints whose target accelerations count: the head is left out, since the head reflex moves
# it to the safe pose at once by design.
ACCEL_JOINTS = [i for i, name in enumerate(JOINT_NAMES) if not name.startswith("head")]

Episode = dict[str, float | None]


class RunMetrics:
    """Accumulates one run's ground truth and firmware samples, once per cycle."""

    def __init__(self, robot: SimRobot) -> None:
        truth = robot.ground_truth()
        self.pelvis = robot.world.model.body("pelvis").id
        self.heading = robot.world.heading_deg
        self.turned = 0.0
        self.upright_since: float | None = 0.0 if self._upright(robot) else None
        self.min_height = float(robot.world.data.xpos[self.pelvis][2])
        self.reflex_time: float | None = None
        self.reflex_triggers0: int | None = None
        self.reflex_triggers = 0
        self.targets: list[np.ndarray] = []
        self.module_targets: list[np.ndarray] = []
        self.trigger_times: list[float] = []
        self.episodes: list[Episode] = [self._episode(0.0)]
        self.start_xy = np.array(truth.torso_position[:2])
        self.start_heading = robot.world.heading_deg
        self.max_tilt = truth.tilt_deg
        self.gyro_sq_sum = 0.0
        self.samples = 0
        self.fall_time: float | None = None
        self.impact_time: float | None = None

    @staticmethod
    def _episode(start_s: float) -> Episode:
        return {"start_s": start_s, "fall_s": None, "impact_s": None, "reflex_s": None}

    def new_episode(self, now_s: float) -> None:
        """A ``reset``, ``lay`` or ``push``: a new part of the run (a reset or lay also
        restarts the world's fall and impact times)."""
        self.episodes.append(self._episode(now_s))

    def sample(self, robot: SimRobot) -> None:
        # The cheap parts of the ground truth only: this runs every cycle.
        world = robot.world
        self.max_tilt = max(self.max_tilt, world.tilt_deg)
        rate = np.degrees(world.data.sensordata[:3])
        self.gyro_sq_sum += float(rate @ rate)
        self.samples += 1
        if self.fall_time is None and world.fall_time_s is not None:
            self.fall_time = world.fall_time_s
        if self.impact_time is None and world.impact_time_s is not None:
            self.impact_time = world.impact_time_s
        episode = self.episodes[-1]
        if episode["fall_s"] is None and world.fall_time_s is not None:
            episode["fall_s"] = round(world.fall_time_s, 4)
        if episode["impact_s"] is None and world.impact_time_s is not None:
            episode["impact_s"] = round(world.impact_time_s, 4)
        self.min_height = min(self.min_height, float(world.data.xpos[self.pelvis][2]))
        heading = world.heading_deg
        self.turned += (heading - self.heading + 180.0) % 360.0 - 180.0
        self.heading = heading
        if not self._upright(robot):
            self.upright_since = None
        elif self.upright_since is None:
            self.upright_since = float(world.data.time)

    def _upright(self, robot: SimRobot) -> bool:
        world = robot.world
        return (world.tilt_deg < UPRIGHT_TILT_DEG
                and float(world.data.xpos[self.pelvis][2]) > UPRIGHT_HEIGHT_M)

    def sample_firmware(self, reflex_triggers: int, joint_targets: np.ndarray,
                        motion_targets: np.ndarray, now_s: float) -> None:
        """The firmware's reflex trigger count and its servo and motion-module joint targets
        (all joints, in ``JOINT_NAMES`` order) at firmware time ``now_s``."""
        if self.reflex_triggers0 is None:
            self.reflex_triggers0 = reflex_triggers
        if reflex_triggers - self.reflex_triggers0 > self.reflex_triggers:
            self.trigger_times.append(now_s)
            if self.episodes[-1]["reflex_s"] is None:
                self.episodes[-1]["reflex_s"] = round(now_s, 4)
        self.reflex_triggers = reflex_triggers - self.reflex_triggers0
        if self.reflex_time is None and self.reflex_triggers > 0:
            self.reflex_time = now_s
        self.targets.append(joint_targets[ACCEL_JOINTS].astype(float))
        self.module_targets.append(motion_targets[ACCEL_JOINTS].astype(float))

    def values(self, robot: SimRobot, *, overruns: int, status_replies: int, cycles: int,
               duration_s: float, wall_s: float) -> dict[str, Any]:
        """Every metric of the run, once it is over (``spec.METRICS`` names them)."""
        truth = robot.ground_truth()
        heading = (robot.world.heading_deg - self.start_heading + 180.0) % 360.0 - 180.0
        moved = np.array(truth.torso_position[:2]) - self.start_xy
        falls = [e for e in self.episodes if e["fall_s"] is not None]
        impacts = [e for e in falls if e["impact_s"] is not None]
        return {
            "fell": self.fall_time is not None or truth.fallen,
            "fall_time_s": _rounded(self.fall_time),
            "max_tilt_deg": round(self.max_tilt, 3),
            "distance_m": round(float(np.linalg.norm(moved)), 4),
            "displacement_m": [round(float(v), 4) for v in moved],
            "min_height_m": round(self.min_height, 4),
            "heading_change_deg": round(heading, 3),
            "turned_deg": round(self.turned, 3),
            "gyro_rms": round(math.sqrt(self.gyro_sq_sum / max(1, self.samples)), 3),
            "head_reflex_time_s": _rounded(self.reflex_time),
            "reflex_triggers": self.reflex_triggers,
            "impact_time_s": _rounded(self.impact_time),
            "upright_s": (0.0 if self.upright_since is None
                          else round(float(robot.world.data.time) - self.upright_since, 3)),
            "max_joint_accel": round(max_accel(self.targets), 1),
            "max_motion_accel": round(max_accel(self.module_targets), 1),
            "falls": falls,
            "reflex_before_impact": reflex_before_impact(impacts),
            "min_reflex_lead_s": min_reflex_lead(impacts),
            "overruns": overruns,
            "status_queries_per_cycle": round(status_replies / max(1, cycles), 2),
            "realtime_factor": round(duration_s / wall_s, 2) if wall_s > 0 else None,
        }


def max_accel(targets: list[np.ndarray]) -> float:
    """The largest second difference of per-cycle joint targets, in rad/s^2 (0 if too few)."""
    if len(targets) < 3:
        return 0.0
    t = np.array(targets)
    accel = np.abs(t[2:] - 2.0 * t[1:-1] + t[:-2]) / (CYCLE_US / 1e6) ** 2
    return float(accel.max())


def reflex_before_impact(impacts: list[Episode]) -> bool | None:
    if not impacts:
        return None
    return all(e["reflex_s"] is not None and e["reflex_s"] <= e["impact_s"]  # type: ignore[operator]
               for e in impacts)


def min_reflex_lead(impacts: list[Episode]) -> float | None:
    if not impacts or any(e["reflex_s"] is None for e in impacts):
        return None
    return round(min(e["impact_s"] - e["reflex_s"] for e in impacts), 4)  # type: ignore[operator]


def _rounded(t: float | None) -> float | None:
    return None if t is None else round(t, 4)


def check(name: str, want: Any, got: Any) -> dict[str, Any]:
    """Whether metric ``name``'s value ``got`` meets ``want`` (a value, or min/max bounds)."""
    if isinstance(want, dict):
        ok = got is not None and all(
            (key == "max" and got <= bound) or (key == "min" and got >= bound)
            for key, bound in want.items())
    else:
        ok = got == want
    return {"metric": name, "expected": want, "value": got, "ok": bool(ok)}
