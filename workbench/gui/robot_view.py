"""The robot view: front and side projections of the simulated body, live, with ground truth.

A ``BodySampler`` (Qt-free, its own thread) copies the body's poses; a GUI timer at
``FRAME_HZ`` takes the newest snapshot and repaints two ``ProjectionCanvas`` widgets with
QPainter (no OpenGL, so it works offscreen too; the still part of each picture is a pixmap
drawn once per size) and the ground-truth label: tilt, roll, pitch,
height, position, foot contacts and the fallen flag. The GUI thread never touches the
simulation's lock. For a target without a simulated body the panel says so and stops.
"""

from __future__ import annotations

import math
from typing import Any

from PySide6.QtCore import QPointF, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QBrush, QColor, QPainter, QPaintEvent, QPen, QPixmap, QPolygonF
from PySide6.QtWidgets import QHBoxLayout, QLabel, QSizePolicy, QVBoxLayout, QWidget

from workbench.model.body_view import (
    BodyGeometry,
    BodySampler,
    BodySnapshot,
    ShapeKind,
    View,
    is_down,
    project,
    view_centre,
)

FRAME_HZ = 50  # above the 30 Hz a moving picture needs, with room for a busy machine
VIEW_HEIGHT_M = 0.55  # metres shown from the floor up
GRID_M = 0.1
NO_BODY_NOTE = ("No simulated body on this target: the robot view shows the body of sim:// "
                "and hil:// only.")


def _colour(rgba: tuple[float, float, float, float]) -> QColor:
    return QColor.fromRgbF(rgba[0], rgba[1], rgba[2], max(0.35, rgba[3]))


class ProjectionCanvas(QWidget):
    """One orthographic view of the body: floor, grid marks, geoms."""

    def __init__(self, view: View, title: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.view = view
        self.title = title
        self.geometry_: BodyGeometry | None = None
        self.snapshot: BodySnapshot | None = None
        self.frames_painted = 0
        self._backdrop_pixmap: QPixmap | None = None
        self._fills: dict[tuple[float, float, float, float], QColor] = {}
        self.setMinimumSize(140, 140)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)

    def show_snapshot(self, geometry: BodyGeometry | None, snapshot: BodySnapshot | None) -> None:
        self.geometry_, self.snapshot = geometry, snapshot
        self.update()

    def _backdrop(self) -> QPixmap:
        """The picture's part that does not move (ground, floor line, title, axis), drawn
        once per size: the canvas repaints 50 times a second."""
        size = self.size() * self.devicePixelRatioF()
        if self._backdrop_pixmap is None or self._backdrop_pixmap.size() != size:
            pixmap = QPixmap(size)
            pixmap.setDevicePixelRatio(self.devicePixelRatioF())
            w, h = self.width(), self.height()
            floor_y = h - 22.0
            painter = QPainter(pixmap)
            painter.setRenderHint(QPainter.RenderHint.Antialiasing)
            painter.fillRect(QRectF(0, 0, w, h), QColor("#f4f6f8"))
            painter.setPen(QPen(QColor("#6b7580"), 2))
            painter.drawLine(QPointF(0, floor_y), QPointF(w, floor_y))
            painter.setPen(QColor("#333"))
            axis = "y (left) →" if self.view is View.FRONT else "x (forward) →"
            painter.drawText(QRectF(6, 2, w - 12, 16), Qt.AlignmentFlag.AlignLeft, self.title)
            painter.drawText(QRectF(6, h - 18, w - 12, 16), Qt.AlignmentFlag.AlignRight, axis)
            painter.end()
            self._backdrop_pixmap = pixmap
        return self._backdrop_pixmap

    def _fill(self, rgba: tuple[float, float, float, float]) -> QColor:
        colour = self._fills.get(rgba)
        if colour is None:
            colour = self._fills[rgba] = _colour(rgba)
        return colour

    def paintEvent(self, event: QPaintEvent) -> None:
        painter = QPainter(self)
        painter.drawPixmap(0, 0, self._backdrop())
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        w, h = self.width(), self.height()
        floor_y = h - 22.0
        scale = (floor_y - 18.0) / VIEW_HEIGHT_M  # pixels per metre
        snapshot, geometry = self.snapshot, self.geometry_
        centre = view_centre(snapshot, self.view) if snapshot is not None else 0.0

        def to_px(x: float, z: float) -> QPointF:
            return QPointF(w / 2 + (x - centre) * scale, floor_y - z * scale)

        # Grid marks fixed to the world, so a walk shows as the floor sliding under the body.
        painter.setPen(QPen(QColor("#c8ced6"), 1))
        first = math.floor((centre - w / 2 / scale) / GRID_M)
        last = math.ceil((centre + w / 2 / scale) / GRID_M)
        for k in range(first, last + 1):
            x = to_px(k * GRID_M, 0.0).x()
            painter.drawLine(QPointF(x, floor_y + 1), QPointF(x, floor_y + 6))  # under the floor
        if snapshot is None or geometry is None:
            painter.setPen(QColor("#333"))
            painter.drawText(self.rect(), Qt.AlignmentFlag.AlignCenter, "waiting for the body…")
            painter.end()
            return
        outline = QColor("#2d3640")
        for shape in project(geometry, snapshot, self.view):
            fill = self._fill(shape.rgba)
            if shape.kind is ShapeKind.STADIUM:
                p0 = to_px(*shape.points[0])
                p1 = to_px(*shape.points[1])
                width = max(2.0, 2 * shape.radius * scale)
                painter.setPen(QPen(outline, width + 2, Qt.PenStyle.SolidLine,
                                    Qt.PenCapStyle.RoundCap))
                painter.drawLine(p0, p1)
                painter.setPen(QPen(fill, width, Qt.PenStyle.SolidLine, Qt.PenCapStyle.RoundCap))
                painter.drawLine(p0, p1)
            elif shape.kind is ShapeKind.POLYGON:
                painter.setPen(QPen(outline, 1))
                painter.setBrush(QBrush(fill))
                painter.drawPolygon(QPolygonF([to_px(*p) for p in shape.points]))
            else:
                painter.setPen(QPen(outline, 1))
                painter.setBrush(QBrush(fill))
                radius = max(2.0, shape.radius * scale)
                painter.drawEllipse(to_px(*shape.points[0]), radius, radius)
        painter.end()
        self.frames_painted += 1


def truth_text(truth: Any) -> str:
    x, y, _ = truth.torso_position
    if is_down(truth):
        state = "<b style='color:#b00020'>FALLEN</b>"
    elif truth.fallen and truth.impact_time_s is not None:
        state = (f"<b style='color:#1b7f2a'>upright</b> (fell at "
                 f"{truth.impact_time_s:.1f} s)")
    else:
        state = "<b style='color:#1b7f2a'>upright</b>"
    feet = "".join(mark for mark, on in (("L", truth.left_foot_contact),
                                         ("R", truth.right_foot_contact)) if on) or "none"
    return (f"{state}<br>t = {truth.time_s:.2f} s<br>tilt {truth.tilt_deg:.1f}°<br>"
            f"roll {truth.roll_deg:+.1f}°<br>pitch {truth.pitch_deg:+.1f}°<br>"
            f"yaw {truth.yaw_deg:+.1f}°<br>height {truth.height_m * 100:.1f} cm<br>"
            f"x {x:+.3f} m<br>y {y:+.3f} m<br>feet on floor: {feet}")


class RobotViewPanel(QWidget):
    message = Signal(str)
    _sampler_failed = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.sampler: BodySampler | None = None
        self.front = ProjectionCanvas(View.FRONT, "front")
        self.side = ProjectionCanvas(View.SIDE, "right side")
        self.truth_label = QLabel()
        self.truth_label.setTextFormat(Qt.TextFormat.RichText)
        self.truth_label.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.truth_label.setMinimumWidth(120)
        self.note = QLabel(NO_BODY_NOTE)
        self.note.setWordWrap(True)
        self.note.setStyleSheet("color: #666; padding: 8px")
        self.note.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.views = QWidget()
        row = QHBoxLayout(self.views)
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.front, 3)
        row.addWidget(self.side, 3)
        row.addWidget(self.truth_label, 1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.note)
        layout.addWidget(self.views)
        self.views.setVisible(False)
        self.last_serial = 0
        self.frames = 0  # repaints with a new snapshot: the picture's frame rate
        self.timer = QTimer(self)
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.setInterval(round(1000 / FRAME_HZ))
        self.timer.timeout.connect(self._tick)
        self._sampler_failed.connect(self._failed)

    @property
    def truth(self) -> Any:
        sampler = self.sampler
        snapshot = sampler.latest if sampler is not None else None
        return snapshot.truth if snapshot is not None else None

    def set_robot(self, robot: Any) -> None:
        """Show ``robot`` (a ``SimRobot``), or the note when ``None``."""
        self._stop_sampler()
        self.last_serial = 0
        if robot is None:
            self.note.setText(NO_BODY_NOTE)
            self.note.setVisible(True)
            self.views.setVisible(False)
            for canvas in (self.front, self.side):
                canvas.show_snapshot(None, None)
            return
        self.sampler = BodySampler(robot, on_error=lambda exc: self._sampler_failed.emit(
            str(exc)))
        self.note.setVisible(False)
        self.views.setVisible(True)
        self.timer.start()

    def _tick(self) -> None:
        sampler = self.sampler
        snapshot = sampler.latest if sampler is not None else None
        if sampler is None or snapshot is None or snapshot.serial == self.last_serial:
            return
        if not self.views.isVisible():
            return  # a hidden dock or tab: nothing to paint, nor the label's rich text to lay out
        self.last_serial = snapshot.serial
        self.frames += 1
        for canvas in (self.front, self.side):
            canvas.show_snapshot(sampler.geometry, snapshot)
        self.truth_label.setText(truth_text(snapshot.truth))

    def _failed(self, reason: str) -> None:
        self.message.emit(f"robot view stopped: {reason}")

    def _stop_sampler(self) -> None:
        self.timer.stop()
        if self.sampler is not None:
            self.sampler.stop()
            self.sampler = None

    def shutdown(self) -> None:
        self._stop_sampler()
