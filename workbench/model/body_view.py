"""Pictures of the simulated body, without Qt: geometry, pose snapshots, 2-D projections.

``BodyGeometry`` takes the static part of the MuJoCo model once (each geom's kind, size and
colour; the floor plane is left out). ``BodySampler`` copies the body's geom poses and ground
truth on its own thread at a fixed rate and keeps only the newest ``BodySnapshot``; a reader
(the window's paint timer) picks it up with one attribute read, so it never waits on the
simulation's lock. ``project`` turns a snapshot into flat shapes for one orthographic view:
``FRONT`` looks at the robot's front (world y to the right, z up), ``SIDE`` at its right side
(world x to the right, z up); a capsule projects to a stadium (a thick segment with round ends),
a box to the convex hull of its corners, a sphere to a disc. Both views are centred on the
torso horizontally so a walking robot stays in the picture; ``x0`` says where that centre is.
"""

from __future__ import annotations

import enum
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from firmware_bridge.simbody.world import FALLEN_TILT_DEG

DEFAULT_RATE_HZ = 60.0


class View(enum.Enum):
    FRONT = "front"
    SIDE = "side"


class ShapeKind(enum.Enum):
    STADIUM = "stadium"  # segment p0-p1 with radius
    POLYGON = "polygon"
    DISC = "disc"


@dataclass(frozen=True)
class Shape:
    kind: ShapeKind
    points: tuple[tuple[float, float], ...]  # metres in the view plane (horizontal, up)
    radius: float
    rgba: tuple[float, float, float, float]
    depth: float  # towards the viewer is larger: draw in increasing depth


@dataclass(frozen=True)
class BodyGeometry:
    kinds: tuple[int, ...]  # mujoco.mjtGeom values
    sizes: np.ndarray  # (n, 3)
    rgba: np.ndarray  # (n, 4)
    names: tuple[str, ...]
    index: tuple[int, ...]  # geom ids in the model

    @classmethod
    def from_model(cls, model: Any) -> BodyGeometry:
        ids = [g for g in range(model.ngeom)
               if int(model.geom_type[g]) != int(mujoco.mjtGeom.mjGEOM_PLANE)]
        return cls(
            kinds=tuple(int(model.geom_type[g]) for g in ids),
            sizes=np.array([model.geom_size[g] for g in ids], dtype=float),
            rgba=np.array([model.geom_rgba[g] for g in ids], dtype=float),
            names=tuple(model.geom(g).name for g in ids),
            index=tuple(ids),
        )


@dataclass(frozen=True)
class BodySnapshot:
    time_s: float
    positions: np.ndarray  # (ngeom, 3) of the whole model
    rotations: np.ndarray  # (ngeom, 9)
    truth: Any  # simbody.GroundTruth
    serial: int  # increases with every snapshot taken


# The view's (horizontal, depth) axes in world coordinates; up is always world z.
_AXES = {
    View.FRONT: (np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])),
    View.SIDE: (np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])),
}
_UP = np.array([0.0, 0.0, 1.0])
_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                    dtype=float)


def _hull(points: list[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    """Convex hull (monotone chain), counter-clockwise."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return tuple(pts)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return tuple(lower[:-1] + upper[:-1])


def view_centre(snapshot: BodySnapshot, view: View) -> float:
    """The horizontal coordinate of the torso in ``view``: where the picture is centred."""
    horizontal, _ = _AXES[view]
    return float(np.asarray(snapshot.truth.torso_position) @ horizontal)


def project(geometry: BodyGeometry, snapshot: BodySnapshot, view: View) -> list[Shape]:
    """The body's geoms as 2-D shapes in ``view``, farthest first."""
    horizontal, depth_axis = _AXES[view]
    shapes: list[Shape] = []
    for slot, geom in enumerate(geometry.index):
        pos = snapshot.positions[geom]
        rot = snapshot.rotations[geom].reshape(3, 3)
        size = geometry.sizes[slot]
        rgba = tuple(float(c) for c in geometry.rgba[slot])
        depth = float(pos @ depth_axis)
        kind = geometry.kinds[slot]

        def flat(point: np.ndarray) -> tuple[float, float]:
            return float(point @ horizontal), float(point @ _UP)

        if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE) or kind == int(
                mujoco.mjtGeom.mjGEOM_CYLINDER):
            half = rot[:, 2] * size[1]
            shapes.append(Shape(ShapeKind.STADIUM, (flat(pos - half), flat(pos + half)),
                                float(size[0]), rgba, depth))  # type: ignore[arg-type]
        elif kind == int(mujoco.mjtGeom.mjGEOM_BOX):
            corners = pos + (_CORNERS * size) @ rot.T
            shapes.append(Shape(ShapeKind.POLYGON, _hull([flat(c) for c in corners]), 0.0,
                                rgba, depth))  # type: ignore[arg-type]
        else:  # sphere, ellipsoid: a disc of the largest radius is close enough to see
            shapes.append(Shape(ShapeKind.DISC, (flat(pos),), float(max(size)), rgba,
                                depth))  # type: ignore[arg-type]
    shapes.sort(key=lambda shape: shape.depth)
    return shapes


class BodySampler:
    """Copies poses and ground truth of a ``SimRobot`` at ``rate_hz`` on its own thread."""

    def __init__(self, robot: Any, rate_hz: float = DEFAULT_RATE_HZ,
                 on_error: Callable[[BaseException], None] | None = None) -> None:
        self.robot = robot
        self.geometry = BodyGeometry.from_model(robot.world.model)
        self.period_s = 1.0 / rate_hz
        self.on_error = on_error
        self.latest: BodySnapshot | None = None
        self._stop = threading.Event()
        self._serial = 0
        self._thread = threading.Thread(target=self._run, name="body-sampler", daemon=True)
        self._thread.start()

    def sample(self) -> BodySnapshot:
        time_s, positions, rotations = self.robot.geom_poses()
        truth = self.robot.ground_truth()
        self._serial += 1
        return BodySnapshot(time_s, positions, rotations, truth, self._serial)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.latest = self.sample()
            except Exception as exc:  # the body was closed under us: stop, say why once
                if self.on_error is not None:
                    self.on_error(exc)
                return
            self._stop.wait(self.period_s)

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)


def is_down(truth: Any) -> bool:
    """Whether the body lies fallen now. ``GroundTruth.fallen`` stays set from the first
    ground contact until a reset (what an experiment's score needs); a body that got up
    again is upright, so the window shows this instead: tilted past ``FALLEN_TILT_DEG``."""
    return bool(truth.tilt_deg > FALLEN_TILT_DEG)

