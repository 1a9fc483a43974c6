"""Shared test fixtures: the Mitsuba variant, real DEM location."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The real planetary DEMs (never copied into the repo), see its docs/data.md.
REAL_DATA = ROOT.parent / "shared" / "data" / "real"


@pytest.fixture(scope="session")
def real_data() -> Path:
    """Folder of the shared real DEMs; skips the test with the reason when absent."""
    if not REAL_DATA.is_dir():
        pytest.skip(f"real DEM folder {REAL_DATA} not found (see shared/data/real/docs/data.md)")
    return REAL_DATA


@pytest.fixture(scope="session")
def variant() -> str:
    """The Mitsuba variant for this test session (set once, 2 threads)."""
    from landsight.renderers.backend import set_variant

    return set_variant(threads=2)
