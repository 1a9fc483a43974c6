"""The Mitsuba terrain scene: rays, shadow rays, sun moves, reflectance registry, memory."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain

ROOT = Path(__file__).resolve().parents[2]


def flat(n=64, cell=1.0, z=2.0, nodata=None):
    return Terrain(np.full((n, n), z, np.float32), GeoGrid.centered(n, n, cell),
                   nodata_mask=nodata)


def test_ray_intersect_flat_plane(variant):
    from landsight.renderers.scene import build_scene

    ts = build_scene(flat())
    rng = np.random.default_rng(1)
    o = np.column_stack([rng.uniform(-10, 10, 200), rng.uniform(-10, 10, 200),
                         rng.uniform(5, 50, 200)])
    d = np.column_stack([rng.uniform(-0.3, 0.3, 200), rng.uniform(-0.3, 0.3, 200),
                         -np.ones(200)])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    hit, t, p, n = ts.ray_intersect(o, d)
    assert hit.all()
    np.testing.assert_allclose(t, (o[:, 2] - 2.0) / -d[:, 2], rtol=1e-5)
    np.testing.assert_allclose(p[:, 2], 2.0, atol=1e-4)
    np.testing.assert_allclose(n, np.tile([0, 0, 1], (200, 1)), atol=1e-6)


def test_nodata_hole_is_missed_and_large_coordinates_keep_precision(variant):
    from landsight.renderers.scene import build_scene

    nodata = np.zeros((16, 16), bool)
    nodata[7:9, 7:9] = True
    grid = GeoGrid.centered(16, 16, 1.0, center_x_m=3_000_000.0, center_y_m=-1_200_000.0)
    t = Terrain(np.full((16, 16), -4100.0, np.float32), grid, nodata_mask=nodata)
    ts = build_scene(t)
    assert ts.frame.offset_z_m == -4100.0
    o = np.array([[3_000_000.0, -1_200_000.0, -4000.0], [3_000_003.3, -1_200_002.1, -4000.0]])
    d = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, -1.0]])
    hit, t_, p, _ = ts.ray_intersect(o, d)
    assert hit.tolist() == [False, True]
    np.testing.assert_allclose(p[1], (3_000_003.3, -1_200_002.1, -4100.0), atol=1e-3)


def test_ray_test_sees_the_plane_only_from_below(variant):
    from landsight.renderers.scene import build_scene

    ts = build_scene(flat())
    o = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 2.01], [0.0, 0.0, 1.0]])
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    assert ts.ray_test(o, d).tolist() == [True, False, True]
    assert ts.ray_test(o[:1], d[:1], max_distance_m=0.5).tolist() == [False]


def test_set_sun_matches_a_rebuilt_scene(variant):
    from landsight.renderers.camera import RenderSettings, render_radiance
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    rng = np.random.default_rng(2)
    t = Terrain(rng.normal(0, 0.5, (48, 48)).astype(np.float32), GeoGrid.centered(48, 48, 0.5))
    cam, pose, rs = CameraModel.from_fov(60.0, 32), Pose(0, 0, 15.0), RenderSettings(spp=2)
    moved = build_scene(t, Sun(60.0, 10.0, sky_fraction=0.02))
    moved.set_sun(Sun(15.0, 200.0, 300.0, sky_fraction=0.05))
    fresh = build_scene(t, Sun(15.0, 200.0, 300.0, sky_fraction=0.05))
    np.testing.assert_allclose(render_radiance(moved, cam, pose, rs),
                               render_radiance(fresh, cam, pose, rs), rtol=1e-5, atol=1e-6)


def test_albedo_map_halves_match_closed_form(variant):
    from landsight.renderers.camera import RenderSettings
    from landsight.renderers.camera import render_radiance as render
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    n = 64
    grid = GeoGrid.centered(n, n, 1.0)
    albedo = np.where(grid.meshgrid()[0] < 0, 0.1, 0.4).astype(np.float32)
    ts = build_scene(flat(n, z=0.0), Sun(50.0, 0.0, 500.0), Surface(albedo_map=albedo))
    cam, pose = CameraModel.from_fov(60.0, 48), Pose(0, 0, 40.0)
    img = render(ts, cam, pose, RenderSettings(spp=4))
    x = trace_ground_truth(ts, cam, pose).position_m[..., 0]
    e = 500.0 * np.sin(np.radians(50.0)) / np.pi
    # interpolation between cell centres spans x in (-1, 0); keep a margin
    np.testing.assert_allclose(img[x < -2.0], 0.1 * e, rtol=1e-5)
    np.testing.assert_allclose(img[x > 1.0], 0.4 * e, rtol=1e-5)


def test_albedo_map_shape_is_checked(variant):
    from landsight.renderers.scene import build_scene

    with pytest.raises(InputError):
        build_scene(flat(16), Sun(), Surface(albedo_map=np.zeros((4, 4))))


def test_sky_term_adds_its_irradiance(variant):
    from landsight.renderers.camera import RenderSettings, render_radiance
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    e, f, el, a = 400.0, 0.1, 40.0, 0.3
    ts = build_scene(flat(512, z=0.0), Sun(el, 0.0, e, sky_fraction=f), Surface(albedo=a))
    img = render_radiance(ts, CameraModel.from_fov(40.0, 32), Pose(0, 0, 20.0),
                          RenderSettings(spp=64))
    # an open plane under a uniform sky of radiance f E / pi receives f E (cosine-weighted)
    expected = a / np.pi * (e * np.sin(np.radians(el)) + f * e)
    assert img.mean() == pytest.approx(expected, rel=0.01)


def test_reflectance_registry(variant, monkeypatch):
    from landsight.renderers import reflectance
    from landsight.renderers.camera import RenderSettings, render_radiance
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    assert reflectance.available_reflectances() == ("hapke", "lambert", "lommel-seeliger",
                                                    "lunar-lambert")
    monkeypatch.delitem(reflectance._REGISTRY, "hapke")  # a model without an implementation
    with pytest.raises(InputError, match="reflectance"):
        build_scene(flat(8), Sun(), Surface(reflectance="hapke"))
    # a plug-in registered by name is used without touching callers
    monkeypatch.setitem(reflectance._REGISTRY, "hapke",
                        lambda s: {"type": "diffuse", "reflectance": {"type": "rgb",
                                                                      "value": 2 * s.albedo}})
    ts = build_scene(flat(64, z=0.0), Sun(90.0, 0.0, np.pi), Surface("hapke", albedo=0.2))
    img = render_radiance(ts, CameraModel.from_fov(30.0, 8), Pose(0, 0, 10.0),
                          RenderSettings(spp=1))
    np.testing.assert_allclose(img, 0.4, rtol=1e-6)


def test_2048_dem_builds_and_renders_within_4_gb():
    """Peak RSS of a child process that builds a 2048^2 DEM scene and renders a frame."""
    code = textwrap.dedent("""
        import resource
        import numpy as np
        from landsight.renderers.backend import set_variant
        set_variant(threads=2)
        from landsight.renderers.camera import RenderSettings, render_frame
        from landsight.renderers.intrinsics import CameraModel
        from landsight.renderers.scene import build_scene
        from landsight.scenes.grid import GeoGrid
        from landsight.scenes.pose import Pose
        from landsight.scenes.sun import Sun
        from landsight.scenes.terrain import Terrain
        n = 2048
        yy, xx = np.mgrid[0:n, 0:n]
        z = (np.sin(xx / 37.0) * np.cos(yy / 23.0) * 3.0).astype(np.float32)
        ts = build_scene(Terrain(z, GeoGrid.centered(n, n, 0.5)), Sun(30.0, 45.0))
        f = render_frame(ts, CameraModel.from_fov(73.3, 256), Pose(0, 0, 600.0),
                         settings=RenderSettings(spp=1))
        assert f.valid.mean() > 0.99
        print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    """)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    peak_kib = int(r.stdout.strip().splitlines()[-1])
    assert peak_kib * 1024 < 4 * 1024**3
