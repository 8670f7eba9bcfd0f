"""The bridge's enums and records the rest of the workbench shows, through the model.

The GUI names log levels, capabilities, parameter descriptions, STATUS records, link counters
and head paths, but it does not talk to the bridge: it takes these names from here, so the
model stays the one layer between the windows and ``firmware_bridge``.
"""

from __future__ import annotations

from firmware_bridge.engine import LinkStats
from firmware_bridge.humanoid import HeadPath, MotionModule, MotionState
from firmware_bridge.links import DEFAULT_BAUDRATE
from firmware_bridge.params import ParamInfo, ParamType
from firmware_bridge.protocol import Capability, LogLevel, StatusRecord

__all__ = [
    "DEFAULT_BAUDRATE",
    "Capability",
    "HeadPath",
    "LinkStats",
    "LogLevel",
    "MotionModule",
    "MotionState",
    "ParamInfo",
    "ParamType",
    "StatusRecord",
]
