"""The skirt around a DEM window (issue 17, point 5): watertight with the window, holes
where the skirt has nodata, and never ground truth in a camera frame."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.renderers.mesh import MeshFrame, mesh_arrays
from landsight.renderers.skirt import skirt_arrays
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Pose
from landsight.scenes.terrain import Terrain

N, K = 256, 4  # posts per side of the whole DEM, skirt decimation


def _whole() -> Terrain:
    yy, xx = np.mgrid[0:N, 0:N].astype(np.float64)
    z = 6.0 * np.sin(xx / 13.0) * np.cos(yy / 17.0) + 0.02 * xx
    return Terrain(z.astype(np.float32), GeoGrid(5000.0, 9000.0, 1.0, N, N))


def _window(whole: Terrain, r0: int, c0: int, h: int, w: int) -> Terrain:
    g = whole.grid
    return Terrain(whole.elevation_m[r0:r0 + h, c0:c0 + w].copy(),
                   GeoGrid(g.origin_x_m + c0, g.origin_y_m - r0, 1.0, h, w))


def _skirt(whole: Terrain, nodata_block=None) -> Terrain:
    """Block means of K x K posts (an independent decimation)."""
    z = whole.elevation_m.astype(np.float64).reshape(N // K, K, N // K, K).mean(axis=(1, 3))
    mask = np.zeros(z.shape, bool)
    if nodata_block is not None:
        mask[nodata_block] = True
    g = whole.grid
    return Terrain(z.astype(np.float32), GeoGrid(g.origin_x_m, g.origin_y_m, K, N // K, N // K),
                   nodata_mask=mask)


WINDOWS = [(64, 80, 96, 120), (0, 0, 100, 90), (200, 150, 56, 106)]  # inside, corners


@pytest.mark.parametrize("cells", WINDOWS)
def test_seam_shares_the_window_edge_vertices_and_faces_point_up(cells):
    whole = _whole()
    win = _window(whole, *cells)
    frame = MeshFrame.for_terrain(win)
    verts, faces = skirt_arrays(win, _skirt(whole), frame)
    wverts, _ = mesh_arrays(win, frame)
    edge = {tuple(v) for v in wverts.reshape(win.shape + (3,))[[0, -1]].reshape(-1, 3)}
    edge |= {tuple(v) for v in wverts.reshape(win.shape + (3,))[:, [0, -1]].reshape(-1, 3)}
    seam = {tuple(v) for v in verts[(N // K) ** 2:]}
    assert seam and seam <= edge  # bit-for-bit the window mesh's own vertices
    p = verts.astype(np.float64)[faces]
    nz = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]
    assert (nz >= 0).all() and (nz > 0).mean() > 0.999


@pytest.mark.parametrize("cells", WINDOWS)
def test_window_and_skirt_are_watertight(variant, cells):
    from landsight.renderers.scene import build_scene

    whole = _whole()
    win = _window(whole, *cells)
    ts = build_scene(win, skirt=_skirt(whole))
    # vertical rays over everything between the skirt's first and last cell centres
    lo, hi = 5000.0 + K / 2 + 0.01, 5000.0 + N - K / 2 - 0.01
    xs = np.linspace(lo, hi, 400)
    ys = np.linspace(9000.0 - N + K / 2 + 0.01, 9000.0 - K / 2 - 0.01, 400)
    x, y = np.meshgrid(xs, ys)
    o = np.stack([x.ravel(), y.ravel(), np.full(x.size, 100.0)], axis=-1)
    hit, *_ = ts.ray_intersect(o, np.tile([0.0, 0.0, -1.0], (x.size, 1)))
    assert hit.all()
    # grazing rays from above the window: a miss must leave the DEM above its ground
    rng = np.random.default_rng(1)
    d = rng.normal(size=(100_000, 3))
    d[:, 2] = -np.abs(d[:, 2]) * 0.25
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    g = win.grid
    origin = np.array([*g.center_m, 30.0])
    hit, *_ = ts.ray_intersect(np.tile(origin, (len(d), 1)), d)
    t = (-20.0 - origin[2]) / d[~hit, 2]  # where a missed ray is below every post
    px, py = origin[0] + t * d[~hit, 0], origin[1] + t * d[~hit, 1]
    inside = (px > lo) & (px < hi) & (py > 9000.0 - N + K) & (py < 9000.0 - K)
    assert (~hit).any() and not inside.any()


def test_skirt_nodata_stays_a_hole(variant):
    from landsight.renderers.scene import build_scene

    whole = _whole()
    ts = build_scene(_window(whole, 64, 80, 96, 120), skirt=_skirt(whole, np.s_[50:60, 5:15]))
    # the centres of the nodata cells 52..57 x 7..12: over the hole
    x, y = np.meshgrid(5000.0 + K * (np.arange(7, 13) + 0.5),
                       9000.0 - K * (np.arange(52, 58) + 0.5))
    o = np.stack([x.ravel(), y.ravel(), np.full(x.size, 100.0)], axis=-1)
    hit, *_ = ts.ray_intersect(o, np.tile([0.0, 0.0, -1.0], (x.size, 1)))
    assert not hit.any()


def test_camera_pixels_on_the_skirt_are_seen_but_not_truth(variant):
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.frame import NO_LABEL, SKIRT_LABEL
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.scenes.sun import Sun

    whole = _whole()
    win = _window(whole, 96, 96, 64, 64)
    cam = CameraModel.from_fov(70.0, 48)
    cx, cy = win.grid.center_m
    pose = Pose(cx, cy, 25.0, Attitude(0.0, 55.0, 0.0))  # its view runs past the window
    frames = [render_frame(build_scene(win, Sun(40.0, 135.0, 586.2), skirt=s), cam, pose,
                           settings=RenderSettings(spp=1)) for s in (_skirt(whole), None)]
    with_skirt, crop = frames
    assert with_skirt.valid.mean() > crop.valid.mean() + 0.1
    world = with_skirt.position_world_m
    g = win.grid
    x0, x1 = g.x_centers_m[[0, -1]]
    y1, y0 = g.y_centers_m[[0, -1]]
    off = with_skirt.valid & ~((world[..., 0] >= x0 - 1e-3) & (world[..., 0] <= x1 + 1e-3)
                               & (world[..., 1] >= y0 - 1e-3) & (world[..., 1] <= y1 + 1e-3))
    assert off.any()
    np.testing.assert_array_equal(with_skirt.label == SKIRT_LABEL, off)
    assert (with_skirt.label[with_skirt.valid & ~off] >= 0).all()
    assert (with_skirt.label[~with_skirt.valid] == NO_LABEL).all()
    # on the window the two scenes agree: the skirt adds the far field, and its shadows
    same = crop.valid & ~off
    np.testing.assert_allclose(with_skirt.range_m[same], crop.range_m[same], rtol=1e-6)
