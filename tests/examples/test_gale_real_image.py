"""The Gale crater example script (examples/gale_real_image.py) against independent truths.

Nothing here is copied from the script's output. The georeferencing is checked against
PROJ; the fitted sun and the renders against the render-free first-order theory of
shading: to first order in the slopes a sunlit surface is ``a - b (z_x sin az + z_y cos
az)`` for every reflectance model, so (1) regressing the real image on the DEM gradients
``(z_x, z_y, 1)`` gives the sun azimuth and the best correlation any first-order shading
can reach, ``R_lin``, and (2) turning the sun by 180 deg negates the shading term.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "gale_real_image.py"
MARS_GEOG = "+proj=longlat +R=3396190 +no_defs"
MARS_MERC = "+proj=merc +R=3396190 +lon_0=0 +x_0=0 +y_0=0 +units=m +no_defs"
#: Comparison on 2 x 2 blocks of the 1 m DEM (160 x 160 cells): seconds, and the same
#: sun as at full resolution (at 4 x 4 blocks the fit drifts to a grazing sun).
DOWNSAMPLE = 2
#: A sun high enough that the dunes cast no shadows, where first-order shading holds.
HIGH_SUN_DEG = 45.0


def _script():
    spec = importlib.util.spec_from_file_location("gale_real_image", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          timeout=300)


def test_without_a_dem_it_prints_one_usage_line_and_exits_2():
    r = _run()
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("usage:") and "docs/data.md" in lines[0]
    assert r.stdout == ""


def test_georeferencing_matches_proj(real_data):
    """Tile pixel <-> DEM metres by the script's formulas equals PROJ (rasterio.warp)."""
    import rasterio
    from rasterio.crs import CRS
    from rasterio.warp import transform

    g = _script()
    with rasterio.open(real_data / "mars_gale_1m" / "dem.tif") as ds:
        dem_crs = ds.crs
        b = ds.bounds
    xx, yy = (a.ravel() for a in np.meshgrid(np.linspace(b.left, b.right, 7),
                                             np.linspace(b.bottom, b.top, 7)))
    lon_p, lat_p = transform(dem_crs, CRS.from_proj4(MARS_GEOG), xx, yy)
    lon, lat = g.dem_xy_to_lonlat(xx, yy)
    np.testing.assert_allclose(lon, lon_p, atol=1e-9)
    np.testing.assert_allclose(lat, lat_p, atol=1e-9)
    # web-mercator pixel: PROJ's spherical mercator metres -> pixels of zoom 17
    mx, my = transform(dem_crs, CRS.from_proj4(MARS_MERC), xx, yy)
    n = 2**17 * g.TILE_PX
    half = math.pi * g.MARS_RADIUS_M
    col, row = g.lonlat_to_world_pixel(lon, lat, 17)
    np.testing.assert_allclose(col, (np.array(mx) + half) / (2 * half) * n, atol=1e-4)
    np.testing.assert_allclose(row, (half - np.array(my)) / (2 * half) * n, atol=1e-4)
    # a TMS tile's bounds are whole tiles in those pixels (y from the south)
    w, s, e, nn = g.tile_bounds_lonlat(17, 115550, 63835)
    c0, r0 = g.lonlat_to_world_pixel(w, nn, 17)
    c1, r1 = g.lonlat_to_world_pixel(e, s, 17)
    assert (c0, c1) == pytest.approx((115550 * 256, 115551 * 256))
    assert (r0, r1) == pytest.approx(((2**17 - 1 - 63835) * 256, (2**17 - 63835) * 256))


@pytest.fixture(scope="module")
def gale(real_data):
    g = _script()
    return g, g.load_gale(real_data / "mars_gale_1m" / "dem.tif", downsample=DOWNSAMPLE)


@pytest.fixture(scope="module")
def first_order(gale):
    """``(azimuth_deg, R_lin)`` of the regression of the real image on the DEM gradients."""
    g, setup = gale
    grid, w, k = setup.terrain.grid, setup.window, setup.downsample
    dz_drow, dz_dx = np.gradient(setup.terrain.elevation_m.astype(np.float64), grid.cell_size_m)
    r0 = int(round((grid.origin_y_m - w.origin_y_m) / grid.cell_size_m))
    c0 = int(round((w.origin_x_m - grid.origin_x_m) / grid.cell_size_m))
    window = (slice(r0, r0 + w.rows * k), slice(c0, c0 + w.cols * k))
    gx = g.block_mean(dz_dx[window], k)
    gy = g.block_mean(-dz_drow[window], k)  # rows run south
    m = np.isfinite(setup.real)
    a = np.stack([gx[m], gy[m], np.ones(m.sum())], axis=1)
    coef = np.linalg.lstsq(a, setup.real[m], rcond=None)[0]
    r_lin = float(np.corrcoef(a @ coef, setup.real[m])[0, 1])
    return float(np.degrees(np.arctan2(-coef[0], -coef[1])) % 360.0), r_lin


def _az_diff(a: float, b: float) -> float:
    return (a - b + 180.0) % 360.0 - 180.0


def test_script_finds_the_first_order_sun(real_data, first_order, tmp_path):
    """The script end to end on 2 x 2 blocks: its fitted azimuth is the render-free one
    (within 5 deg: an azimuth is off by tens of degrees when the fit fails or lands on
    a grazing sun), and its correlation comes near ``R_lin`` (a render of the ground is
    first-order shading plus small nonlinear terms and noise)."""
    fig = tmp_path / "fit.png"
    r = _run(str(real_data / "mars_gale_1m" / "dem.tif"), "--downsample", str(DOWNSAMPLE),
             "--spp", "2", "--models", "lambert", "--out", str(fig))
    assert r.returncode == 0, r.stderr
    (fit,) = json.loads(r.stdout.strip().splitlines()[-1])["fits"]
    az, r_lin = first_order
    assert abs(_az_diff(fit["azimuth_deg"], az)) < 5.0, (fit, az)
    assert fit["correlation"] > 0.85 * r_lin, (fit, r_lin)
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


#: The seven non-identity rotations and mirrors of a square image: misregistered ground.
MISREGISTRATIONS = (lambda a: np.rot90(a, 1), lambda a: np.rot90(a, 2), lambda a: np.rot90(a, 3),
                    lambda a: a[::-1], lambda a: a[:, ::-1], lambda a: a.T,
                    lambda a: np.rot90(a, 2).T)


def test_the_registered_ground_explains_the_image_best(gale, first_order, variant):
    """The render correlates with the real image better than any rotated or mirrored copy
    of itself does, by 0.05: misregistered ground correlates by chance only (the dunes'
    regular pattern lets it reach about 0.25 here), and 0.05 is twenty times what r moves
    between sampler seeds at 2 spp (0.0025). A flipped axis in the georeferencing fails
    here, where the fit and the first-order estimate would agree with each other."""
    g, setup = gale
    az, _ = first_order
    img = g.render_at(setup, "lambert", az, HIGH_SUN_DEG, spp=2)
    assert img.shape[0] == img.shape[1]
    chance = max(abs(g.correlation(t(img), setup.real)) for t in MISREGISTRATIONS)
    assert g.correlation(img, setup.real) > chance + 0.05, chance


def test_turning_the_sun_negates_the_shading(gale, first_order, variant):
    """Under a shadow-free sun at the first-order azimuth the Lambert render correlates
    like the best first-order shading, and with the sun turned by 180 deg it correlates
    as strongly the other way (first-order shading is odd in the sun's direction)."""
    g, setup = gale
    az, r_lin = first_order
    r = g.correlation(g.render_at(setup, "lambert", az, HIGH_SUN_DEG, spp=2), setup.real)
    r_opp = g.correlation(g.render_at(setup, "lambert", az + 180.0, HIGH_SUN_DEG, spp=2),
                          setup.real)
    assert r > 0.85 * r_lin, (r, r_lin)
    assert r_opp < -0.85 * r, (r, r_opp)
