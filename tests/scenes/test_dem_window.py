"""Large DEMs by window (issue 17, point 5): footprints, the window the sensors see, the
skirt and the site positions refer to, checked against closed forms and an independent
footprint (:func:`landsight.scenes.footprint.ground_footprint`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rasterio
from affine import Affine

from landsight.core.errors import InputError
from landsight.scenes import dem_window as dw
from landsight.scenes.dem import load_dem
from landsight.scenes.footprint import ground_footprint
from landsight.scenes.pose import Attitude, Pose


def _dem(path, n=1024, cell=1.0, x0=10_000.0, y0=50_000.0, valley=False):
    """A smooth n x n DEM (m), optionally with a deep valley east of the centre."""
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float64)
    z = 100.0 + 5.0 * np.sin(xx / 40.0) * np.cos(yy / 55.0)
    if valley:
        z -= 150.0 * np.exp(-((xx - 0.75 * n) / (0.08 * n)) ** 2)
    with rasterio.open(path, "w", driver="GTiff", width=n, height=n, count=1,
                       dtype="float32", transform=Affine(cell, 0, x0, 0, -cell, y0),
                       tiled=True, blockxsize=256, blockysize=256) as ds:
        ds.write(z.astype(np.float32), 1)
    return path


def test_nadir_footprint_is_the_closed_form_square():
    pose = Pose(3.0, -4.0, 250.0)
    view = dw.View(pose, 40.0, 30.0)
    poly = dw.footprint_polygon(view, 50.0, far_m=1e9)
    hx, hy = 200.0 * math.tan(math.radians(20)), 200.0 * math.tan(math.radians(15))
    assert np.abs(poly[:, 0] - 3.0).max() == pytest.approx(hx, rel=1e-12)
    assert np.abs(poly[:, 1] + 4.0).max() == pytest.approx(hy, rel=1e-12)
    assert dw.polygon_area(poly) == pytest.approx(4 * hx * hy, rel=1e-12)
    corners = ground_footprint(pose, 40.0, 30.0, 50.0)[:4]
    assert poly.min(axis=0) == pytest.approx(corners.min(axis=0))
    assert poly.max(axis=0) == pytest.approx(corners.max(axis=0))


def test_a_view_to_the_horizon_is_cut_at_the_far_distance():
    view = dw.View(Pose(0.0, 0.0, 100.0, Attitude(0.0, 80.0, 0.0)), 40.0, 40.0)
    poly = dw.footprint_polygon(view, 0.0, far_m=500.0)
    dist = np.hypot(poly[:, 0], poly[:, 1])
    assert dist.max() == pytest.approx(500.0)
    # the near edge (80 - 20 = 60 deg from nadir) meets the plane before the cut
    assert dist.min() == pytest.approx(100.0 * math.tan(math.radians(60.0)), rel=1e-9)


def test_off_terrain_fraction_closed_forms():
    view = dw.View(Pose(0.0, 0.0, 100.0), 60.0, 60.0)
    half = 100.0 * math.tan(math.radians(30.0))
    assert dw.off_terrain_fraction(view, 0.0, (-1e3, -1e3, 1e3, 1e3)) == 0.0
    assert dw.off_terrain_fraction(view, 0.0, (0.0, -1e3, 1e3, 1e3)) == pytest.approx(0.5)
    # a quarter of each side inside: 1/16 of the square
    assert dw.off_terrain_fraction(view, 0.0, (half / 2, half / 2, 1e3, 1e3)) == \
        pytest.approx(15 / 16, abs=1e-12)
    assert dw.off_terrain_fraction(view, 0.0, (5e3, 5e3, 6e3, 6e3)) == 1.0


def test_small_dems_are_read_whole_and_large_ones_by_window(tmp_path):
    path = _dem(tmp_path / "d.tif", n=512)
    assert dw.large_dem(path) is None  # 512^2 posts: whole, as before
    assert dw.large_dem(path, read="whole") is None
    big = dw.large_dem(path, read="window", skirt_max_side=128)
    assert big.skirt.grid.cell_size_m == 4.0 and big.skirt.shape == (128, 128)
    whole = load_dem(path)
    assert big.site.bounds == whole.grid.bounds and big.site.center_m == whole.grid.center_m
    assert big.site.reference_elevation_m == float(np.median(big.skirt.elevation_m))
    assert abs(big.site.reference_elevation_m - np.median(whole.elevation_m)) < 0.5
    assert dw.large_dem(path, whole_max_cells=512 * 512 - 1) is not None
    with pytest.raises(InputError) as err:
        dw.large_dem(path, read="sometimes")
    assert err.value.field == "terrain.dem_read"


def test_the_window_of_a_nadir_camera_contains_its_footprint(tmp_path):
    path = _dem(tmp_path / "d.tif")
    big = dw.large_dem(path, read="window", skirt_max_side=256)
    cx, cy = big.site.center_m
    z = big.site.reference_elevation_m
    for x, y, alt, margin in [(cx, cy, 60.0, 0.0), (cx + 200.0, cy - 150.0, 90.0, 4.0)]:
        pose = Pose(x, y, z + alt)
        w = big.window([dw.View(pose, 40.0, 40.0, "camera")], margin_m=margin)
        # the lowest skirt cell under the view sets the plane; the footprint reaches farthest
        assert w.ground_z_m <= z
        pts = ground_footprint(pose, 40.0, 40.0, w.ground_z_m)
        side = 2 * (pose.z_m - w.ground_z_m) * math.tan(math.radians(20.0))
        need = 0.1 * side + margin
        x0, y0, x1, y1 = w.bounds
        assert x0 <= pts[:, 0].min() - need and x1 >= pts[:, 0].max() + need
        assert y0 <= pts[:, 1].min() - need and y1 >= pts[:, 1].max() + need
        # on 256-cell blocks of the raster, not the whole DEM, at full resolution
        assert (x0 - 10_000.0) % 256 == 0 and (50_000.0 - y1) % 256 == 0
        assert w.decimation == 1 and x1 - x0 < 1024 and w.skirt is big.skirt
        t = dw.load_window(path, w)
        assert t.grid.bounds == w.bounds
        assert dw.terrain_site(t) == big.site  # the whole DEM's centre and median
        assert t.metadata["reference_elevation_m"] == z


def test_a_valley_widens_the_window(tmp_path):
    flat = dw.large_dem(_dem(tmp_path / "f.tif"), read="window", skirt_max_side=256)
    deep = dw.large_dem(_dem(tmp_path / "v.tif", valley=True), read="window",
                        skirt_max_side=256)
    views = []
    for big in (flat, deep):
        cx, cy = big.site.center_m
        pose = Pose(cx + 100.0, cy, big.site.reference_elevation_m + 60.0,
                    Attitude(0.0, 0.0, 0.0))
        views.append(big.window([dw.View(pose, 60.0, 60.0)]))
    assert views[1].ground_z_m < views[0].ground_z_m - 50.0
    assert views[1].bounds[2] - views[1].bounds[0] > views[0].bounds[2] - views[0].bounds[0]


def test_a_window_too_large_cuts_the_far_field_then_decimates(tmp_path):
    path = _dem(tmp_path / "d.tif")
    big = dw.large_dem(path, read="window", skirt_max_side=256)
    cx, cy = big.site.center_m
    z = big.site.reference_elevation_m
    horizon = dw.View(Pose(cx, cy, z + 30.0, Attitude(0.0, 75.0, 0.0)), 40.0, 40.0)
    free = big.window([horizon])
    capped = big.window([horizon], max_cells=512 * 512)
    assert capped.far_m < free.far_m and capped.decimation == 1
    r = [(b[2] - b[0]) * (b[3] - b[1]) for b in (free.bounds, capped.bounds)]
    assert r[1] <= 512 * 512 < r[0]
    high = dw.View(Pose(cx, cy, z + 300.0), 60.0, 60.0)  # 512^2 cells of blocks
    with pytest.warns(RuntimeWarning, match="read at 1/2 resolution"):
        coarse = big.window([high], max_cells=256 * 256)
    assert coarse.decimation == 2
    assert dw.load_window(path, coarse).grid.cell_size_m == 2.0


def test_footprints_off_the_dem_are_one_line_naming_the_field(tmp_path):
    big = dw.large_dem(_dem(tmp_path / "d.tif"), read="window", skirt_max_side=256)
    pose = Pose(0.0, 0.0, big.site.reference_elevation_m + 50.0)
    with pytest.raises(InputError) as err:
        big.window([dw.View(pose, 30.0, 30.0, "camera")], field="spacecraft.x_m")
    msg = str(err.value)
    assert err.value.field == "spacecraft.x_m" and "miss the DEM by" in msg
    # the gap: from the footprint near (0, 0) to the DEM's corner (10 km, 49 km)
    metres = float(msg.split("miss the DEM by ")[1].split(" m")[0])
    assert abs(metres - math.hypot(10_000.0, 48_976.0)) < 100.0
