"""Scenarios of the simulated robot: scripted headless runs, judged by their metrics.

``spec`` says what a scenario is and reads TOML files, ``catalogue`` holds the built-ins and
finds one by name or path, ``runner`` plays one on a fresh simulated robot
(``firmware_bridge.sim``), ``metrics`` gathers ground truth and firmware state per cycle and
checks the expectations, and ``probe`` reads and writes firmware globals by access path through
``workbench.introspect``; ``parts`` runs a scenario made of like parts (the fall matrix's
falls) each on a fresh robot, on any ``concurrent.futures`` Executor. The format and the
metrics are described in ``docs/scenarios.md``; the names most callers need are re-exported
here.
"""

from .catalogue import BUILTIN, FALL_MATRIX_FORCES_N, load
from .parts import run_parts
from .runner import ScenarioResult, run
from .spec import ACTION_KINDS, METRICS, Action, Scenario, ScenarioError, parse

__all__ = [
    "ACTION_KINDS",
    "BUILTIN",
    "FALL_MATRIX_FORCES_N",
    "METRICS",
    "Action",
    "Scenario",
    "ScenarioError",
    "ScenarioResult",
    "load",
    "parse",
    "run",
    "run_parts",
]
