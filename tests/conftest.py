"""Shared test fixtures: where the REBL-Pepper dataset is, and a scratch directory."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def rebl_dir() -> Path:
    """The REBL-Pepper dataset: ``REBL_DATA`` or ``../shared/rebl-pepper-data`` (CI)."""
    path = Path(os.environ.get("REBL_DATA", ROOT.parent / "shared" / "rebl-pepper-data"))
    if not (path / "original_animations" / "data_raw.csv").exists():
        pytest.fail(f"REBL-Pepper dataset not found at {path}; set REBL_DATA (see README)")
    return path


@pytest.fixture(scope="session")
def artifacts_dir() -> Path:
    """Where tests leave files for people to look at (screenshots, reports)."""
    path = ROOT / "artifacts"
    path.mkdir(exist_ok=True)
    return path
