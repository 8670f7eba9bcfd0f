"""Helpers of the connection tests: waiting for a call's result and for the connection's
events, without Qt (callbacks run on the link thread; the tests wait on conditions)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from workbench.model.link_worker import LinkInfo, LinkState

WAIT_S = 15.0


def call(method: Callable[..., None], *args: Any, timeout: float = WAIT_S) -> tuple[Any, Any]:
    """Call a ``Connection`` method with ``args`` and a callback; wait for (result, error)."""
    box: dict[str, Any] = {}
    done = threading.Event()

    def finished(result: Any, error: BaseException | None) -> None:
        box.update(result=result, error=error)
        done.set()

    method(*args, finished)
    assert done.wait(timeout), f"{method.__name__}: no result within {timeout} s"
    return box["result"], box["error"]


def result_of(method: Callable[..., None], *args: Any, timeout: float = WAIT_S) -> Any:
    """The result of a call that must succeed."""
    result, error = call(method, *args, timeout=timeout)
    assert error is None, f"{method.__name__}{args}: {error!r}"
    return result


class Recorder:
    """A ``ConnectionListener`` keeping every event, with a wait for a condition on them."""

    def __init__(self) -> None:
        self.states: list[tuple[LinkState, str]] = []
        self.infos: list[LinkInfo] = []
        self.threads: set[str] = set()
        self._cond = threading.Condition()

    def link_state(self, state: LinkState, message: str) -> None:
        with self._cond:
            self.states.append((state, message))
            self.threads.add(threading.current_thread().name)
            self._cond.notify_all()

    def link_connected(self, info: LinkInfo) -> None:
        with self._cond:
            self.infos.append(info)
            self.threads.add(threading.current_thread().name)
            self._cond.notify_all()

    def wait_for(self, condition: Callable[[], bool], timeout: float = WAIT_S) -> None:
        """Until ``condition()`` holds, checked at each event and every 20 ms (it may ask the
        target itself); fails after ``timeout``."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while not condition():
                left = deadline - time.monotonic()
                assert left > 0, f"gave up after {timeout} s; states so far: {self.states}"
                self._cond.wait(min(left, 0.02))

    def wait_state(self, state: LinkState, count: int = 1, timeout: float = WAIT_S) -> None:
        self.wait_for(lambda: sum(s is state for s, _ in self.states) >= count, timeout)

    def kinds(self) -> list[LinkState]:
        with self._cond:
            return [state for state, _ in self.states]
