"""Camera geometry, radiance and ground truth against independent truths.

Truths: Mitsuba's own ``sensor.sample_ray`` (peer), the Lambertian closed form
``L = albedo E sin(el) / pi``, flat-plane range ``h / cos(theta)`` from pixel
geometry written out here, and the closed-form shadow of a step ``h / tan(el)``.
"""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Pose
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain

FOV_DEG = 73.3


def flat_terrain(n: int = 128, cell_m: float = 1.0, z_m: float = 0.0) -> Terrain:
    return Terrain(np.full((n, n), z_m, np.float32), GeoGrid.centered(n, n, cell_m), name="flat")


def tangents(w: int, h: int, fov_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixel-centre tangents of an ideal pinhole, written independently of the camera code."""
    t = np.tan(np.radians(fov_deg) / 2)
    col, row = np.meshgrid(np.arange(w), np.arange(h))
    return ((2 * col + 1) / w - 1) * t, (1 - (2 * row + 1) / h) * t * h / w


def test_default_intrinsics_are_1p25_mrad_and_73p3_deg():
    from landsight.renderers.intrinsics import CameraModel

    cam = CameraModel()
    assert cam.shape == (1024, 1024)
    assert cam.fov_x_deg == pytest.approx(np.degrees(1024 * 1.25e-3), rel=1e-12)
    assert cam.fov_x_deg == pytest.approx(73.34, abs=0.01)
    assert CameraModel.from_fov(40.0, 200).ifov_mrad == pytest.approx(np.radians(40) / 200 * 1e3)


@pytest.mark.parametrize("kwargs", [{"width_px": 0}, {"ifov_mrad": 0.0}, {"ifov_mrad": 4.0},
                                    {"height_px": 2.5}])
def test_bad_intrinsics_raise(kwargs):
    from landsight.renderers.intrinsics import CameraModel

    with pytest.raises(InputError):
        CameraModel(**kwargs)


@pytest.mark.parametrize("attitude", [Attitude(), Attitude(12.0, -7.0, 33.0)])
def test_pixel_rays_match_mitsuba_sample_ray(variant, attitude):
    import mitsuba as mi

    from landsight.renderers.backend import is_jit_variant
    from landsight.renderers.camera import mitsuba_sensor
    from landsight.renderers.intrinsics import CameraModel, pixel_directions
    from landsight.renderers.scene import build_scene

    tscene = build_scene(flat_terrain(16), Sun(45.0, 0.0))
    cam = CameraModel.from_fov(50.0, 24, 16)
    pose = Pose(3.0, -2.0, 50.0, attitude)
    sensor = mitsuba_sensor(cam, pose, tscene)
    col, row = np.meshgrid(np.arange(cam.width_px), np.arange(cam.height_px))
    u = ((col + 0.5) / cam.width_px).ravel().astype(np.float32)
    v = ((row + 0.5) / cam.height_px).ravel().astype(np.float32)
    if is_jit_variant():
        ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(u, v), mi.Point2f(0.5, 0.5))
        d_mi = np.stack([np.asarray(ray.d[i]) for i in range(3)], -1)
        o_mi = np.stack([np.asarray(ray.o[i]) for i in range(3)], -1)
    else:  # scalar variants sample one ray per call
        rays = [sensor.sample_ray(0.0, 0.5, mi.Point2f(float(a), float(b)),
                                  mi.Point2f(0.5, 0.5))[0] for a, b in zip(u, v, strict=True)]
        d_mi = np.array([[r.d[0], r.d[1], r.d[2]] for r in rays])
        o_mi = np.array([[r.o[0], r.o[1], r.o[2]] for r in rays])
    ours = pixel_directions(cam, pose).reshape(-1, 3)
    np.testing.assert_allclose(d_mi, ours, atol=2e-6)
    # Mitsuba starts rays on the near plane, on the same line through the camera centre
    back = o_mi - pose.position
    np.testing.assert_allclose(np.cross(back, ours), 0.0, atol=1e-5)


def test_flat_plane_radiance_and_dn_match_lambert_closed_form(variant):
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.sensor_model import SensorModel

    albedo, irradiance, el = 0.3, 586.2, 35.0
    tscene = build_scene(flat_terrain(), Sun(el, 210.0, irradiance), Surface(albedo=albedo))
    cam = CameraModel.from_fov(FOV_DEG, 64)
    sensor = SensorModel(exposure_s=0.02, gain_dn=5000.0)
    frame = render_frame(tscene, cam, Pose(0, 0, 60.0), sensor, RenderSettings(spp=4))
    expected = albedo * irradiance * np.sin(np.radians(el)) / np.pi
    assert frame.valid.all()
    np.testing.assert_allclose(frame.radiance, expected, rtol=2e-6)
    assert np.all(frame.dn == np.rint(0.02 * 5000.0 * expected))
    np.testing.assert_allclose(frame.incidence_deg, 90.0 - el, atol=1e-3)
    assert not frame.shadow.any()


def test_path_integrator_on_a_plane_equals_closed_form(variant):
    from landsight.renderers.camera import RenderSettings, render_radiance
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    tscene = build_scene(flat_terrain(), Sun(20.0, 90.0, 100.0), Surface(albedo=0.5))
    img = render_radiance(tscene, CameraModel.from_fov(FOV_DEG, 32), Pose(0, 0, 60.0),
                          RenderSettings(spp=2, integrator="path", max_depth=4))
    np.testing.assert_allclose(img, 0.5 * 100.0 * np.sin(np.radians(20.0)) / np.pi, rtol=2e-6)


@pytest.mark.parametrize("height_m", [7.5, 123.0])
def test_range_on_flat_plane_is_h_over_cos_theta(variant, height_m):
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    tscene = build_scene(flat_terrain(256, 1.0, z_m=2.0), Sun(30.0, 0.0))
    w, h = 96, 64
    cam = CameraModel.from_fov(FOV_DEG, w, h)
    cx, cy = 1.5, -4.0
    gt = trace_ground_truth(tscene, cam, Pose(cx, cy, 2.0 + height_m))
    tr, tu = tangents(w, h, FOV_DEG)
    cos_theta = 1.0 / np.sqrt(1.0 + tr**2 + tu**2)
    assert gt.valid.all()
    assert np.abs(gt.range_m - height_m / cos_theta).max() < 1e-3
    np.testing.assert_allclose(gt.position_m[..., 0], cx + height_m * tr, atol=1e-3)
    np.testing.assert_allclose(gt.position_m[..., 1], cy + height_m * tu, atol=1e-3)
    np.testing.assert_allclose(gt.position_m[..., 2], 2.0, atol=1e-4)
    np.testing.assert_allclose(gt.normal, np.broadcast_to([0, 0, 1], gt.normal.shape), atol=1e-6)


def test_rolled_and_pitched_boresight_hits_h_tan_theta(variant):
    """Paper eqs. 2-3: a sensor tilted by theta at height h looks at h tan(theta)."""
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    tscene = build_scene(flat_terrain(256), Sun(30.0, 0.0))
    cam = CameraModel.from_fov(20.0, 33)  # odd size: the centre pixel is the boresight
    h = 40.0
    for att, axis, angle in ((Attitude(roll_deg=25.0), 0, 25.0), (Attitude(pitch_deg=-15.0), 1,
                                                                  -15.0)):
        gt = trace_ground_truth(tscene, cam, Pose(0.0, 0.0, h, att))
        centre = gt.position_m[16, 16]
        assert centre[axis] == pytest.approx(h * np.tan(np.radians(angle)), abs=1e-3)
        assert centre[1 - axis] == pytest.approx(0.0, abs=1e-3)
        assert gt.range_m[16, 16] == pytest.approx(h / np.cos(np.radians(angle)), abs=1e-3)


def test_yaw_turns_image_counter_clockwise(variant):
    """Yaw +90 deg: image right becomes north, so the right image edge sees +y."""
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    tscene = build_scene(flat_terrain(128), Sun(30.0, 0.0))
    gt = trace_ground_truth(tscene, CameraModel.from_fov(40.0, 9), Pose(0, 0, 30.0,
                                                                       Attitude(yaw_deg=90.0)))
    right_edge, top_edge = gt.position_m[4, 8], gt.position_m[0, 4]
    assert right_edge[1] > 5 and abs(right_edge[0]) < 1e-3
    assert top_edge[0] < -5 and abs(top_edge[1]) < 1e-3


def test_labels_come_from_the_hit_cell(variant):
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    n, cell = 64, 1.0
    grid = GeoGrid.centered(n, n, cell)
    labels = (np.arange(n)[:, None] // 8 * 8 + np.arange(n)[None, :] // 8).astype(np.int32)
    terrain = Terrain(np.zeros((n, n), np.float32), grid, labels=labels)
    cam = CameraModel.from_fov(FOV_DEG, 40)
    gt = trace_ground_truth(build_scene(terrain, Sun(40.0, 0.0)), cam, Pose(0.3, 0.2, 30.0))
    tr, tu = tangents(40, 40, FOV_DEG)
    x, y = 0.3 + 30.0 * tr, 0.2 + 30.0 * tu
    row = np.floor((n / 2 * cell - y) / cell).astype(int)
    col = np.floor((x + n / 2 * cell) / cell).astype(int)
    # stay clear of cell edges, where float rounding may pick the neighbour
    clear = (np.abs((x / cell) % 1 - 0.5) < 0.45) & (np.abs((y / cell) % 1 - 0.5) < 0.45)
    assert clear.mean() > 0.8
    assert np.array_equal(gt.label[clear], labels[row, col][clear])


def test_missed_pixels_are_invalid_with_nan_geometry(variant):
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    tscene = build_scene(flat_terrain(16), Sun(30.0, 0.0))
    cam = CameraModel.from_fov(FOV_DEG, 32)
    gt = trace_ground_truth(tscene, cam, Pose(0, 0, 30.0))  # footprint 44 m > 16 m terrain
    tr, tu = tangents(32, 32, FOV_DEG)
    inside = (np.abs(30 * tr) < 7.5) & (np.abs(30 * tu) < 7.5)
    outside = (np.abs(30 * tr) > 8.5) | (np.abs(30 * tu) > 8.5)
    assert gt.valid[inside].all() and not gt.valid[outside].any()
    assert np.isnan(gt.range_m[~gt.valid]).all() and np.isnan(gt.position_m[~gt.valid]).all()
    assert (gt.label[~gt.valid] == -1).all() and not gt.shadow[~gt.valid].any()


def step_terrain(height_m: float, n: int = 256, cell_m: float = 0.25, top_rows: int = 100):
    z = np.zeros((n, n), np.float32)
    z[:top_rows] = height_m
    grid = GeoGrid.centered(n, n, cell_m)
    y_top = grid.y_centers_m[top_rows - 1]  # last high row of cell centres: the edge
    return Terrain(z, grid, name="step"), float(y_top)


def step_profile_hit(origin, dirs, h, y_top, cell):
    """First hit of rays with the step's exact profile z(y) (flat - ramp over one cell - flat)."""
    oy, oz = origin[1], origin[2]
    dy, dz = dirs[..., 1], dirs[..., 2]
    y_foot = y_top - cell
    t_ground = (0.0 - oz) / dz
    t_top = (h - oz) / dz
    slope = h / cell  # ramp z = slope (y - y_foot)
    t_ramp = (slope * (oy - y_foot) - oz) / (dz - slope * dy)
    cands = []
    for t, lo, hi in ((t_top, y_top, np.inf), (t_ramp, y_foot, y_top), (t_ground, -np.inf,
                                                                         y_foot)):
        y = oy + t * dy
        ok = (t > 0) & (y >= lo) & (y <= hi)
        cands.append(np.where(ok, t, np.inf))
    t = np.min(cands, axis=0)
    return oy + t * dy


@pytest.mark.parametrize("elevation_deg", [10.0, 30.0, 60.0])
def test_step_shadow_matches_closed_form_shadow_length(variant, elevation_deg):
    from landsight.renderers.intrinsics import CameraModel, pixel_directions
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    h, cell = 4.0, 0.25
    terrain, y_top = step_terrain(h, cell_m=cell)
    tscene = build_scene(terrain, Sun(elevation_deg, 0.0))  # sun in the north, over the step
    cam = CameraModel.from_fov(FOV_DEG, 96)
    pose = Pose(0.0, -5.0, 40.0)
    gt = trace_ground_truth(tscene, cam, pose)
    y_hit = step_profile_hit(pose.position, pixel_directions(cam, pose), h, y_top, cell)
    truth = (y_hit < y_top) & (y_hit > y_top - h / np.tan(np.radians(elevation_deg)))
    agree = (gt.shadow == truth)[gt.valid].mean()
    assert gt.valid.mean() > 0.9
    assert 0.05 < truth.mean() < 0.95  # the test would be empty otherwise
    assert agree >= 0.99


def test_same_seed_same_pixels_single_thread(variant):
    import drjit as dr

    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    rng = np.random.default_rng(3)
    n = 64
    terrain = Terrain(rng.normal(0, 0.3, (n, n)).astype(np.float32), GeoGrid.centered(n, n, 0.5))
    tscene = build_scene(terrain, Sun(25.0, 300.0))
    cam, pose = CameraModel.from_fov(FOV_DEG, 48), Pose(0, 0, 18.0)
    before = dr.thread_count()
    try:
        dr.set_thread_count(1)
        a = render_frame(tscene, cam, pose, settings=RenderSettings(spp=4, seed=7))
        b = render_frame(tscene, cam, pose, settings=RenderSettings(spp=4, seed=7))
        c = render_frame(tscene, cam, pose, settings=RenderSettings(spp=4, seed=8))
    finally:
        dr.set_thread_count(before)
    assert a.radiance.tobytes() == b.radiance.tobytes()
    assert a == b
    assert a.radiance.tobytes() != c.radiance.tobytes()  # the seed does drive the sampler
    # ground truth does not depend on the sampler
    assert a.range_m.tobytes() == c.range_m.tobytes()


def test_render_settings_reject_bad_values():
    from landsight.renderers.camera import RenderSettings

    for kwargs in ({"spp": 0}, {"seed": -1}, {"integrator": "volpath"}, {"max_depth": 0}):
        with pytest.raises(InputError):
            RenderSettings(**kwargs)


def test_nadir_altitude_for_footprint():
    from landsight.renderers.intrinsics import CameraModel, nadir_altitude_for_footprint

    cam = CameraModel.from_fov(90.0, 100, 50)
    # narrower axis: half-angle atan(tan(45 deg) / 2)
    assert nadir_altitude_for_footprint(cam, 100.0) == pytest.approx(100.0)


def test_fused_jit_ground_truth_matches_the_numpy_path(variant):
    """Two independent implementations of the ground-truth rays agree."""
    from landsight.renderers.backend import is_jit_variant
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth

    if not is_jit_variant():
        pytest.skip("scalar variant: only the numpy path exists")
    rng = np.random.default_rng(5)
    n = 96
    z = rng.normal(0, 0.2, (n, n)).astype(np.float32)
    z[40:50, 30:44] += 2.5  # a boulder with walls and a cast shadow
    labels = np.zeros((n, n), np.int32)
    labels[40:50, 30:44] = 1_000_000
    terrain = Terrain(z, GeoGrid.centered(n, n, 0.5, 500.0, -200.0), labels=labels)
    tscene = build_scene(terrain, Sun(15.0, 230.0))
    cam = CameraModel.from_fov(FOV_DEG, 64, 48)
    pose = Pose(502.0, -199.0, 30.0, Attitude(8.0, -5.0, 20.0))
    a = trace_ground_truth(tscene, cam, pose, method="jit")
    b = trace_ground_truth(tscene, cam, pose, method="numpy")
    assert np.array_equal(a.valid, b.valid) and a.valid.mean() > 0.8 and a.shadow.any()
    v = a.valid
    np.testing.assert_allclose(a.range_m[v], b.range_m[v], atol=1e-3)
    np.testing.assert_allclose(a.position_m[v], b.position_m[v], atol=1e-3)
    np.testing.assert_allclose(a.normal[v], b.normal[v], atol=1e-5)
    np.testing.assert_allclose(a.incidence_deg[v], b.incidence_deg[v], atol=1e-3)
    assert (a.shadow == b.shadow)[v].mean() >= 0.999
    assert (a.label == b.label)[v].mean() >= 0.999 and (a.label == 1_000_000).any()
