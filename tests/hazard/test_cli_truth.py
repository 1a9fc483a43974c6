"""``landsight truth`` end to end: files, channels, GeoTIFF, summary, bad input."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
import rasterio

from landsight.core.exr import read_exr
from landsight.scenes.dem import save_geotiff
from landsight.scenes.grid import GeoGrid
from landsight.studies.cli import main

CRS = "EPSG:32633"


def _ramp(tmp_path, slope_deg):
    grid = GeoGrid(500000.0, 4100000.0, 0.2, 60, 70)
    x, _ = grid.meshgrid()
    z = 1200.0 + np.tan(np.radians(slope_deg)) * (x - 500000.0)
    return save_geotiff(tmp_path / "ramp.tif", z, grid, crs=CRS), grid


@pytest.mark.parametrize("slope_deg,safe", [(8.0, True), (12.0, False)])
def test_ramp_against_the_reference_lander(tmp_path, capsys, slope_deg, safe):
    dem, grid = _ramp(tmp_path, slope_deg)
    out = tmp_path / "out"
    assert main(["truth", "--dem", str(dem), "--lander", "hda-reference",
                 "--out", str(out)]) == 0
    ch, meta = read_exr(out / "truth.exr")
    assert sorted(ch) == ["protrusion_m", "safe", "tilt_deg", "unknown"]
    known = ch["unknown"] < 0.5
    # a plate of 3.4 m (8.5 cells of radius) reads 8 cells to every side: a margin of 8
    # cells along the edges is UNKNOWN
    assert known.sum() == (60 - 16) * (70 - 16)
    # a float32 DEM at 1200 m holds heights to about 1e-4 m: tilts to a few thousandths
    np.testing.assert_allclose(ch["tilt_deg"][known], slope_deg, atol=0.01)
    assert (ch["safe"][known] == float(safe)).all() and not ch["safe"][~known].any()
    assert meta["grid"] == grid.to_dict() and meta["truth_model"] == "contact"
    assert meta["lander"]["name"] == "hda-reference"
    with rasterio.open(out / "truth.tif") as ds:
        band = ds.read(1)
        assert ds.dtypes[0] == "uint8" and ds.nodata == 127
        assert ds.crs.to_string() == CRS and ds.transform == grid.to_affine()
    assert set(np.unique(band[known])) == {255 if safe else 0}
    assert (band[~known] == 127).all()
    assert oct(os.stat(out / "truth.tif").st_mode & 0o777) == oct(
        os.stat(out / "truth.exr").st_mode & 0o777)
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["safe_fraction"] == (1.0 if safe else 0.0)
    assert summary["headings"] == math.ceil(math.radians(90) * 1.45 / 0.1)


def test_options_override_and_fixed_yaw(tmp_path, capsys):
    dem, _ = _ramp(tmp_path, 12.0)
    out = tmp_path / "o"
    assert main(["truth", "--dem", str(dem), "--lander", "hda-reference", "--tilt-limit", "13",
                 "--yaw", "10", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["safe_fraction"] == 1.0 and summary["headings"] == 1
    assert summary["lander"]["slope_limit_deg"] == 13.0 and summary["lander"]["yaw_deg"] == 10


def test_procedural_terrain_and_plane_fit(tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["truth", "--terrain", "rockfield", "--terrain-size", "64", "--model",
                 "plane-fit", "--out", str(out)]) == 0
    ch, meta = read_exr(out / "truth.exr")
    assert sorted(ch) == ["obstacle_m", "safe", "slope_deg", "unknown"]
    assert meta["truth_model"] == "plane-fit"


@pytest.mark.parametrize("extra,message", [
    (["--dem", "missing.tif"], "--dem: missing.tif does not exist"),
    ([], "--dem: give exactly one"),
    (["--terrain", "moon"], "--terrain: must be one of"),
    (["--terrain", "flat", "--pads", "2"], "--pads: must be in [3, 12]"),
    (["--terrain", "flat", "--clearance", "-1"], "--clearance"),
    (["--terrain", "flat", "--tilt-limit", "90"], "--tilt-limit"),
    (["--terrain", "flat", "--yaws", "0"], "--yaws"),
    (["--terrain", "flat", "--lander", "nope"], "--lander: no preset 'nope'"),
    (["--terrain", "flat", "--pad-diameter", "9"], "--pad-diameter"),
    (["--terrain", "flat", "--terrain-cell-size", "5"], "--terrain-cell-size: 5 m cells are "
                                                        "too coarse"),
])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, extra, message):
    out = tmp_path / "never"
    assert main(["truth", *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not out.exists()


def test_out_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("mine")
    assert main(["truth", "--terrain", "flat", "--terrain-size", "32", "--out", str(f)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err and f.read_text() == "mine"
