"""Undo and redo of the values written into a target's variables, without Qt.

A write the window makes (an in-place edit in the tree or the watch list, "Set value…") is
recorded as a ``ValueWrite``: the variable's path, the text of the value it held before (read
on the link thread just before the write, so it is the target's value, not a cell's possibly
stale text) and the text of the value read back after it. ``ValueUndo`` keeps the undo and
redo stacks: a new write clears the redo stack; ``undo`` writes the ``before`` text back and
``redo`` the ``after`` text, both through the connection's unrecorded write, and each moves
its step to the other stack at once (as the tuning editor's gain undo does), so quick presses
of Ctrl+Z walk back one step each; a write-back the target refuses puts its step back. The
texts are exact: a float is written as ``repr`` of the double it decoded to, which encodes to
the same bits again.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from workbench.introspect.program import Node
from workbench.introspect.values import Codec, decode_string

UNDO_DEPTH = 200

Done = Callable[[Any, BaseException | None], None]


@dataclass(frozen=True)
class ValueWrite:
    """One recorded write: ``path`` held ``before`` and holds ``after`` (texts the codec
    parses back to exactly those values)."""

    path: str
    before: str
    after: str


class Restorer(Protocol):
    """What the stacks write through: ``Connection.restore_path``."""

    def restore_path(self, path: str, text: str, done: Done | None) -> None: ...


def value_text(codec: Codec, node: Node, value: Any) -> str:
    """The text that writes ``value`` (as decoded from ``node``) back exactly."""
    if isinstance(value, bytes):
        value = decode_string(value)
    if isinstance(value, str):
        return f'"{value}"'  # the write strips one pair of quotes, keeping the text's own
    if Codec.leaf_kind(node.type) == "bool" or isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # shortest text of this double; a float's value round-trips
    return str(int(value))


class ValueUndo:
    """The undo and redo stacks of value writes; ``changed`` is called after each change of
    either stack (the Edit menu updates its actions from it)."""

    def __init__(self, target: Restorer, depth: int = UNDO_DEPTH,
                 changed: Callable[[], None] | None = None) -> None:
        self.target = target
        self.depth = depth
        self.changed = changed
        self._undo: list[ValueWrite] = []
        self._redo: list[ValueWrite] = []

    # ----- the stacks -----
    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def next_undo(self) -> ValueWrite | None:
        return self._undo[-1] if self._undo else None

    def next_redo(self) -> ValueWrite | None:
        return self._redo[-1] if self._redo else None

    def record(self, write: ValueWrite) -> None:
        """A new write from the user: undoable; what was undone before cannot be redone."""
        if write.before == write.after:
            return  # wrote the value it already had: nothing to undo
        self._undo.append(write)
        del self._undo[:-self.depth]
        self._redo.clear()
        self._notify()

    def clear(self) -> None:
        self._undo.clear()
        self._redo.clear()
        self._notify()

    # ----- writing back -----
    def undo(self, done: Done | None = None) -> ValueWrite | None:
        """Write the last step's ``before`` back; ``done`` gets (value read back, error).
        Returns the step, or ``None`` when there is nothing to undo (``done`` not called)."""
        if not self._undo:
            return None
        step = self._undo.pop()
        self._redo.append(step)
        self._notify()
        self._write(step, step.before, self._redo, self._undo, done)
        return step

    def redo(self, done: Done | None = None) -> ValueWrite | None:
        """Write the last undone step's ``after`` again; like ``undo``."""
        if not self._redo:
            return None
        step = self._redo.pop()
        self._undo.append(step)
        self._notify()
        self._write(step, step.after, self._undo, self._redo, done)
        return step

    def _write(self, step: ValueWrite, text: str, moved_to: list[ValueWrite],
               moved_from: list[ValueWrite], done: Done | None) -> None:
        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None and step in moved_to:
                # Not written: the step is still to be done, where it came from.
                moved_to.remove(step)
                moved_from.append(step)
                self._notify()
            if done is not None:
                done(result, error)

        self.target.restore_path(step.path, text, finished)

    def _notify(self) -> None:
        if self.changed is not None:
            self.changed()
