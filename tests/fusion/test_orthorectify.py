"""Orthorectification against closed forms: a tilted plane seen by a pinhole camera (the
ground point of every pixel from the ray-plane intersection) and a ridge whose hidden
cells come from a brute-force line-of-sight march written here."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.fusion.orthorectify import orthorectify
from landsight.scenes.grid import GeoGrid
from landsight.scenes.image_grid import ImageGrid, SensorIntrinsics
from landsight.scenes.pose import Attitude, Pose


def _pixel_rays(image_grid: ImageGrid) -> np.ndarray:
    """Unit world ray of every pixel centre (pixel (0, 0) top left), shape (H, W, 3)."""
    rows, cols = image_grid.shape
    pitch = image_grid.intrinsics.tan_pitch(cols)
    tan_r = (np.arange(cols) - 0.5 * (cols - 1)) * pitch
    tan_u = (0.5 * (rows - 1) - np.arange(rows)) * pitch
    tr, tu = np.meshgrid(tan_r, tan_u)
    return image_grid.sensor_pose.directions(tr, tu)


def _plane_case(pitch_deg: float = 20.0):
    grid = GeoGrid.centered(80, 80, 1.0)
    a, b, c = 0.1, -0.05, 3.0  # z = a x + b y + c
    x, y = grid.meshgrid()
    z = a * x + b * y + c
    pose = Pose(5.0, -8.0, 120.0, Attitude(pitch_deg=pitch_deg))
    ig = ImageGrid(96, 96, SensorIntrinsics(40.0, 96, 96), pose)
    d = _pixel_rays(ig)
    o = pose.position
    # ray o + t d meets z = a x + b y + c
    t = (a * o[0] + b * o[1] + c - o[2]) / (d[..., 2] - a * d[..., 0] - b * d[..., 1])
    hit = o + t[..., None] * d
    return grid, z, ig, hit, np.linalg.norm(hit - o, axis=-1)


def test_plane_ortho_samples_the_ground_point_of_each_cell():
    grid, z, ig, hit, rng = _plane_case()
    image = hit[..., 0]  # each pixel shows the x coordinate of the ground it sees
    values, unknown = orthorectify(image, ig, z, grid, range_m=rng)
    x, _ = grid.meshgrid()
    known = ~unknown
    assert known.mean() > 0.3 and unknown.mean() > 0.05  # the view covers part of the DEM
    # bilinear interpolation of a projective map: far below one ground pixel (about 1 m)
    assert np.abs(values[known] - x[known]).max() < 0.05
    assert np.isnan(values[unknown]).all()
    # known exactly where the cell projects inside the image (independent projection)
    rel = np.stack([x, grid.meshgrid()[1], z], axis=-1) - ig.sensor_pose.position
    local = rel @ ig.sensor_pose.rotation()
    pitch = ig.intrinsics.tan_pitch()
    col = local[..., 0] / local[..., 2] / pitch + 0.5 * (ig.cols - 1)
    row = 0.5 * (ig.rows - 1) - local[..., 1] / local[..., 2] / pitch
    inside = (row >= 0.01) & (row <= ig.rows - 1.01) & (col >= 0.01) & (col <= ig.cols - 1.01)
    assert not (inside & unknown).any()
    assert not (known & ~((row >= 0) & (row <= ig.rows - 1) & (col >= 0)
                          & (col <= ig.cols - 1))).any()


def test_unknown_pixels_and_dem_nodata_stay_unknown():
    grid, z, ig, hit, rng = _plane_case(0.0)
    bad = np.zeros(ig.shape, bool)
    bad[40:50, 40:50] = True
    nodata = np.zeros(grid.shape, bool)
    nodata[:, :5] = True
    values, unknown = orthorectify(hit[..., 1], ig, z, grid, unknown=bad, dem_unknown=nodata,
                                   range_m=rng)
    assert unknown[:, :5].all()
    # the cells that see the bad pixels: project the pixels' ground points onto the grid
    r, c = grid.rc_of(hit[40:50, 40:50, 0], hit[40:50, 40:50, 1])
    assert unknown[r, c].all()
    assert (~unknown).sum() > 1000


def _march_range(ig: ImageGrid, grid: GeoGrid, z: np.ndarray, step_m: float = 0.05):
    """First hit distance of every pixel ray on the heightfield (nearest cell), brute force."""
    d = _pixel_rays(ig).reshape(-1, 3)
    o = ig.sensor_pose.position
    out = np.full(d.shape[0], np.nan)
    t = np.arange(60.0, 400.0, step_m)
    for i in range(0, d.shape[0], 256):
        p = o + t[None, :, None] * d[i:i + 256, None, :]
        inside = grid.contains(p[..., 0], p[..., 1])
        r, c = grid.rc_of(np.where(inside, p[..., 0], grid.center_m[0]),
                          np.where(inside, p[..., 1], grid.center_m[1]))
        below = inside & (p[..., 2] <= z[r, c])
        first = np.where(below.any(axis=1), below.argmax(axis=1), -1)
        out[i:i + 256] = np.where(first >= 0, t[first], np.nan)
    return out.reshape(ig.shape)


def _visible(ig: ImageGrid, grid: GeoGrid, z: np.ndarray) -> np.ndarray:
    """Cells whose centre the camera sees: no DEM cell rises above the segment to it."""
    x, y = grid.meshgrid()
    o = ig.sensor_pose.position
    s = np.linspace(0.02, 0.98, 400)  # fractions of the way from the cell to the camera
    px = x[..., None] + s * (o[0] - x[..., None])
    py = y[..., None] + s * (o[1] - y[..., None])
    pz = z[..., None] + s * (o[2] - z[..., None])
    inside = grid.contains(px, py)
    r, c = grid.rc_of(np.where(inside, px, x[..., None]), np.where(inside, py, y[..., None]))
    return ~(inside & (z[r, c] > pz + 1e-9)).any(axis=-1)


def test_cells_hidden_behind_a_ridge_are_unknown():
    grid = GeoGrid.centered(60, 60, 1.0)
    x, y = grid.meshgrid()
    z = np.where(np.abs(y - 5.0) < 2.0, 15.0, 0.0)  # a 15 m ridge along x, north of centre
    # looking north at 40 deg off nadir: the ground north of the ridge is hidden
    pose = Pose(0.0, -100.0, 100.0, Attitude(pitch_deg=40.0))  # positive pitch: north
    assert pose.boresight[1] > 0
    ig = ImageGrid(96, 96, SensorIntrinsics(30.0, 96, 96), pose)
    rng = _march_range(ig, grid, z)
    image = np.ones(ig.shape)
    _, unknown = orthorectify(image, ig, z, grid, range_m=rng)
    _, out_of_view = orthorectify(image, ig, z, grid)  # no range: only the view's edge
    visible = _visible(ig, grid, z)
    hidden = ~visible & ~out_of_view
    assert hidden.sum() > 100  # the case has a real hidden zone
    assert unknown[hidden].mean() > 0.97
    seen = visible & ~out_of_view
    assert (~unknown[seen]).mean() > 0.97


def test_bad_shapes_are_input_errors():
    grid, z, ig, hit, rng = _plane_case()
    with pytest.raises(InputError, match="image"):
        orthorectify(hit[:10, :10, 0], ig, z, grid)
    with pytest.raises(InputError, match="elevation_m"):
        orthorectify(hit[..., 0], ig, z[:10], grid)
    with pytest.raises(InputError, match="occlusion_tolerance"):
        orthorectify(hit[..., 0], ig, z, grid, occlusion_tolerance=0.0)
