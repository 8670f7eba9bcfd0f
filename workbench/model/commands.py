"""The command bar's buttons as data: what each does and which firmware capability it needs.

A button is a ``CommandSpec``: a group, a label, a tooltip, the HELLO capability bit the
firmware must announce, and the action run on the link worker with the live ``Target``. The
bar shows the specs whose capability the connected firmware has, so adding a motion command
later is one entry here, not a new widget.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from firmware_bridge.protocol import Capability
from firmware_bridge.target import Target


@dataclass(frozen=True)
class CommandSpec:
    group: str
    label: str
    tooltip: str
    capability: Capability
    action: Callable[[Target], Any]
    done: str  # the status message after it worked


def _status_now(target: Target) -> str:
    record = target.status()
    return (f"cycle {record.cycle_counter}, last cycle {record.last_cycle_ns / 1000:.1f} µs, "
            f"{record.overruns} overruns, up {record.uptime_ms / 1000:.1f} s")


COMMANDS: tuple[CommandSpec, ...] = (
    CommandSpec("Parameters", "Save to storage", "write every persistent parameter to the "
                "target's storage", Capability.PARAMETERS, Target.param_save,
                "parameters saved to the target's storage"),
    CommandSpec("Parameters", "Load from storage", "restore the parameters saved in the target's "
                "storage", Capability.PARAMETERS, Target.param_load,
                "parameters loaded from the target's storage"),
    CommandSpec("Parameters", "Defaults", "reset every parameter to its default",
                Capability.PARAMETERS, Target.param_defaults, "parameters reset to defaults"),
    CommandSpec("Firmware", "Status now", "ask the firmware for its status record at once",
                Capability.STATUS, _status_now, "status"),
)


def available(capabilities: Capability | int) -> list[CommandSpec]:
    """The commands a firmware announcing ``capabilities`` supports, in bar order."""
    return [spec for spec in COMMANDS if Capability(capabilities) & spec.capability]
