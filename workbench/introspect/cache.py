"""A persistent cache of the scanned variable list, so a second load of the same ELF is instant.

Entries live under ``$XDG_CACHE_HOME/firmware-workbench/`` (``~/.cache`` by default), one pickle
per ELF, named by a key made of the cache format version and either the file's GNU build-id
together with its size and modification time, or (without a build-id) a hash of its content. A
changed file therefore gets a new key; a cache file that is unreadable or from another format is
ignored and rewritten, never trusted.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

FORMAT_VERSION = 4


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "firmware-workbench"


def cache_key(path: Path, content: bytes, build_id: bytes | None) -> str:
    digest = hashlib.blake2b(digest_size=16)
    digest.update(f"v{FORMAT_VERSION}".encode())
    if build_id:
        stat = path.stat()
        digest.update(build_id)
        digest.update(f"{stat.st_size}:{stat.st_mtime_ns}".encode())
    else:
        digest.update(content)
    return digest.hexdigest()


def load(key: str) -> Any | None:
    """The cached object for ``key``, or None if absent or unusable."""
    target = cache_dir() / f"introspect-{key}.pickle"
    try:
        with open(target, "rb") as handle:
            payload = pickle.load(handle)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ValueError, TypeError):
        return None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT_VERSION:
        return None
    return payload.get("data")


def store(key: str, data: Any) -> None:
    """Write atomically; a cache that cannot be written only costs speed, so errors are ignored."""
    directory = cache_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, temp = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(fd, "wb") as handle:
            pickle.dump({"format": FORMAT_VERSION, "data": data}, handle, protocol=5)
        os.replace(temp, directory / f"introspect-{key}.pickle")
    except OSError:
        pass
