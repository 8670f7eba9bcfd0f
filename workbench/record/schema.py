"""What a workbench recording holds: topics, JSON schemas and message bodies, both ways.

A recording is an MCAP file whose every channel has ``json`` message encoding and a
``jsonschema`` schema, the one self-describing combination that Foxglove and PlotJuggler open
without plugins. Each recorded variable is one channel (``/`` + its C path with ``.``, ``->``
and ``[i]`` turned into topic levels) whose messages are ``{"value": number}``; a value that
is not finite is ``null`` with ``"nonfinite": "nan" | "inf" | "-inf"``, as JSON has no NaN.
The C path, C type, unit and scale travel in the schema (``x-workbench``) and in the
channel's metadata. The firmware's log is ``/workbench/log`` in Foxglove's ``foxglove.Log``
layout (so its Log panel shows it) plus the firmware's own level and cycle; events (segments,
lost samples, lost links, stalls) are ``/workbench/events``; commands sent to the target are
``/workbench/commands``. Every message is stamped with target time (cycle counter x cycle
period) as both ``log_time`` and ``publish_time``, since PlotJuggler plots by ``publish_time``
unless told otherwise and Foxglove by ``log_time``: both draw the target's time base. The
host's wall clock when a block arrived is ``/workbench/host_time`` (one message per block,
at the block's last sample); a log line, event or command carries it as ``host_unix_s``.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

FORMAT = "workbench-recording/1"  # in the file's metadata: what wrote it, in which layout
PROFILE = ""  # no ROS profile: plain JSON
MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"
LOG_TOPIC = "/workbench/log"
EVENT_TOPIC = "/workbench/events"
COMMAND_TOPIC = "/workbench/commands"
HOST_TIME_TOPIC = "/workbench/host_time"
RECORDING_METADATA = "workbench.recording"
PARAMETER_METADATA = "workbench.parameters"

# foxglove.Log levels (1 debug .. 5 fatal) from the firmware's (0 debug .. 3 error).
FOXGLOVE_LEVEL = {0: 1, 1: 2, 2: 3, 3: 4}
LEVEL_NAMES = {0: "DEBUG", 1: "INFO", 2: "WARNING", 3: "ERROR", 4: "OFF"}


@dataclass(frozen=True)
class Variable:
    """One recorded variable: its C path and type, the divider it was acquired at, and how
    its raw value reads in physical units (``unit``, ``scale``: shown = raw x scale)."""

    path: str
    c_type: str
    divider: int = 1
    unit: str = ""
    scale: float = 1.0


def topic_of(path: str) -> str:
    """The topic of a C path: ``robot_joints[3].angle`` -> ``/robot_joints/3/angle``."""
    text = re.sub(r"\[(\d+)\]", r"/\1", path).replace("->", "/").replace(".", "/")
    text = re.sub(r"[^A-Za-z0-9_/]", "_", text)
    return "/" + text.strip("/")


def unique_topics(paths: Iterable[str], used: Iterable[str] = ()) -> dict[str, str]:
    """Topics for paths, a suffix added where one would collide with another, with ``used``
    or with a reserved topic."""
    taken = {LOG_TOPIC, EVENT_TOPIC, COMMAND_TOPIC, HOST_TIME_TOPIC, *used}
    out: dict[str, str] = {}
    for path in paths:
        topic, n = topic_of(path), 1
        while topic in taken:
            n += 1
            topic = f"{topic_of(path)}_{n}"
        taken.add(topic)
        out[path] = topic
    return out


def variable_schema(var: Variable) -> bytes:
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": var.path,
        "description": f"{var.path} ({var.c_type}) sampled on the target",
        "type": "object",
        "properties": {
            # One plain type per field: Foxglove's JSON Schema reader takes no type lists.
            "value": {"type": "number",
                      "description": f"raw value of {var.c_type} {var.path} (null when not "
                                     "finite, see nonfinite)"
                                     + (f"; x {var.scale:g} gives {var.unit}" if var.unit else "")},
            "nonfinite": {"type": "string", "enum": ["nan", "inf", "-inf"],
                          "description": "set when value is null: the float was not finite"},
        },
        "required": ["value"],
        "x-workbench": variable_metadata(var),
    }
    return json.dumps(schema).encode()


def variable_metadata(var: Variable) -> dict[str, str]:
    return {"c_path": var.path, "c_type": var.c_type, "unit": var.unit,
            "scale": repr(float(var.scale)), "divider": str(var.divider)}


def variable_from_metadata(meta: dict[str, str]) -> Variable:
    return Variable(meta["c_path"], meta.get("c_type", ""), int(meta.get("divider", "1")),
                    meta.get("unit", ""), float(meta.get("scale", "1.0")))


LOG_SCHEMA = json.dumps({
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "foxglove.Log",
    "description": "A log line of the firmware (foxglove.Log, plus the firmware's own level)",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"},
                                                       "nsec": {"type": "integer"}}},
        "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error"},
        "message": {"type": "string"},
        "name": {"type": "string"},
        "file": {"type": "string"},
        "line": {"type": "integer"},
        "firmware_level": {"type": "string"},
        "cycle": {"type": "integer"},
        "host_unix_s": {"type": "number", "description": "when the host received it"},
    },
}).encode()

EVENT_SCHEMA = json.dumps({
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "workbench.Event",
    "description": "Something that happened to the recording: a segment (connection) began, "
                   "samples were lost (sequence gap), the link was lost, samples stalled",
    "type": "object",
    "properties": {
        "kind": {"type": "string"}, "segment": {"type": "integer"}, "text": {"type": "string"},
        "mode": {"type": "string"}, "url": {"type": "string"},
        "count": {"type": "integer", "description": "samples lost or not written"},
        "divider": {"type": "integer"},
        "after_s": {"type": "number", "description": "last sample before a gap (target s)"},
        "before_s": {"type": "number", "description": "first sample after a gap (target s)"},
        "lost": {"type": "integer", "description": "a segment's samples lost (sequence gaps)"},
        "lost_in_gaps": {"type": "integer"}, "poll_errors": {"type": "integer"},
        "achieved_hz": {"type": "number"}, "expected_hz": {"type": "number"},
        "host_unix_s": {"type": "number", "description": "the host's clock at the event"},
    },
    "required": ["kind"],
}).encode()

COMMAND_SCHEMA = json.dumps({
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "workbench.Command",
    "description": "A command sent to the target: a write, a parameter set, a motion command",
    "type": "object",
    "properties": {"command": {"type": "string"},
                   "args": {"type": "string", "description": "the arguments, as JSON text"},
                   "result": {"type": "string", "description": "what came back, as JSON text"},
                   "error": {"type": "string", "description": "why it failed, if it did"},
                   "host_unix_s": {"type": "number", "description": "when it was sent"}},
    "required": ["command"],
}).encode()


HOST_TIME_SCHEMA = json.dumps({
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "workbench.HostTime",
    "description": "The host's wall clock when a block of samples arrived; log_time is the "
                   "target time of the block's last sample",
    "type": "object",
    "properties": {"host_unix_s": {"type": "number"}},
    "required": ["host_unix_s"],
}).encode()


def time_ns(seconds: float) -> int:
    """Seconds (target or wall) as the file's nanoseconds, never negative."""
    return max(0, round(seconds * 1e9))


def times_ns(seconds: np.ndarray) -> list[int]:
    return np.maximum(np.round(np.asarray(seconds) * 1e9), 0).astype(np.int64).tolist()


def sample_bodies(values: np.ndarray) -> list[bytes]:
    """One JSON body per value; repr of a float64 reads back as the same float."""
    out = []
    for x in np.asarray(values, dtype=np.float64).tolist():
        if x != x:
            out.append(b'{"value":null,"nonfinite":"nan"}')
        elif x in (float("inf"), float("-inf")):
            out.append(b'{"value":null,"nonfinite":"%s"}' % (b"inf" if x > 0 else b"-inf"))
        else:
            out.append(b'{"value":%s}' % repr(x).encode())
    return out


_NONFINITE = {"nan": float("nan"), "inf": float("inf"), "-inf": float("-inf")}


def sample_value(body: dict[str, Any]) -> float:
    value = body.get("value")
    if value is None:
        return _NONFINITE.get(str(body.get("nonfinite", "nan")), float("nan"))
    return float(value)


def log_body(level: int, cycle: int | None, text: str, target_s: float, host_ns: int
             ) -> bytes:
    ns = time_ns(target_s)
    body: dict[str, Any] = {
        "timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
        "level": FOXGLOVE_LEVEL.get(int(level), 0), "message": text, "name": "firmware",
        "file": "", "line": 0, "firmware_level": LEVEL_NAMES.get(int(level), str(level)),
        "host_unix_s": host_ns / 1e9,
    }
    if cycle is not None:
        body["cycle"] = int(cycle)
    return json.dumps(body).encode()


def command_body(command: str, args: dict[str, Any] | None, result: Any, error: str,
                 host_ns: int) -> bytes:
    """A command's body: its arguments and result as JSON text, so that one flat schema
    describes every command."""
    return json_body({"command": command, "args": json.dumps(args or {}, default=str),
                      "result": json.dumps(result, default=str), "error": error,
                      "host_unix_s": host_ns / 1e9})


def json_body(fields: dict[str, Any]) -> bytes:
    """An event's or a command's body; what JSON cannot hold becomes its text (a float that
    is not finite, its repr)."""
    return json.dumps({k: _finite(v) for k, v in fields.items()}, default=str,
                      allow_nan=False).encode()


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value
