"""The drag-and-drop format for variables: a custom MIME type carrying their C access paths."""

from __future__ import annotations

import json

from PySide6.QtCore import QMimeData
from PySide6.QtGui import QDragMoveEvent, QDropEvent

PATHS_MIME = "application/x-firmware-workbench-paths"


def paths_to_mime(paths: list[str]) -> QMimeData:
    mime = QMimeData()
    mime.setData(PATHS_MIME, json.dumps(paths).encode("utf-8"))
    mime.setText("\n".join(paths))
    return mime


def paths_from_mime(mime: QMimeData) -> list[str]:
    """The paths a drop carries, or ``[]`` when it is not ours or is damaged."""
    if not mime.hasFormat(PATHS_MIME):
        return []
    try:
        paths = json.loads(bytes(mime.data(PATHS_MIME).data()).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return []
    if not isinstance(paths, list):
        return []
    return [p for p in paths if isinstance(p, str) and p]


def accept_paths_drag(event: QDragMoveEvent) -> None:
    """A drag-enter or drag-move handler's whole job: accept a drag of variables."""
    if event.mimeData().hasFormat(PATHS_MIME):
        event.acceptProposedAction()


def take_dropped_paths(event: QDropEvent) -> list[str]:
    """The paths of a drop, accepted when there are any (``[]``: not ours, or damaged)."""
    paths = paths_from_mime(event.mimeData())
    if paths:
        event.acceptProposedAction()
    return paths
