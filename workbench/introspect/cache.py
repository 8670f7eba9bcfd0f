"""A persistent cache of the scanned variable list, so a second load of the same ELF is instant.

Entries live under ``$XDG_CACHE_HOME/firmware-workbench/`` (``~/.cache`` by default), one JSON
file per ELF and kind of data, named by a key made of the cache format version, the workbench's
version and either the file's GNU build-id together with its size and modification time, or
(without a build-id) a hash of its content. JSON holds data only: nothing read from the cache can
run code. A changed file or another workbench gets a new key; an entry that cannot be read, is
damaged, or does not have the shape the caller expects is a miss (with one warning for the
caller to show), and is rewritten, never trusted.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from workbench import __version__

FORMAT_VERSION = 5
_MAGIC = "firmware-workbench introspection cache"


class CacheShapeError(ValueError):
    """A cache entry parsed as JSON but does not hold what its reader expects."""


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "firmware-workbench"


def cache_key(path: Path, content: bytes, build_id: bytes | None) -> str:
    try:  # hashlib itself loads OpenSSL, a good share of a warm start, for no use here
        from _blake2 import blake2b
    except ImportError:
        from hashlib import blake2b
    digest = blake2b(digest_size=16)
    digest.update(f"v{FORMAT_VERSION}:{__version__}".encode())
    if build_id:
        stat = path.stat()
        digest.update(build_id)
        digest.update(f"{stat.st_size}:{stat.st_mtime_ns}".encode())
    else:
        digest.update(content)
    return digest.hexdigest()


def entry_path(key: str) -> Path:
    return cache_dir() / f"introspect-{key}.json"


def load(key: str, decode: Callable[[Any], Any]) -> tuple[Any | None, str | None]:
    """The entry for ``key`` turned into objects by ``decode``, and a warning if it was unusable.

    An absent entry is a silent miss; one that exists but cannot be read, parsed or decoded
    (``decode`` raises for a wrong shape) is a miss with a one-line warning.
    """
    target = entry_path(key)
    try:
        with open(target, "rb") as handle:
            raw = handle.read()
    except FileNotFoundError:
        return None, None
    except OSError as exc:
        return None, f"introspection cache {target} unreadable ({exc.strerror}); ignored"
    try:
        payload = json.loads(raw)
        if (
            not isinstance(payload, dict)
            or payload.get("magic") != _MAGIC
            or payload.get("format") != FORMAT_VERSION
            or payload.get("workbench") != __version__
            or payload.get("key") != key
        ):
            raise CacheShapeError("not an entry of this cache format")
        return decode(payload["data"]), None
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, RecursionError) as exc:
        # ValueError covers JSON syntax errors, UnicodeDecodeError and CacheShapeError.
        reason = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        return None, f"introspection cache {target} is damaged ({reason}); ignored and rebuilt"


def store(key: str, data: Any) -> None:
    """Write atomically; a cache that cannot be written only costs speed, so errors are ignored."""
    directory = cache_dir()
    payload = {"magic": _MAGIC, "format": FORMAT_VERSION, "workbench": __version__, "key": key,
               "data": data}
    try:
        directory.mkdir(parents=True, exist_ok=True)
        import tempfile  # only a miss writes: a warm start does without it

        fd, temp = tempfile.mkstemp(dir=directory, suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as handle:
                json.dump(payload, handle, separators=(",", ":"))
            os.replace(temp, entry_path(key))
        except BaseException:
            os.unlink(temp)
            raise
    except (OSError, TypeError, ValueError):
        pass


def expect(condition: bool, what: str) -> None:
    """Raise ``CacheShapeError`` unless ``condition``: the decoders' shape checks."""
    if not condition:
        raise CacheShapeError(what)
