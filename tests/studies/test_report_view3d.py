"""The 3-D terrain view (studies.view3d): hazard sampling on vertices, off-screen render,
and a render failure that is reported instead of raised."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.studies.report import view3d


def _hazard_setup():
    zgrid = GeoGrid.centered(40, 40, 1.0)  # 40 m x 40 m DEM
    z = np.zeros((40, 40))
    hgrid = GeoGrid.centered(10, 10, 2.0)  # fused map: only the central 20 m x 20 m
    h = np.tile(np.arange(10) * 25.0, (10, 1))  # value = 25 * column
    unk = np.zeros((10, 10), bool)
    unk[0] = True  # northern row UNKNOWN
    return z, zgrid, h, unk, hgrid


def test_vertex_hazard_is_the_containing_fused_cell():
    z, zgrid, h, unk, hgrid = _hazard_setup()
    v = view3d.terrain_view_data(z, zgrid, h, unk, hgrid, max_side=40)
    assert v.x_m.shape == (40, 40)
    # brute force: the fused cell whose square contains each vertex
    for r in range(40):
        for c in range(40):
            x, y = v.x_m[r, c], v.y_m[r, c]
            col = int(np.floor((x - hgrid.origin_x_m) / hgrid.cell_size_m))
            row = int(np.floor((hgrid.origin_y_m - y) / hgrid.cell_size_m))
            if 0 <= row < 10 and 0 <= col < 10 and row != 0:
                assert v.hazard[r, c] == 25.0 * col
            else:
                assert np.isnan(v.hazard[r, c])
    assert np.isnan(v.hazard).sum() == 40 * 40 - 9 * 10 * 4  # 90 known cells x 4 vertices


def test_decimation_and_bad_input():
    z, zgrid, h, unk, hgrid = _hazard_setup()
    v = view3d.terrain_view_data(z, zgrid, h, unk, hgrid, max_side=16)
    assert max(v.x_m.shape) <= 16 and v.x_m[0, 1] - v.x_m[0, 0] == pytest.approx(3.0)
    with pytest.raises(InputError, match="max_side"):
        view3d.terrain_view_data(z, zgrid, h, unk, hgrid, max_side=1)
    with pytest.raises(InputError, match="hazard"):
        view3d.terrain_view_data(z, zgrid, h[:5], unk, hgrid)
    with pytest.raises(InputError, match="z_exaggeration"):
        view3d.terrain_view_data(z, zgrid, h, unk, hgrid, z_exaggeration=0)


def test_npz_round_trip(tmp_path):
    z, zgrid, h, unk, hgrid = _hazard_setup()
    v = view3d.terrain_view_data(z, zgrid, h, unk, hgrid, site_xy_m=(3.0, -2.0),
                                 target_xy_m=None, footprint_m=5.0)
    w = view3d.TerrainView.load_npz(v.save_npz(tmp_path / "v.npz"))
    assert w.site_xy_m == (3.0, -2.0) and w.target_xy_m is None and w.footprint_m == 5.0
    assert np.array_equal(np.isnan(w.hazard), np.isnan(v.hazard))
    assert np.array_equal(w.z_m, v.z_m)


def test_offscreen_render_draws_hazard_unknown_and_site(tmp_path):
    zgrid = GeoGrid.centered(32, 32, 1.0)
    z = np.zeros((32, 32))
    h = np.full((32, 32), 255.0)
    unk = np.zeros((32, 32), bool)
    unk[:, :16] = True  # west half UNKNOWN
    v = view3d.terrain_view_data(z, zgrid, h, unk, zgrid, site_xy_m=(8.0, 0.0),
                                 target_xy_m=(0.0, 8.0), footprint_m=4.0)
    png = tmp_path / "v.png"
    ok, why = view3d.render_in_subprocess(v, png, timeout_s=120)
    if not ok:
        pytest.skip(f"no off-screen OpenGL here: {why}")
    img = cv2.imread(str(png))[:, :, ::-1].astype(int)
    assert img.shape[0] > 100 and img.shape[1] > 100
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    reddish = (r > g + 40) & (r > b + 40) & (g < 90)  # UNKNOWN dark red (shaded)
    light = (r > 170) & (np.abs(r - g) < 12) & (np.abs(r - b) < 12) & (r < 250)  # lit H=255
    orange = (r > 180) & (g > 60) & (g < 130) & (b < 60)  # site marker #D55E00
    assert reddish.sum() > 2000
    assert light.sum() > 2000
    assert orange.sum() > 50


def test_projected_coordinates_draw_as_the_same_picture(tmp_path):
    """At a real DEM's coordinates (8e6 m east, 4.4 km below datum) the view is drawn from a
    local origin: the picture equals that of the same terrain near the origin."""
    zgrid = GeoGrid.centered(32, 32, 1.0)
    far = GeoGrid.centered(32, 32, 1.0, 8_142_580.0, -276_623.0)
    z = np.hypot(*zgrid.meshgrid()) * 0.1
    h = np.full((32, 32), 255.0)
    unk = np.zeros((32, 32), bool)
    unk[:, :16] = True
    near_view = view3d.terrain_view_data(z, zgrid, h, unk, zgrid, site_xy_m=(8.0, 0.0),
                                         target_xy_m=(0.0, 8.0), footprint_m=4.0)
    far_view = view3d.terrain_view_data(z - 4456.0, far, h, unk, far,
                                        site_xy_m=(8_142_588.0, -276_623.0),
                                        target_xy_m=(8_142_580.0, -276_615.0), footprint_m=4.0)
    assert view3d.local_origin(far_view) == (8_142_000.0, -277_000.0,
                                             float(np.round(np.median(z) - 4456.0)))
    assert view3d.local_origin(near_view) == (0.0, 0.0, 0.0)
    pngs = [tmp_path / "near.png", tmp_path / "far.png"]
    for v, png in zip((near_view, far_view), pngs, strict=True):
        ok, why = view3d.render_in_subprocess(v, png, timeout_s=120)
        if not ok:
            pytest.skip(f"no off-screen OpenGL here: {why}")
    a, b = (cv2.imread(str(p)).astype(int) for p in pngs)
    # the axis labels differ (the far one names its origin); the drawing itself does not
    body = (slice(0, int(0.7 * a.shape[0])), slice(0, int(0.85 * a.shape[1])))
    assert np.mean(np.abs(a[body] - b[body]) > 30) < 0.01


def test_render_failure_is_a_reason_not_an_exception(tmp_path, monkeypatch):
    z, zgrid, h, unk, hgrid = _hazard_setup()
    v = view3d.terrain_view_data(z, zgrid, h, unk, hgrid)
    monkeypatch.setattr(view3d.sys, "executable", "/bin/false")
    ok, why = view3d.render_in_subprocess(v, tmp_path / "x.png")
    assert ok is False and "could not be rendered" in why
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "x.npz").exists()
