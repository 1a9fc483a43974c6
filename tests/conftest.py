"""Shared test fixtures: the Mitsuba variant, real DEM location, the tiny studies."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The real planetary DEMs (never copied into the repo), see its docs/data.md.
REAL_DATA = ROOT.parent / "shared" / "data" / "real"


@pytest.fixture(scope="session")
def real_data() -> Path:
    """Folder of the shared real DEMs; skips the test with the reason when absent."""
    if not REAL_DATA.is_dir():
        pytest.skip(f"real DEM folder {REAL_DATA} not found (see docs/data.md)")
    return REAL_DATA


@pytest.fixture(scope="session")
def variant() -> str:
    """The Mitsuba variant for this test session (set once, 2 threads)."""
    from landsight.renderers.backend import set_variant

    return set_variant(threads=2)


#: The tiny study's TOML between its name and its sweep: a 64 x 64 cell terrain, a 48 px
#: camera, 24 lidar and 4 radar beams, 60 m up (a few seconds a sample).
TINY_STUDY_BODY = """seed = 7
[terrain]
kind = "default"
size_cells = 64
cell_size_m = 0.5
[spacecraft]
altitude_m = 60.0
[sensors.camera]
resolution_px = 48
spp = 2
fov_deg = 40.0
[sensors.lidar]
beams = 24
subrays = 4
[sensors.radar]
beams = 4
subrays = 64
"""

#: The tiny study's default sweep: two sun elevations, so two samples.
TINY_SUN_SWEEP = '"sun.elevation_deg" = [15.0, 45.0]'

#: A four-step descent over a 96 x 96 cell terrain (130 m down to 55 m, 1 m/s drift).
TINY_DESCENT = {
    "name": "descent", "seed": 3,
    "terrain": {"kind": "default", "size_cells": 96, "cell_size_m": 0.5},
    "sensors": {"camera": {"resolution_px": 48, "spp": 1, "fov_deg": 50.0},
                "lidar": {"beams": 24, "subrays": 4, "fov_deg": 30.0},
                "radar": {"beams": 4, "subrays": 64}},
    "site": {"target_x_m": 5.0, "target_y_m": -5.0},
    "descent": {"start_altitude_m": 130.0, "end_altitude_m": 55.0, "descent_rate_m_s": 25.0,
                "time_step_s": 1.0, "drift_x_m_s": 1.0, "max_lateral_speed_m_s": 0.0},
}


@pytest.fixture(scope="session")
def tiny_study() -> Callable[..., str]:
    """Factory of the tiny study's TOML text, ``tiny_study(name="tiny", sweep=...)``.

    ``sweep`` is the body of its ``[sweep]`` table (TOML lines), by default the two sun
    elevations of :data:`TINY_SUN_SWEEP`.
    """
    def make(name: str = "tiny", sweep: str = TINY_SUN_SWEEP) -> str:
        return f'name = "{name}"\n{TINY_STUDY_BODY}[sweep]\n{sweep}\n'

    return make


@pytest.fixture(scope="session")
def tiny_descent() -> Callable[[], dict]:
    """Factory of the tiny descent study's document (a fresh deep copy each call)."""
    return lambda: copy.deepcopy(TINY_DESCENT)


def _write_map_inputs(root: Path) -> dict[str, Path]:
    import numpy as np

    from landsight.hazard.maps import HazardMap
    from landsight.scenes.dem import save_geotiff
    from landsight.scenes.grid import GeoGrid
    from landsight.studies.products.mapfiles import write_hazard_map

    grid = GeoGrid(0.0, 8.0, 0.5, 16, 16)
    dem = save_geotiff(root / "dem.tif", np.zeros((16, 16), np.float32), grid)
    (root / "maps").mkdir()
    hazard = write_hazard_map(root / "maps" / "lidar.hazard.exr",
                              HazardMap(np.full((16, 16), 255.0), np.zeros((16, 16), bool),
                                        grid, "lidar", metadata={"altitude_m": 100.0}))
    return {"dem": Path(dem), "hazard": Path(hazard), "maps": root / "maps", "root": root}


@pytest.fixture(scope="session")
def map_inputs() -> Callable[[Path], dict[str, Path]]:
    """Writes into a folder a 16 x 16 DEM GeoTIFF and a lidar hazard map of it (in
    ``maps/``, with its altitude, so that fuse takes it): ``{"dem", "hazard", "maps",
    "root"}``, for command-line tests that need real files."""
    return _write_map_inputs
