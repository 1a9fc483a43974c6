"""Real DEM loading (GeoTIFF, PDS3, ISIS3, PDS4) and save_geotiff round trips.

The two shared DEMs are checked against the numbers stated in their sources
(summarised in docs/data.md) and the GeoTIFF tags read with Pillow (an independent
TIFF reader).
"""

import numpy as np
import pytest
import rasterio
from affine import Affine
from PIL import Image

from landsight.core.errors import InputError
from landsight.scenes.dem import load_dem, save_geotiff
from landsight.scenes.grid import GeoGrid

MARS_EQC = ("+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0 +R=3396190 +units=m +no_defs")


def _tiff_origin_and_scale(path):
    """Upper-left corner and pixel size from GeoTIFF tags 33922/33550, via Pillow."""
    tags = Image.open(path).tag_v2
    sx, sy, _ = tags[33550]
    i, j, _, x, y, _ = tags[33922]
    return (x - i * sx, y + j * sy), (sx, sy)


def _slope_deg(z, h):
    gy, gx = np.gradient(z.astype(float), h)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


def test_mars_gale(real_data):
    path = real_data / "mars_gale_1m" / "dem.tif"
    t = load_dem(path)
    assert t.shape == (337, 348)  # 348 x 337 pixels (cols x rows)
    assert t.grid.cell_size_m == 1.0
    (x0, y0), (sx, sy) = _tiff_origin_and_scale(path)
    assert (sx, sy) == (1.0, 1.0)
    assert (t.grid.origin_x_m, t.grid.origin_y_m) == (x0, y0)
    xmin, ymin, xmax, ymax = t.grid.bounds
    assert (xmax - xmin, ymax - ymin) == (348.0, 337.0)
    lo, hi = t.elevation_range_m()
    assert lo == pytest.approx(-4472.7, abs=0.05) and hi == pytest.approx(-4437.9, abs=0.05)
    assert not t.nodata_mask.any()  # nodata -32767, none present
    assert t.metadata["nodata"] == -32767.0
    assert "3396190" in t.metadata["crs_wkt"]
    assert t.metadata["source"].endswith("mars_gale_1m/dem.tif")
    # Slope statistics stated in docs/data.md (pin the cell size and elevations together).
    s = _slope_deg(t.elevation_m, t.grid.cell_size_m)
    assert s.mean() == pytest.approx(8.0, abs=1.0)
    assert np.percentile(s, 95) == pytest.approx(18.0, abs=1.5)


def test_moon_shoemaker(real_data):
    path = real_data / "moon_shoemaker_5m" / "dem.tif"
    t = load_dem(path)
    assert t.shape == (256, 256)
    assert t.grid.cell_size_m == 5.0
    (x0, y0), _ = _tiff_origin_and_scale(path)
    assert (t.grid.origin_x_m, t.grid.origin_y_m) == (x0, y0)
    assert (t.grid.width_m, t.grid.height_m) == (1280.0, 1280.0)
    lo, hi = t.elevation_range_m()
    assert lo == pytest.approx(467.7, abs=0.05) and hi == pytest.approx(593.4, abs=0.05)
    assert not t.nodata_mask.any()
    assert "1737400" in t.metadata["crs_wkt"]
    s = _slope_deg(t.elevation_m, t.grid.cell_size_m)
    assert s.mean() == pytest.approx(5.0, abs=1.0)
    assert s.max() == pytest.approx(28.0, abs=1.5)


def test_save_load_round_trip(tmp_path):
    g = GeoGrid(origin_x_m=-123.25, origin_y_m=456.5, cell_size_m=0.75, rows=13, cols=17)
    rng = np.random.default_rng(0)
    z = rng.normal(-4000.0, 30.0, g.shape).astype(np.float32)
    mask = rng.random(g.shape) < 0.2
    out = save_geotiff(tmp_path / "m.tif", z, g, nodata_mask=mask, crs=MARS_EQC)
    t = load_dem(out)
    assert t.grid == g
    np.testing.assert_array_equal(t.nodata_mask, mask)
    np.testing.assert_array_equal(t.elevation_m[~mask], z[~mask])
    np.testing.assert_array_equal(t.labels[mask], -1)
    assert rasterio.crs.CRS.from_user_input(t.metadata["crs_wkt"]) == \
        rasterio.crs.CRS.from_proj4(MARS_EQC)
    # Written as float32 with NaN nodata, read back by rasterio itself.
    with rasterio.open(out) as ds:
        assert ds.dtypes == ("float32",) and np.isnan(ds.nodata)
        assert np.isnan(ds.read(1)[mask]).all()
    # The file's own CRS can be written back from metadata (maps of a real DEM).
    save_geotiff(tmp_path / "again.tif", t.elevation_m, t.grid, t.nodata_mask,
                 crs=t.metadata["crs_wkt"])
    t2 = load_dem(tmp_path / "again.tif")
    np.testing.assert_array_equal(t2.elevation_m, t.elevation_m)
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_save_without_crs_and_nonfinite_values(tmp_path):
    g = GeoGrid.centered(4, 5, 2.0)
    z = np.arange(20, dtype=np.float64).reshape(4, 5)
    z[2, 3] = np.inf
    t = load_dem(save_geotiff(tmp_path / "a.tif", z, g))
    assert t.metadata["crs"] == ""
    assert t.nodata_mask.sum() == 1 and t.nodata_mask[2, 3]


def _write(path, data, transform, nodata=None, driver="GTiff", crs=MARS_EQC):
    with rasterio.open(path, "w", driver=driver, width=data.shape[1], height=data.shape[0],
                       count=1, dtype=data.dtype.name, transform=transform, crs=crs,
                       nodata=nodata) as ds:
        ds.write(data, 1)
    return path


def test_finite_nodata_value_becomes_mask(tmp_path):
    data = np.full((5, 6), 10.0, np.float32)
    data[0, 0] = data[4, 5] = -32767.0
    t = load_dem(_write(tmp_path / "n.tif", data, Affine(1, 0, 0, 0, -1, 5), nodata=-32767.0))
    assert t.nodata_mask.sum() == 2 and t.nodata_mask[0, 0] and t.nodata_mask[4, 5]
    assert t.elevation_range_m() == (10.0, 10.0)


def test_isis3_cube(tmp_path):
    data = (np.arange(12, dtype=np.float32).reshape(3, 4) - 2000.0)
    isis_null = np.float32(-3.4028226550889045e38)  # ISIS "NULL" special pixel
    data[1, 1] = isis_null
    path = _write(tmp_path / "d.cub", data, Affine(2.0, 0, 100.0, 0, -2.0, 50.0),
                  nodata=float(isis_null), driver="ISIS3")
    t = load_dem(path)
    assert t.metadata["driver"] == "ISIS3"
    assert t.grid == GeoGrid(100.0, 50.0, 2.0, 3, 4)
    assert t.nodata_mask.sum() == 1 and t.nodata_mask[1, 1]
    np.testing.assert_array_equal(t.elevation_m[~t.nodata_mask], data[data != isis_null])


def test_pds4_product(tmp_path):
    data = np.linspace(0.0, 1.0, 20, dtype=np.float32).reshape(4, 5)
    path = _write(tmp_path / "d.xml", data, Affine(3.0, 0, -7.5, 0, -3.0, 6.0), driver="PDS4")
    t = load_dem(path)
    assert t.metadata["driver"] == "PDS4"
    assert t.grid == GeoGrid(-7.5, 6.0, 3.0, 4, 5)
    np.testing.assert_array_equal(t.elevation_m, data)


def test_pds3_img_with_scaling_and_missing_constant(tmp_path):
    # A hand-written PDS3 detached label over raw little-endian int16 samples;
    # value = SCALING_FACTOR * DN + OFFSET, MISSING_CONSTANT -> nodata.
    rows, cols = 4, 5
    dn = np.arange(rows * cols, dtype="<i2").reshape(rows, cols) * 10
    dn[2, 1] = -32768
    dn.tofile(tmp_path / "dem.img")
    (tmp_path / "dem.lbl").write_text(f"""PDS_VERSION_ID = PDS3
RECORD_TYPE = FIXED_LENGTH
RECORD_BYTES = {cols * 2}
FILE_RECORDS = {rows}
^IMAGE = "dem.img"
OBJECT = IMAGE
  LINES = {rows}
  LINE_SAMPLES = {cols}
  SAMPLE_TYPE = LSB_INTEGER
  SAMPLE_BITS = 16
  BANDS = 1
  MISSING_CONSTANT = -32768
  SCALING_FACTOR = 0.5
  OFFSET = -1000.0
END_OBJECT = IMAGE
OBJECT = IMAGE_MAP_PROJECTION
  MAP_PROJECTION_TYPE = "EQUIRECTANGULAR"
  A_AXIS_RADIUS = 3396.19 <KM>
  B_AXIS_RADIUS = 3396.19 <KM>
  C_AXIS_RADIUS = 3396.19 <KM>
  CENTER_LATITUDE = 0.0 <DEG>
  CENTER_LONGITUDE = 0.0 <DEG>
  LINE_PROJECTION_OFFSET = 10.5 <PIXEL>
  SAMPLE_PROJECTION_OFFSET = -20.5 <PIXEL>
  MAP_SCALE = 0.002 <KM/PIXEL>
  POSITIVE_LONGITUDE_DIRECTION = EAST
END_OBJECT = IMAGE_MAP_PROJECTION
END
""")
    t = load_dem(tmp_path / "dem.lbl")
    assert t.metadata["driver"] == "PDS"
    assert t.shape == (rows, cols)
    assert t.grid.cell_size_m == 2.0  # MAP_SCALE 0.002 km/pixel
    assert t.nodata_mask.sum() == 1 and t.nodata_mask[2, 1]
    expected = 0.5 * dn.astype(float) - 1000.0
    np.testing.assert_allclose(t.elevation_m[~t.nodata_mask], expected[dn != -32768])
    assert "3396190" in t.metadata["crs_wkt"]


def test_missing_and_unreadable(tmp_path):
    with pytest.raises(InputError) as err:
        load_dem(tmp_path / "nope.tif")
    assert err.value.field == "--dem" and "not found" in err.value.message
    bad = tmp_path / "bad.tif"
    bad.write_text("not a raster")
    with pytest.raises(InputError) as err:
        load_dem(bad)
    assert err.value.field == "--dem" and "cannot read" in err.value.message
    with pytest.raises(InputError) as err:
        load_dem(tmp_path)
    assert err.value.field == "--dem"


def test_too_small_all_nodata_and_bad_band(tmp_path):
    one_row = _write(tmp_path / "r.tif", np.ones((1, 5), np.float32), Affine(1, 0, 10, 0, -1, 20))
    with pytest.raises(InputError) as err:
        load_dem(one_row)
    assert err.value.field == "--dem" and "2 x 2" in err.value.message
    empty = _write(tmp_path / "e.tif", np.full((3, 3), -9999.0, np.float32),
                   Affine(1, 0, 10, 0, -1, 20), nodata=-9999.0)
    with pytest.raises(InputError) as err:
        load_dem(empty)
    assert err.value.field == "--dem" and "nodata" in err.value.message
    ok = _write(tmp_path / "ok.tif", np.ones((3, 3), np.float32), Affine(1, 0, 10, 0, -1, 20))
    with pytest.raises(InputError) as err:
        load_dem(ok, band=2)
    assert err.value.field == "band"


@pytest.mark.filterwarnings("ignore::rasterio.errors.NotGeoreferencedWarning")
@pytest.mark.parametrize("transform", [
    Affine(1.0, 0.0, 0.0, 0.0, -2.0, 0.0),   # non-square cells
    Affine(1.0, 0.2, 0.0, 0.1, -1.0, 0.0),   # rotated
    Affine(1.0, 0.0, 0.0, 0.0, 1.0, 0.0),    # no georeferencing (identity)
])
def test_bad_cells(tmp_path, transform):
    path = _write(tmp_path / "c.tif", np.ones((3, 3), np.float32), transform)
    with pytest.raises(InputError) as err:
        load_dem(path)
    assert err.value.field == "--dem"


def test_save_geotiff_bad_inputs(tmp_path):
    g = GeoGrid.centered(3, 3, 1.0)
    with pytest.raises(InputError):
        save_geotiff(tmp_path / "a.tif", np.zeros((3, 3, 2)), g)
    with pytest.raises(InputError):
        save_geotiff(tmp_path / "a.tif", np.zeros((3, 4)), g)
    with pytest.raises(InputError):
        save_geotiff(tmp_path / "a.tif", np.zeros((3, 3)), g, nodata_mask=np.zeros((2, 2), bool))
    with pytest.raises(InputError) as err:
        save_geotiff(tmp_path / "a.tif", np.zeros((3, 3)), g, crs="not a crs at all")
    assert err.value.field == "crs"
    with pytest.raises(InputError) as err:
        save_geotiff(tmp_path / "no" / "a.tif", np.zeros((3, 3)), g)
    assert err.value.field == "path"
    assert not list(tmp_path.iterdir())


def test_wild_elevations_are_unknown_and_change_no_fit_far_away(tmp_path):
    """A float32 -3.4e38 (GDAL's usual nodata, here without a nodata tag) or 1e20 is
    UNKNOWN with a warning, and the 30 deg ramp's hazard 30 cells away is unchanged."""
    import warnings as _w

    from landsight.hazard.thazard import active_sensor_hazard
    from landsight.scenes.dem import load_dem, save_geotiff
    from landsight.scenes.grid import GeoGrid

    grid = GeoGrid(0.0, 32.0, 0.5, 64, 64)
    x, _ = grid.meshgrid()
    ramp = np.tan(np.radians(30.0)) * x
    clean = save_geotiff(tmp_path / "ramp.tif", ramp, grid)
    t_clean = load_dem(clean)
    ref = active_sensor_hazard(t_clean.elevation_m, t_clean.nodata_mask, grid)
    for bad in (-3.4028235e38, 1e20):
        z = ramp.copy()
        z[2, 2] = bad
        path = save_geotiff(tmp_path / "bad.tif", z, grid)
        with pytest.warns(RuntimeWarning, match="1 cells .* UNKNOWN"):
            t = load_dem(path)
        assert t.nodata_mask[2, 2] and t.nodata_mask.sum() == 1
        with _w.catch_warnings():
            _w.simplefilter("ignore")
            m = active_sensor_hazard(t.elevation_m, t.nodata_mask, grid)
        far = np.zeros(grid.shape, bool)
        far[32:, 32:] = True
        np.testing.assert_allclose(m.value[far], ref.value[far], atol=1e-6)
        np.testing.assert_allclose(m.layers["slope_deg"][far], 30.0, atol=1e-3)


def test_dem_in_degrees_is_refused_with_the_projection_to_use(tmp_path):
    """A geographic CRS would make 1 deg cells 'cells of 1 m': refused, one line."""
    import rasterio
    from affine import Affine

    from landsight.core.errors import InputError
    from landsight.scenes.dem import load_dem

    path = tmp_path / "lonlat.tif"
    with rasterio.open(path, "w", driver="GTiff", width=8, height=8, count=1, dtype="float32",
                       crs="EPSG:4326", transform=Affine(0.01, 0, 137.0, 0, -0.01, -4.5)) as ds:
        ds.write(np.zeros((8, 8), np.float32), 1)
    with pytest.raises(InputError) as err:
        load_dem(path)
    msg = str(err.value)
    assert "--dem" in msg and "in degrees" in msg and "+proj=eqc" in msg and "\n" not in msg
    assert "+lon_0=137.0400" in msg and "+lat_0=-4.5400" in msg


def test_geotiffs_get_the_permissions_of_every_other_product(tmp_path):
    """mkstemp makes 0600 files; a GeoTIFF is written like the EXR and PNG files, readable
    by the other users of a cluster's shared filesystem (0644 under umask 022)."""
    import os

    from landsight.scenes.dem import save_geotiff
    from landsight.scenes.grid import GeoGrid

    old = os.umask(0o022)
    try:
        path = save_geotiff(tmp_path / "e.tif", np.zeros((4, 4)), GeoGrid(0.0, 4.0, 1.0, 4, 4))
    finally:
        os.umask(old)
    assert os.stat(path).st_mode & 0o777 == 0o644


# --- windows of a DEM (issue 17, point 5) ------------------------------------------------
def _tiled_dem(path, z, transform, nodata=None, scale=None, offset=None):
    with rasterio.open(path, "w", driver="GTiff", width=z.shape[1], height=z.shape[0],
                       count=1, dtype="float32", transform=transform, crs=MARS_EQC,
                       nodata=nodata, tiled=True, blockxsize=64, blockysize=64) as ds:
        ds.write(z.astype(np.float32), 1)
        if scale is not None:
            ds.scales, ds.offsets = (scale,), (offset,)
    return path


def _edges(grid, r0, c0, h, w, inset=0.0):
    """World bounds of cells [r0, r0 + h) x [c0, c0 + w), pulled in by ``inset`` cells."""
    c = grid.cell_size_m
    return (grid.origin_x_m + (c0 + inset) * c, grid.origin_y_m - (r0 + h - inset) * c,
            grid.origin_x_m + (c0 + w - inset) * c, grid.origin_y_m - (r0 + inset) * c)


def _assert_slice(window, whole, r0, c0, h, w):
    sl = np.s_[r0:r0 + h, c0:c0 + w]
    np.testing.assert_array_equal(window.nodata_mask, whole.nodata_mask[sl])
    valid = ~window.nodata_mask  # values under nodata are the window's own median fill
    np.testing.assert_array_equal(window.elevation_m[valid], whole.elevation_m[sl][valid])
    np.testing.assert_array_equal(window.labels, whole.labels[sl])
    g = whole.grid
    assert window.grid == GeoGrid(g.origin_x_m + c0 * g.cell_size_m,
                                  g.origin_y_m - r0 * g.cell_size_m, g.cell_size_m, h, w)
    assert window.metadata["window"] == {"row_off": r0, "col_off": c0, "rows": h, "cols": w,
                                         "decimation": 1}
    assert window.metadata["raster_shape"] == list(g.shape)
    assert window.metadata["raster_bounds"] == list(g.bounds)


def test_window_read_is_the_slice_of_the_whole_read(tmp_path):
    rng = np.random.default_rng(5)
    z = rng.normal(300.0, 40.0, (300, 260)).astype(np.float32)
    z[rng.random(z.shape) < 0.05] = -32767.0
    z[10:14, 200:205] = np.nan
    path = _tiled_dem(tmp_path / "w.tif", z, Affine(0.5, 0, 1234.25, 0, -0.5, -876.5),
                      nodata=-32767.0, scale=0.25, offset=-100.0)
    whole = load_dem(path)
    g = whole.grid
    for r0, c0, h, w in [(0, 0, 10, 10), (37, 101, 50, 70), (5, 190, 20, 30), (250, 200, 50, 60)]:
        _assert_slice(load_dem(path, window=_edges(g, r0, c0, h, w)), whole, r0, c0, h, w)
        # bounds inside the cells snap outward to the same whole cells
        _assert_slice(load_dem(path, window=_edges(g, r0, c0, h, w, inset=0.3)), whole,
                      r0, c0, h, w)
    # a margin of two cells adds two cells on every side
    _assert_slice(load_dem(path, window=_edges(g, 37, 101, 50, 70), margin_m=1.0), whole,
                  35, 99, 54, 74)
    # bounds past the raster are clipped to it
    _assert_slice(load_dem(path, window=_edges(g, 280, 240, 100, 100)), whole, 280, 240, 20, 20)


def test_gale_window_is_the_slice_of_the_whole_read(real_data):
    path = real_data / "mars_gale_1m" / "dem.tif"
    whole = load_dem(path)
    g = whole.grid
    for r0, c0, h, w in [(0, 0, 64, 64), (100, 150, 120, 97), (300, 300, 37, 48)]:
        _assert_slice(load_dem(path, window=_edges(g, r0, c0, h, w)), whole, r0, c0, h, w)
    assert whole.metadata.get("window") is None  # a whole read records no window


def test_decimated_read_is_the_mean_of_the_valid_posts(tmp_path):
    rng = np.random.default_rng(2)
    z = rng.normal(-2000.0, 10.0, (64, 96)).astype(np.float32)
    z[0:4, 0:4] = -9999.0  # one coarse cell all nodata
    z[4, 8] = -9999.0  # one post of another
    path = _tiled_dem(tmp_path / "d.tif", z, Affine(2.0, 0, 0, 0, -2.0, 128.0), nodata=-9999.0)
    for overviews in (False, True):
        if overviews:
            from rasterio.enums import Resampling

            # one level: GDAL builds a second level from the first (a mean of means)
            with rasterio.open(path, "r+") as ds:
                ds.build_overviews([4], Resampling.average)
            with rasterio.open(path) as ds:
                assert ds.overviews(1) == [4]
        t = load_dem(path, decimation=4)
        assert t.grid == GeoGrid(0.0, 128.0, 8.0, 16, 24)
        blocks = np.ma.masked_equal(z.astype(np.float64), -9999.0).reshape(16, 4, 24, 4)
        mean = blocks.mean(axis=(1, 3))
        np.testing.assert_array_equal(t.nodata_mask, np.ma.getmaskarray(mean))
        np.testing.assert_allclose(t.elevation_m[~t.nodata_mask], mean.compressed(),
                                   rtol=0, atol=1e-3)
        assert t.metadata["window"]["decimation"] == 4


def test_window_errors_name_what_is_wrong(tmp_path):
    path = _tiled_dem(tmp_path / "e.tif", np.zeros((40, 40)), Affine(1, 0, 0, 0, -1, 40))
    with pytest.raises(InputError) as err:
        load_dem(path, window=(100.0, 100.0, 200.0, 200.0))
    assert err.value.field == "--dem" and "fewer than 2 x 2 cells" in str(err.value)
    assert "x 0..40 m" in str(err.value)
    for bad in [(1, 2, 3), (5.0, 0.0, 1.0, 10.0), (0, 0, float("nan"), 1), "abcd"]:
        with pytest.raises(InputError) as err:
            load_dem(path, window=bad)
        assert err.value.field == "window"
    with pytest.raises(InputError) as err:
        load_dem(path, decimation=0)
    assert err.value.field == "decimation"
    with pytest.raises(InputError) as err:
        load_dem(path, window=(0, 0, 10, 10), margin_m=-1.0)
    assert err.value.field == "margin_m"


def test_dem_info_reads_the_header_only(tmp_path):
    from landsight.scenes.dem import dem_info

    path = _tiled_dem(tmp_path / "i.tif", np.ones((40, 50)), Affine(0.5, 0, 10, 0, -0.5, 20))
    info = dem_info(path)
    assert info.grid == load_dem(path).grid and info.cells == 2000
    assert info.overviews == () and "3396190" in info.crs_wkt
    with pytest.raises(InputError) as err:
        dem_info(tmp_path / "missing.tif")
    assert err.value.field == "--dem"
