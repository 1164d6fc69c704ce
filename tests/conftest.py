"""Shared fixtures: small databases in tmp_path."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


@pytest.fixture
def db(tmp_path: Path) -> str:
    """Path of a fresh, initialised model.db."""
    from robosym.database import init_database

    path = str(tmp_path / "model.db")
    init_database(path)
    return path
