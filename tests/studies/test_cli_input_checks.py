"""Inputs checked against each other: an image in another CRS or beside the DEM, maps of
two bodies, a ``--body`` that is not the DEM's."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.hazard.maps import HazardMap
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main
from landsight.studies.config.body_defaults import body_for
from landsight.studies.products.mapfiles import write_hazard_map

MOON_CRS = "+proj=stere +lat_0=-90 +lat_ts=-90 +lon_0=0 +R=1737400 +units=m +no_defs"
UTM_CRS = "EPSG:32633"
GRID = GeoGrid(75_360.0, 39_640.0, 0.5, 40, 48)


def _dem(tmp_path, crs=MOON_CRS):
    x, _ = GRID.meshgrid()
    return save_geotiff(tmp_path / "dem.tif", 0.02 * (x - x.min()), GRID, crs=crs)


def _image(tmp_path, grid, crs, name="image.tif"):
    rng = np.random.default_rng(0)
    return save_geotiff(tmp_path / name, rng.uniform(0.2, 0.8, grid.shape), grid, crs=crs)


def _one_error_line(capsys) -> str:
    err = [t for t in capsys.readouterr().err.splitlines() if "error" in t]
    assert len(err) == 1, err
    return err[0]


def test_hazard_refuses_an_image_in_another_crs(tmp_path, capsys):
    dem = _dem(tmp_path)
    image = _image(tmp_path, GRID, UTM_CRS)  # the DEM's numbers, but on Earth
    assert main(["hazard", "--dem", str(dem), "--image", str(image), "--out",
                 str(tmp_path / "out")]) == 2
    line = _one_error_line(capsys)
    assert "--image" in line and "EPSG:32633" in line and "reproject" in line
    assert not (tmp_path / "out").exists()


def test_hazard_refuses_an_image_that_shares_no_ground_with_the_dem(tmp_path, capsys):
    dem = _dem(tmp_path)
    far = GeoGrid(GRID.origin_x_m + 5_000.0, GRID.origin_y_m, 0.5, 40, 48)
    image = _image(tmp_path, far, MOON_CRS)
    assert main(["hazard", "--dem", str(dem), "--image", str(image), "--out",
                 str(tmp_path / "out")]) == 2
    line = _one_error_line(capsys)
    assert "--image" in line and "shares no ground with the DEM" in line


def test_hazard_takes_an_image_of_the_dem_in_its_crs(tmp_path, capsys):
    dem = _dem(tmp_path)
    image = _image(tmp_path, GRID, MOON_CRS)
    assert main(["hazard", "--dem", str(dem), "--image", str(image), "--out",
                 str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "hazard_camera.exr").is_file()


def test_fuse_refuses_maps_of_two_bodies(tmp_path, capsys):
    from rasterio.crs import CRS

    a, b = tmp_path / "earth", tmp_path / "moon"
    a.mkdir()
    b.mkdir()
    grid = GeoGrid(0.0, 8.0, 1.0, 8, 8)
    for d, sensor, crs in ((a, "lidar", UTM_CRS), (b, "camera", MOON_CRS)):
        write_hazard_map(d / f"{sensor}.hazard.exr", HazardMap(
            np.full((8, 8), 200.0), np.zeros((8, 8), bool), grid, sensor,
            metadata={"crs_wkt": CRS.from_user_input(crs).to_wkt(), "altitude_m": 100.0}))
    assert main(["fuse", str(a), str(b), "--out", str(tmp_path / "out")]) == 2
    line = _one_error_line(capsys)
    assert "DIR" in line and "(earth)" in line and "(moon)" in line
    assert not (tmp_path / "out").exists()


def test_a_body_that_is_not_the_dems_warns(tmp_path):
    dem = str(_dem(tmp_path))
    with pytest.warns(RuntimeWarning, match="--body mars on a DEM whose CRS radius is the "
                                            "moon's"):
        assert body_for("mars", dem, "--body").name == "mars"


def test_the_dems_own_body_given_does_not_warn(tmp_path):
    import warnings

    dem = str(_dem(tmp_path))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert body_for("moon", dem, "--body").name == "moon"
        assert body_for(None, dem, "--body").name == "moon"
