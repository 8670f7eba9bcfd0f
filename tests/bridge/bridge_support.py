"""Helpers the bridge tests import by name (fixtures stay in conftest.py).

A separate module with a unique name, because several ``conftest.py`` files share the module
name ``conftest`` and importing from it picks whichever pytest loaded last.
"""

from __future__ import annotations

import urllib.parse
from pathlib import Path


def sim_url(storage: Path, **options: str) -> str:
    """A ``sim://`` URL with its own parameter file (and any other query options)."""
    query = urllib.parse.urlencode({"storage": str(storage), **options})
    return f"sim://?{query}"
