"""Smooth (vertex) versus faceted shading normals of the terrain mesh (issue 17, point 3).

References are closed forms: the normal of a dome ``z = -(x^2 + y^2) / (2 R)`` is
``(x, y, R) / |(x, y, R)|``, that of a plane is constant, and a Lambertian surface of
albedo ``a`` under a sun of irradiance ``E`` has radiance ``E a / pi cos(i)``.
"""

from __future__ import annotations

import numpy as np
import pytest

from landsight.renderers.mesh import MeshFrame, vertex_normals
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain

R_M = 100.0  # dome radius of curvature


def dome(n: int = 32, cell: float = 4.0) -> Terrain:
    grid = GeoGrid.centered(n, n, cell)
    x, y = grid.meshgrid()
    return Terrain((-(x ** 2 + y ** 2) / (2 * R_M)).astype(np.float32), grid)


def dome_normal(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    n = np.stack([x, y, np.full_like(x, R_M)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def test_vertex_normals_are_exact_for_a_quadratic_inside_the_grid():
    t = dome(16, 2.0)
    n = vertex_normals(t).reshape(16, 16, 3)
    x, y = t.grid.meshgrid()
    ref = dome_normal(x, y)
    # central differences of a quadratic are its exact slopes
    np.testing.assert_allclose(n[1:-1, 1:-1], ref[1:-1, 1:-1], atol=2e-6)
    # edges: one-sided, off by half a cell of curvature in the slope
    assert np.abs(n[0] - ref[0]).max() > 1e-3
    np.testing.assert_allclose(n[0], ref[0], atol=2.0 / (2 * R_M))


def test_vertex_normals_of_a_plane_ignore_the_values_under_nodata():
    grid = GeoGrid(50.0, 80.0, 0.5, 12, 10)
    x, y = grid.meshgrid()
    z = 0.3 * x - 0.2 * y + 4.0
    nodata = np.zeros(z.shape, bool)
    nodata[4:7, 3:6] = True
    nodata[0, 0] = True
    z[nodata] = 1e4  # Terrain keeps them finite; the normals must not see them
    t = Terrain(z.astype(np.float32), grid, nodata_mask=nodata)
    n = vertex_normals(t).reshape(12, 10, 3)
    ref = np.array([-0.3, 0.2, 1.0]) / np.linalg.norm([-0.3, 0.2, 1.0])
    np.testing.assert_allclose(n[~nodata], np.broadcast_to(ref, (int((~nodata).sum()), 3)),
                               atol=1e-5)


def test_mesh_carries_vertex_normals_only_when_smooth(variant):
    from landsight.core.errors import InputError
    from landsight.renderers.mesh import terrain_mesh

    t = dome(8, 1.0)
    assert terrain_mesh(t, MeshFrame(), normals="smooth").has_vertex_normals()
    assert not terrain_mesh(t, MeshFrame(), normals="faceted").has_vertex_normals()
    with pytest.raises(InputError, match="normals"):
        terrain_mesh(t, MeshFrame(), normals="phong")
    with pytest.raises(InputError, match="normals"):
        Surface(normals="phong")


def _dome_errors(normals: str):
    """Rendered radiance of the lit dome minus the closed form, in units of E a / pi."""
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    e, a, sun = 500.0, 0.3, Sun(40.0, 120.0, 500.0)
    ts = build_scene(dome(), sun, Surface(albedo=a, normals=normals))
    frame = render_frame(ts, CameraModel.from_fov(50.0, 128), Pose(0.0, 0.0, 150.0),
                         settings=RenderSettings(spp=64))
    p = frame.position_world_m
    ref = e * a / np.pi * np.clip(dome_normal(p[..., 0], p[..., 1]) @ sun.direction, 0, None)
    # a convex dome never shadows itself; keep away from the one-sided edge cells
    inner = frame.valid & (np.abs(p[..., 0]) < 56.0) & (np.abs(p[..., 1]) < 56.0)
    assert inner.sum() > 5000 and not frame.shadow[inner].any()
    return (frame.radiance.mean(axis=-1) - ref)[inner] / (e * a / np.pi), frame


def test_smooth_shading_matches_the_closed_form_far_better_than_facets(variant):
    smooth, fs = _dome_errors("smooth")
    faceted, ff = _dome_errors("faceted")
    rms_s, rms_f = np.sqrt(np.mean(smooth ** 2)), np.sqrt(np.mean(faceted ** 2))
    # measured 3.1e-4 vs 5.6e-3 (docs/rendering.md): facets err by their slope steps
    assert rms_s < 1e-3 and rms_f > 3e-3 and rms_f > 8 * rms_s
    assert np.abs(smooth).max() < 5e-3
    # only the shading changed: ground truth is the geometry, bit for bit
    for name in ("normal", "incidence_deg", "range_m", "shadow", "position_m"):
        np.testing.assert_array_equal(getattr(fs, name), getattr(ff, name), err_msg=name)
    assert fs.metadata["surface"]["normals"] == "smooth"
    assert ff.metadata["surface"]["normals"] == "faceted"


def test_lidar_range_and_power_do_not_depend_on_shading_normals(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar
    from landsight.renderers.scene import build_scene

    t, pose = dome(), Pose(5.0, -3.0, 80.0)
    scans = [scan_lidar(build_scene(t, surface=Surface(normals=n)), pose,
                        LidarModel(rows=16, cols=16, subrays=4), seed=1)
             for n in ("smooth", "faceted")]
    assert scans[0].coverage > 0.9
    np.testing.assert_array_equal(scans[0].range_m, scans[1].range_m)
    np.testing.assert_array_equal(scans[0].intensity, scans[1].intensity)
