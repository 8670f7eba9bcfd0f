"""Fixtures of the introspection tests: fixture builds per toolchain and a private cache."""

from __future__ import annotations

from pathlib import Path

import pytest
from fixture_builds import BUILD_NAMES, Build, get_build


@pytest.fixture(scope="session")
def build_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("introspect-fixtures")


@pytest.fixture(params=BUILD_NAMES)
def build(request: pytest.FixtureRequest, build_dir: Path) -> Build:
    return get_build(request.param, build_dir)


@pytest.fixture(autouse=True)
def private_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Every test gets its own cache directory, so tests never see each other's cache."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache"
