"""A study on a DEM in projected coordinates works as written: positions are metres from
the terrain's centre unless the study says ``coordinates = "world"``."""

from __future__ import annotations

import json

import numpy as np

from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.runner import run_study_inline

#: A UTM-like centre, 4000 km from the world origin (Gale's coordinates are farther).
CENTRE = (612_345.0, 4_012_345.0)

STUDY = """schema_version = 1
name = "projected"
seed = 1
suite = ["camera", "lidar"]
{coordinates}
[terrain]
dem = "dem.tif"
[spacecraft]
altitude_m = 60.0
{position}
[sensors.camera]
resolution_px = 48
spp = 2
fov_deg = 40.0
[sensors.lidar]
beams = 24
subrays = 4
fov_deg = 30.0
"""


def _dem(folder):
    n = 96
    yy, xx = np.mgrid[0:n, 0:n]
    z = (1500.0 + 0.8 * np.sin(xx / 7.0) * np.cos(yy / 9.0)).astype(np.float32)
    save_geotiff(folder / "dem.tif", z, GeoGrid.centered(n, n, 0.5, *CENTRE), crs="EPSG:32633")


def _run(tmp_path, coordinates="", position=""):
    _dem(tmp_path)
    (tmp_path / "study.toml").write_text(STUDY.format(coordinates=coordinates,
                                                      position=position))
    return run_study_inline(load_study(tmp_path / "study.toml"), tmp_path / "out", threads=2)


def _record(tmp_path) -> dict:
    (path,) = (tmp_path / "out" / "samples").glob("*/record.json")
    return json.loads(path.read_text())


def test_default_positions_are_from_the_terrain_centre(tmp_path, variant):
    summary = _run(tmp_path, position="x_m = 3.0")
    assert summary.done == 1, summary.failures
    site = _record(tmp_path)["metrics"]["site"]
    assert site["found"]
    # the site is near the target, the terrain's centre, in world coordinates
    assert np.hypot(site["x_m"] - CENTRE[0], site["y_m"] - CENTRE[1]) < 30.0


def test_world_coordinates_that_miss_the_terrain_say_by_how_much(tmp_path, variant):
    import pytest

    from landsight.core.errors import InputError

    # world 0, 0 is about 4.06e6 m from the terrain: the target is refused when the study
    # loads, by how much, before any sample runs
    with pytest.raises(InputError, match="site.target_x_m: the target is") as err:
        _run(tmp_path, coordinates='coordinates = "world"')
    metres = float(str(err.value).split("the target is ")[1].split(" m")[0])
    assert abs(metres - np.hypot(*CENTRE)) < 1e-3 * np.hypot(*CENTRE)  # 4 digits printed
    assert "world coordinates" in str(err.value)
    # a target on the terrain, the spacecraft at world 0, 0: the camera's footprint misses
    x, y = CENTRE
    summary = _run(tmp_path, coordinates='coordinates = "world"',
                   position=f"[site]\ntarget_x_m = {x}\ntarget_y_m = {y}")
    assert summary.done == 0 and len(summary.failures) == 1
    error = summary.failures[0]["error"]
    assert "camera's footprint misses the terrain by" in error and "coordinates" in error
    metres = float(error.split("misses the terrain by ")[1].split(" m")[0])
    assert abs(metres - np.hypot(*CENTRE)) < 100.0


def test_world_coordinates_on_the_terrain_run(tmp_path, variant):
    x, y = CENTRE
    summary = _run(tmp_path, coordinates='coordinates = "world"',
                   position=f"x_m = {x}\ny_m = {y}\n[site]\ntarget_x_m = {x}\ntarget_y_m = {y}")
    assert summary.done == 1, summary.failures


def test_figures_draw_the_target_where_it_was(tmp_path, variant):
    """The record says what the config's positions are measured from, so the report's
    markers (and the 3-D view) put the target at the terrain's centre, not at world 0."""
    from landsight.studies.report.figures.samples import _site_markers
    from landsight.studies.report.results import target_world_m

    summary = _run(tmp_path, position="x_m = 3.0")
    assert summary.done == 1, summary.failures
    rec = _record(tmp_path)
    assert rec["coordinates_origin"] == {"origin_x_m": CENTRE[0], "origin_y_m": CENTRE[1]}
    assert target_world_m(rec) == CENTRE
    (target,) = [m for m in _site_markers(rec) if m.kind == "target"]
    assert (target.x_m, target.y_m) == CENTRE
    # records of earlier versions had world positions and no origin
    old = {k: v for k, v in rec.items() if k != "coordinates_origin"}
    assert target_world_m(old) == (0.0, 0.0)


def test_world_coordinates_record_a_zero_origin(tmp_path, variant):
    x, y = CENTRE
    _run(tmp_path, coordinates='coordinates = "world"',
         position=f"x_m = {x}\ny_m = {y}\n[site]\ntarget_x_m = {x}\ntarget_y_m = {y}")
    assert _record(tmp_path)["coordinates_origin"] == {"origin_x_m": 0.0, "origin_y_m": 0.0}
