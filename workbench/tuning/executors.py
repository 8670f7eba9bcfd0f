"""Where the auto-tuner's evaluations run: in-process, a local process pool or a Dask cluster.

Every evaluation goes through a ``concurrent.futures.Executor`` and calls
``evaluate_task``, a module-level function whose arguments and result are plain data
(gains, push specs, seed, a path), so it runs unchanged in this process (``InlineExecutor``),
in a process of a local pool (``ProcessPoolExecutor``, spawned: a fresh interpreter, nothing
inherited from the caller's state) or on a Dask worker (``distributed.Client`` is an
Executor too). Each call builds its own simulated robot on the process's one simulated
firmware library (``simrun.run`` claims it, starts the firmware from its defaults and seeds
the body with ``seed``) and releases it afterwards, so the same gains and seed cost the same
wherever they run. A process runs one evaluation at a time: the library is claimed by one
holder only, so a pool or Dask worker must have one thread (``LocalCluster(...,
threads_per_worker=1)``). Dask is an optional extra (``pip install .[cluster]``).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from . import cost as costs
from .disturbances import AnyDisturbance
from .run_records import RunSaver

CONNECT_TIMEOUT_S = 15


class InlineExecutor(Executor):
    """Runs each submitted call at once, in this process (the in-process reference)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # handed to whoever reads the future, as a pool would
            future.set_exception(exc)
        return future


def evaluate_task(gains: Mapping[str, float], disturbances: Sequence[AnyDisturbance], seed: int,
                  library_path: str | None, record_dir: str | None = None,
                  prefix: str = "eval") -> costs.Evaluation:
    """One cost evaluation, wherever it runs (a picklable, module-level entry point); with
    ``record_dir`` each of its runs is saved there as a recording named after ``prefix``."""
    path = Path(library_path) if library_path is not None else None
    saver = RunSaver(record_dir, prefix) if record_dir is not None else None
    return costs.evaluate(dict(gains), tuple(disturbances), seed=seed, library_path=path,
                          on_run=saver)


def default_workers() -> int:
    return os.cpu_count() or 1


class ClusterUnavailable(RuntimeError):
    """``--scheduler`` was given but the optional ``distributed`` package is missing."""


@contextmanager
def open_executor(workers: int | None = None, scheduler: str | None = None
                  ) -> Iterator[Executor]:
    """An Executor for ``tune``: a Dask client on ``scheduler``, else a process pool.

    ``workers`` 1 or less runs in this process; ``None`` means one process per core.
    """
    if scheduler:
        try:
            from distributed import Client
        except ImportError as exc:
            raise ClusterUnavailable(
                "--scheduler needs the optional 'distributed' package: "
                "pip install 'firmware-workbench[cluster]'") from exc
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        try:
            yield client
        finally:
            client.close()
        return
    count = default_workers() if workers is None else workers
    if count <= 1:
        yield InlineExecutor()
        return
    # spawn, not fork: the caller may hold threads (a GUI, a reader) and a claimed library.
    pool = ProcessPoolExecutor(max_workers=count,
                               mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
