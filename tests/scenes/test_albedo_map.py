"""Albedo rasters read onto a terrain's grid (issue 17, point 10): resampling against
closed forms (a linear ramp, block averages), coverage, and the one-line refusals."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from affine import Affine

from landsight.core.errors import InputError
from landsight.core.geotiff import write_geotiff, write_geotiff_bands
from landsight.scenes.albedo_map import read_albedo_map
from landsight.scenes.grid import GeoGrid
from landsight.scenes.terrain import Terrain

UTM = "EPSG:32611"


def terrain(rows=20, cols=30, cell=2.0, crs: str | None = None) -> Terrain:
    grid = GeoGrid(1000.0, 5000.0, cell, rows, cols)
    meta = {}
    if crs is not None:
        from rasterio.crs import CRS

        meta["crs_wkt"] = CRS.from_user_input(crs).to_wkt()
    return Terrain(np.zeros((rows, cols), np.float32), grid, metadata=meta)


def write_map(path, values, x0=1000.0, y0=5000.0, pixel=2.0, crs=None, nodata=None):
    write_geotiff(path, np.asarray(values, np.float32), Affine(pixel, 0, x0, 0, -pixel, y0),
                  crs=crs, nodata=nodata)
    return path


def test_map_on_the_terrain_grid_is_read_as_it_is(tmp_path):
    rng = np.random.default_rng(3)
    a = rng.uniform(0.05, 0.6, (20, 30)).astype(np.float32)
    t = terrain(crs=UTM)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # full coverage: no warning
        out = read_albedo_map(write_map(tmp_path / "a.tif", a, crs=UTM), t, 0.25)
    assert out.dtype == np.float32 and out.shape == t.shape
    np.testing.assert_allclose(out, a, atol=1e-6)


def test_coarser_map_is_bilinear_exact_on_a_linear_ramp(tmp_path):
    t = terrain(rows=20, cols=30, cell=1.0)
    # 4 m pixels; ramp a = 0.1 + 0.01 * (x - 1000) at pixel centres
    xc = 1000.0 + (np.arange(8) + 0.5) * 4.0
    ramp = np.tile(0.1 + 0.01 * (xc - 1000.0), (6, 1))
    out = read_albedo_map(write_map(tmp_path / "r.tif", ramp, pixel=4.0), t, 0.25)
    x, _ = t.grid.meshgrid()
    inner = (x > xc[0]) & (x < 1030.0 - 2.0)  # between the outermost pixel centres
    np.testing.assert_allclose(out[inner], 0.1 + 0.01 * (x[inner] - 1000.0), atol=1e-5)


def test_finer_map_is_averaged_over_each_cell(tmp_path):
    rng = np.random.default_rng(5)
    fine = rng.uniform(0.0, 1.0, (40, 60)).astype(np.float32)  # 1 m pixels, 2 m cells
    out = read_albedo_map(write_map(tmp_path / "f.tif", fine, pixel=1.0), terrain(), 0.25)
    blocks = fine.reshape(20, 2, 30, 2).mean(axis=(1, 3))
    np.testing.assert_allclose(out, blocks, atol=1e-6)


def test_uncovered_and_nodata_cells_take_the_scalar_with_a_warning(tmp_path):
    half = np.full((20, 15), 0.4, np.float32)  # covers the western 15 of 30 columns
    half[0, 0] = -1.0  # nodata
    path = write_map(tmp_path / "h.tif", half, nodata=-1.0)
    with pytest.warns(RuntimeWarning, match=r"50\.2% of the terrain's cells.*0\.12"):
        out = read_albedo_map(path, terrain(), 0.12)
    np.testing.assert_allclose(out[1:, :15], 0.4, atol=1e-6)
    assert out[0, 0] == pytest.approx(0.12) and np.all(out[:, 15:] == np.float32(0.12))


def test_refusals_are_one_line_naming_the_field(tmp_path):
    t_utm = terrain(crs=UTM)
    ok = np.full((20, 30), 0.3, np.float32)
    cases = [
        (tmp_path / "missing.tif", t_utm, "not found"),
        (write_map(tmp_path / "big.tif", ok * 4, crs=UTM), t_utm, "[0, 1]"),
        (write_map(tmp_path / "neg.tif", ok - 0.5, crs=UTM), t_utm, "[0, 1]"),
        (write_map(tmp_path / "other.tif", ok, crs="EPSG:32612"), t_utm, "not the DEM's"),
        (write_map(tmp_path / "nocrs.tif", ok), t_utm, "has no CRS"),
        (write_map(tmp_path / "crs.tif", ok, crs=UTM), terrain(), "no CRS (local metres)"),
        (write_map(tmp_path / "away.tif", ok, x0=9000.0, crs=UTM), t_utm, "does not overlap"),
    ]
    rgb = tmp_path / "rgb.tif"
    write_geotiff_bands(rgb, np.stack([ok] * 3), Affine(2, 0, 1000, 0, -2, 5000), crs=UTM)
    cases.append((rgb, t_utm, "3 bands"))
    junk = tmp_path / "junk.tif"
    junk.write_text("not a raster")
    cases.append((junk, t_utm, "cannot read"))
    for path, t, words in cases:
        with pytest.raises(InputError) as exc:
            read_albedo_map(path, t, 0.25, field="--albedo")
        msg = str(exc.value)
        assert exc.value.field == "--albedo" and words in msg and "\n" not in msg, (path, msg)
