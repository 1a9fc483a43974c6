"""The Gale crater example: georeferencing against PROJ, the fitted sun, model ranking."""

from __future__ import annotations

import math

import numpy as np
import pytest

#: What ``python -m landsight.studies.realimage`` found (full resolution, 4 spp), per model.
PINNED = {"lambert": (331.64, 15.61), "lommel-seeliger": (331.32, 89.0),
          "lunar-lambert": (331.35, 21.04), "hapke": (331.24, 14.32)}
PINNED_AZIMUTH_DEG, PINNED_ELEVATION_DEG = PINNED["lambert"]
MARS_GEOG = "+proj=longlat +R=3396190 +no_defs"
MARS_MERC = "+proj=merc +R=3396190 +lon_0=0 +x_0=0 +y_0=0 +units=m +no_defs"


def test_georeferencing_matches_proj(real_data):
    """Tile pixel <-> DEM metres by the module's formulas equals PROJ (rasterio.warp)."""
    import rasterio
    from rasterio.crs import CRS
    from rasterio.warp import transform

    from landsight.studies.realimage import (
        MARS_RADIUS_M,
        TILE_PX,
        dem_xy_to_lonlat,
        lonlat_to_world_pixel,
        tile_bounds_lonlat,
    )

    with rasterio.open(real_data / "mars_gale_1m" / "dem.tif") as ds:
        dem_crs = ds.crs
        b = ds.bounds
    xs = np.linspace(b.left, b.right, 7)
    ys = np.linspace(b.bottom, b.top, 7)
    xx, yy = (a.ravel() for a in np.meshgrid(xs, ys))
    lon_p, lat_p = transform(dem_crs, CRS.from_proj4(MARS_GEOG), xx, yy)
    lon, lat = dem_xy_to_lonlat(xx, yy)
    np.testing.assert_allclose(lon, lon_p, atol=1e-9)
    np.testing.assert_allclose(lat, lat_p, atol=1e-9)
    # web-mercator pixel: PROJ's spherical mercator metres -> pixels of zoom 17
    mx, my = transform(dem_crs, CRS.from_proj4(MARS_MERC), xx, yy)
    n = 2**17 * TILE_PX
    half = math.pi * MARS_RADIUS_M
    col_p = (np.array(mx) + half) / (2 * half) * n
    row_p = (half - np.array(my)) / (2 * half) * n
    col, row = lonlat_to_world_pixel(lon, lat, 17)
    np.testing.assert_allclose(col, col_p, atol=1e-4)
    np.testing.assert_allclose(row, row_p, atol=1e-4)
    # a TMS tile's bounds are whole tiles in those pixels (y from the south)
    w, s, e, nn = tile_bounds_lonlat(17, 115550, 63835)
    c0, r0 = lonlat_to_world_pixel(w, nn, 17)
    c1, r1 = lonlat_to_world_pixel(e, s, 17)
    assert (c0, c1) == pytest.approx((115550 * 256, 115551 * 256))
    assert (r0, r1) == pytest.approx(((2**17 - 1 - 63835) * 256, (2**17 - 63835) * 256))


@pytest.fixture(scope="module")
def gale(real_data, variant):
    from landsight.studies.realimage import load_gale

    return load_gale(real_data / "mars_gale_1m", downsample=2)


def test_footprint_inside_the_dem_and_image_sampled(gale):
    g, w = gale.terrain.grid, gale.window
    xmin, ymin, xmax, ymax = g.bounds
    assert xmin <= w.origin_x_m and w.origin_x_m + w.cols * w.cell_size_m <= xmax
    assert ymin <= w.origin_y_m - w.rows * w.cell_size_m and w.origin_y_m <= ymax
    # four zoom-17 tiles span about 325 m: the window (a 2 m grid here) nearly all of it
    assert 300 <= w.cols * w.cell_size_m <= 330 and 300 <= w.rows * w.cell_size_m <= 330
    assert np.isfinite(gale.real).mean() > 0.99


def first_order_azimuth_deg(gale) -> float:
    """The sun azimuth of first-order shading, by least squares on the DEM's gradients.

    To first order in the slopes a sunlit surface is ``a - b (z_x sin az + z_y cos az)``
    for every reflectance model; regressing the real image on ``(z_x, z_y, 1)`` gives
    the azimuth without any rendering.
    """
    from landsight.studies.realimage import block_mean

    g, w, k = gale.terrain.grid, gale.window, gale.downsample
    z = gale.terrain.elevation_m.astype(np.float64)
    dz_drow, dz_dx = np.gradient(z, g.cell_size_m)
    dz_dy = -dz_drow  # rows run south
    r0 = int(round((g.origin_y_m - w.origin_y_m) / g.cell_size_m))
    c0 = int(round((w.origin_x_m - g.origin_x_m) / g.cell_size_m))
    gx = block_mean(dz_dx[r0:r0 + w.rows * k, c0:c0 + w.cols * k], k)
    gy = block_mean(dz_dy[r0:r0 + w.rows * k, c0:c0 + w.cols * k], k)
    m = np.isfinite(gale.real)
    a = np.stack([gx[m], gy[m], np.ones(m.sum())], axis=1)
    cx, cy, _ = np.linalg.lstsq(a, gale.real[m], rcond=None)[0]
    return float(np.degrees(np.arctan2(-cx, -cy)) % 360.0)


def az_diff(a, b):
    return (a - b + 180.0) % 360.0 - 180.0


def test_fitted_sun_is_pinned(gale):
    """The example's procedure at half resolution finds the pinned azimuth; an
    independent first-order estimate agrees; the pinned direction is as good as the fit
    (the elevation is weakly determined, see studies.realimage)."""
    from landsight.studies.realimage import correlation, fit_sun, render_at

    assert abs(az_diff(first_order_azimuth_deg(gale), PINNED_AZIMUTH_DEG)) < 3.0
    fit = fit_sun(gale, "lambert", spp=2)
    assert abs(az_diff(fit.azimuth_deg, PINNED_AZIMUTH_DEG)) < 3.0
    pinned = correlation(render_at(gale, "lambert", PINNED_AZIMUTH_DEG, PINNED_ELEVATION_DEG,
                                   spp=2), gale.real)
    assert pinned >= fit.correlation - 0.005
    # with the sun on the other side the correlation turns negative: the fit is informative
    opposite = correlation(render_at(gale, "lambert", PINNED_AZIMUTH_DEG - 180.0,
                                     PINNED_ELEVATION_DEG, spp=2), gale.real)
    assert opposite < -0.2 < 0.3 < pinned


def test_best_model_is_not_worse_than_lambert(gale):
    """Each model under its own fitted sun: the best regolith model beats Lambert, or
    is within the noise (two standard errors of the difference, from the footprint's
    quadrants)."""
    from landsight.studies.realimage import MODELS, correlation, quadrant_correlations, render_at

    renders = {m: render_at(gale, m, *PINNED[m], spp=2) for m in MODELS}
    r = {m: correlation(img, gale.real) for m, img in renders.items()}
    best = max((m for m in MODELS if m != "lambert"), key=r.get)
    diff_q = (quadrant_correlations(renders[best], gale.real)
              - quadrant_correlations(renders["lambert"], gale.real))
    se = diff_q.std(ddof=1) / 2.0
    assert r[best] >= r["lambert"] - 2.0 * se, (r, se)
    assert all(0.3 < v < 0.45 for v in r.values()), r
