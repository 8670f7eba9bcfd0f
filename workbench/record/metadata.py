"""The file-level facts of a recording: which firmware, which ELF, which link, which parameters.

``recording_metadata`` gathers them from an introspection ``Session`` on a live target, as the
two MCAP metadata records a recording starts with: ``workbench.recording`` (format, firmware
name and version, build-id, ELF path and SHA-256, map path, link URL, cycle period, byte
order, acquisition mode, start time) and, when the firmware has registered parameters,
``workbench.parameters`` (each parameter's value, unit and type as JSON, read at the start).
MCAP metadata maps strings to strings, so every value here is text.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import socket
from pathlib import Path

import workbench
from firmware_bridge.api import LinkTarget
from firmware_bridge.errors import TargetError
from workbench.acquire.session import Session
from workbench.acquire.timebase import cycle_period_s

from .schema import FORMAT, PARAMETER_METADATA, RECORDING_METADATA


def file_sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def recording_metadata(session: Session, url: str, mode: str, *, parameters: bool = True
                       ) -> dict[str, dict[str, str]]:
    """The metadata records of a recording of ``session``'s target at ``url`` (without
    ``parameters``, no request is sent: the window reads them through its connection)."""
    target: LinkTarget = session.target
    program = session.program
    hello = target.hello
    build_id = bytes(getattr(hello, "build_id", b"") or b"") or program.build_id
    elf = Path(program.path) if str(program.path) not in ("", ".") else None
    info = {
        "format": FORMAT,
        "writer": f"firmware-workbench {workbench.__version__}",
        "firmware_name": getattr(hello, "firmware_name", "") or "",
        "firmware_version": getattr(hello, "firmware_version", "") or "",
        "build_id": build_id.hex(),
        "elf_path": str(elf.resolve()) if elf else "",
        "elf_sha256": file_sha256(elf) if elf and elf.is_file() else "",
        "map_path": str(program.map_path or ""),
        "url": url,
        "cycle_period_s": repr(cycle_period_s(target)),
        "byte_order": session.codec.byte_order,
        "mode": mode,
        "started_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="milliseconds"),
        "host": socket.gethostname(),
    }
    records = {RECORDING_METADATA: info}
    params = parameter_values(target) if parameters else {}
    if params:
        records[PARAMETER_METADATA] = params
    return records


def parameter_values(target: LinkTarget) -> dict[str, str]:
    """Every registered parameter as ``name -> {"value", "unit", "type"}`` (JSON text); none
    for a target without parameters or one that does not answer."""
    if target.params is None:
        return {}
    with contextlib.suppress(TargetError):
        return {p.name: json.dumps({"value": p.value, "unit": p.unit,
                                    "type": p.type.name.lower()})
                for p in target.params.list()}
    return {}
