"""Lidar model against closed-form geometry on flat, tilted and stepped terrain."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.hazard.elevation_map import elevation_from_scan, grid_points
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Mount, Pose
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain

IDEAL = {"noise_m": 0.0, "range_resolution_m": 0.0}


def _scene(z_of_xy, n: int, cell: float, surface=None):
    from landsight.renderers.scene import build_scene

    g = GeoGrid.centered(n, n, cell)
    x, y = g.meshgrid()
    return build_scene(Terrain(np.asarray(z_of_xy(x, y), np.float32), g), surface=surface)


def _flat(n=64, cell=0.5, surface=None):
    return _scene(lambda x, y: np.zeros_like(x), n, cell, surface)


def _beam_angles(rows, cols, fov_x_deg, fov_y_deg):
    """Flash beam centres equally spaced in angle over the FOV (row 0 = top = +y)."""
    ax = np.radians(fov_x_deg) * ((np.arange(cols) + 0.5) / cols - 0.5)
    ay = np.radians(fov_y_deg) * (0.5 - (np.arange(rows) + 0.5) / rows)
    return np.meshgrid(ax, ay)


def _off_nadir(ax, ay):
    """Angle from nadir of the nadir-sensor direction (tan ax, tan ay, -1)."""
    return np.arccos(1.0 / np.sqrt(1.0 + np.tan(ax) ** 2 + np.tan(ay) ** 2))


def test_flat_plane_range_is_h_over_cos_theta(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    h = 100.0
    ts = _flat()
    m = LidarModel(rows=32, cols=32, range_mode="mean", **IDEAL)
    scan = scan_lidar(ts, Pose(0.0, 0.0, h), m)
    fx, fy = np.degrees(32e-3), np.degrees(32e-3)  # default FOV: beams x 1 mrad
    ax, ay = _beam_angles(32, 32, fx, fy)
    theta = _off_nadir(ax, ay)
    assert scan.valid.all()
    np.testing.assert_allclose(scan.range_m, h / np.cos(theta), atol=1e-3)
    np.testing.assert_allclose(scan.x_m, h * np.tan(ax), atol=1e-3)
    np.testing.assert_allclose(scan.y_m, h * np.tan(ay), atol=1e-3)
    np.testing.assert_allclose(scan.z_m, 0.0, atol=1e-3)
    # intensity = albedo cos(incidence) / R^2 (default albedo 0.25)
    np.testing.assert_allclose(scan.intensity, 0.25 * np.cos(theta) / (h / np.cos(theta)) ** 2,
                               rtol=1e-3)
    # first / last lie within the footprint's nearest / farthest ranges
    half = 0.5e-3
    first = scan_lidar(ts, Pose(0.0, 0.0, h), LidarModel(rows=32, cols=32, **IDEAL)).range_m
    last = scan_lidar(ts, Pose(0.0, 0.0, h),
                      LidarModel(rows=32, cols=32, range_mode="last", **IDEAL)).range_m
    assert np.all(first <= h / np.cos(theta) + 1e-4)
    assert np.all(first >= h / np.cos(np.maximum(theta - half, 0.0)) - 1e-4)
    assert np.all(last >= h / np.cos(theta) - 1e-4)
    assert np.all(last <= h / np.cos(theta + half) + 1e-4)
    assert np.all(last - first > 0)
    # a single sub-ray is the beam axis itself
    thin = scan_lidar(ts, Pose(0.0, 0.0, h), LidarModel(rows=32, cols=32, subrays=1, **IDEAL))
    np.testing.assert_allclose(thin.range_m, h / np.cos(theta), atol=1e-3)


def test_range_noise_and_quantisation(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    h = 50.0
    ts = _flat()
    ax, ay = _beam_angles(48, 48, 5.0, 5.0)
    truth = h / np.cos(_off_nadir(ax, ay))
    m = LidarModel(rows=48, cols=48, fov_x_deg=5.0, fov_y_deg=5.0, range_mode="mean",
                   noise_m=0.05, range_resolution_m=0.0)
    res = scan_lidar(ts, Pose(0.0, 0.0, h), m, seed=7).range_m - truth
    n = res.size
    assert abs(res.mean()) < 4 * 0.05 / np.sqrt(n)
    assert res.std() == pytest.approx(0.05, rel=4 / np.sqrt(2 * n))
    # range-proportional term: sigma = 0.01 + 0.001 R
    m2 = LidarModel(rows=48, cols=48, fov_x_deg=5.0, fov_y_deg=5.0, range_mode="mean",
                    noise_m=0.01, noise_range_frac=1e-3, range_resolution_m=0.0)
    res2 = scan_lidar(ts, Pose(0.0, 0.0, h), m2, seed=7).range_m - truth
    assert res2.std() == pytest.approx(0.01 + 1e-3 * truth.mean(), rel=4 / np.sqrt(2 * n))
    q = LidarModel(rows=48, cols=48, fov_x_deg=5.0, fov_y_deg=5.0, range_mode="mean",
                   noise_m=0.0, range_resolution_m=0.25)
    rq = scan_lidar(ts, Pose(0.0, 0.0, h), q).range_m
    np.testing.assert_allclose(rq / 0.25, np.round(rq / 0.25), atol=1e-4)
    assert np.all(np.abs(rq - truth) <= 0.125 + 1e-4)


@pytest.mark.parametrize(("slope_deg", "along", "attitude"),
                         [(20.0, "x", Attitude()), (12.0, "y", Attitude(4.0, -3.0, 30.0))])
def test_tilted_plane_slope_recovered(variant, slope_deg, along, attitude):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    k = np.tan(np.radians(slope_deg))
    ts = _scene(lambda x, y: k * (x if along == "x" else y), 128, 0.5)
    m = LidarModel(rows=64, cols=64, fov_x_deg=12.0, fov_y_deg=12.0)  # default noise 5 cm
    scan = scan_lidar(ts, Pose(0.0, 0.0, 100.0, attitude), m, seed=3)
    assert scan.valid.all()
    emap = elevation_from_scan(scan, cell_size_m=1.0)
    xc, yc = emap.grid.meshgrid()
    known = emap.known & (emap.count >= 2)
    a = np.column_stack([xc[known], yc[known], np.ones(known.sum())])
    (px, py, _), *_ = np.linalg.lstsq(a, emap.elevation_m[known].astype(np.float64), rcond=None)
    assert np.degrees(np.arctan(np.hypot(px, py))) == pytest.approx(slope_deg, abs=0.1)


def test_divergence_smears_a_step_edge_over_the_footprint(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    h, step, div_mrad = 100.0, 0.5, 20.0
    ts = _scene(lambda x, y: np.where(x > 0, step, 0.0), 160, 0.05)
    n = 601
    ground_x = np.linspace(-3.0, 3.0, n)  # beam centres every 1 cm on the ground
    tan_r = (ground_x / h)[None, :]
    tangents = (tan_r, np.zeros_like(tan_r))
    # the custom pattern replaces the model's beam grid
    kw = dict(rows=1, cols=1, divergence_mrad=div_mrad, subrays=256, **IDEAL)
    first = scan_lidar(ts, Pose(0, 0, h), LidarModel(**kw), beam_tangents=tangents)
    last = scan_lidar(ts, Pose(0, 0, h), LidarModel(range_mode="last", **kw),
                      beam_tangents=tangents)
    mean = scan_lidar(ts, Pose(0, 0, h), LidarModel(range_mode="mean", **kw),
                      beam_tangents=tangents)
    assert first.shape == (1, n) and first.model["pattern"] == "custom"
    assert first.valid.all() and last.valid.all()
    mixed = (last.range_m - first.range_m)[0] > 0.5 * step
    xs = ground_x[mixed]
    span = xs.max() - xs.min()
    r_mid = h - 0.5 * step
    width = 2 * r_mid * np.tan(0.5 * div_mrad * 1e-3)  # 2 R tan(divergence / 2)
    assert span == pytest.approx(width, rel=0.05)
    # contiguous and centred on the edge
    assert mixed.sum() == pytest.approx(span / 0.01 + 1, abs=1)
    assert abs(0.5 * (xs.max() + xs.min())) < 0.1
    # footprint-mean ranges lie between the two levels only there (near the ends of the
    # mixed zone only the weak Gaussian tail touches the other level: within 2 cm)
    rm = mean.range_m[0]
    lower, upper = h * np.sqrt(1 + tan_r[0] ** 2), (h - step) * np.sqrt(1 + tan_r[0] ** 2)
    between = (rm < lower - 0.02) & (rm > upper + 0.02)
    assert between.sum() >= 0.5 * mixed.sum()
    assert not (between & ~mixed).any()
    # a narrow beam barely mixes
    narrow = scan_lidar(ts, Pose(0, 0, h), LidarModel(**dict(kw, divergence_mrad=1.0)),
                        beam_tangents=tangents)
    narrow_last = scan_lidar(ts, Pose(0, 0, h),
                             LidarModel(range_mode="last", **dict(kw, divergence_mrad=1.0)),
                             beam_tangents=tangents)
    n_mixed = ((narrow_last.range_m - narrow.range_m)[0] > 0.5 * step).sum()
    assert n_mixed <= (2 * h * np.tan(0.5e-3) + 0.05) / 0.01 + 2


def test_range_window_cuts_off(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _scene(lambda x, y: np.zeros_like(x), 64, 64.0)  # 4 km flat plane
    with pytest.warns(RuntimeWarning, match="no beam returned"):
        low = scan_lidar(ts, Pose(0, 0, 0.3), LidarModel(rows=8, cols=8))
    assert not low.valid.any()
    with pytest.warns(RuntimeWarning, match="no beam returned"):
        high = scan_lidar(ts, Pose(0, 0, 1600.0), LidarModel(rows=8, cols=8))
    assert not high.valid.any()
    # wide field of view at 1400 m: off-nadir beams pass 1500 m
    h, fov = 1400.0, 60.0
    m = LidarModel(rows=24, cols=24, fov_x_deg=fov, fov_y_deg=fov, **IDEAL)
    scan = scan_lidar(ts, Pose(0, 0, h), m)
    theta = _off_nadir(*_beam_angles(24, 24, fov, fov))
    near, far = h / np.cos(theta - 0.5e-3), h / np.cos(theta + 0.5e-3)
    assert scan.valid[far < 1500.0].all()
    assert not scan.valid[near > 1500.0].any()
    assert 0 < scan.valid.sum() < scan.valid.size
    assert scan.range_m[scan.valid].max() <= 1500.0


def test_grazing_incidence_dropout(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _scene(lambda x, y: np.zeros_like(x), 64, 16.0)  # 1 km flat plane
    h, roll = 10.0, 75.0
    m = LidarModel(rows=4, cols=40, fov_x_deg=20.0, fov_y_deg=2.0, max_incidence_deg=80.0,
                   **IDEAL)
    scan = scan_lidar(ts, Pose(0, 0, h, Attitude(roll_deg=roll)), m)
    # incidence on flat ground = angle from the vertical of the beam direction
    ax, ay = _beam_angles(4, 40, 20.0, 2.0)
    d_nadir = np.stack([np.tan(ax), np.tan(ay), -np.ones_like(ax)], axis=-1)
    d_nadir /= np.linalg.norm(d_nadir, axis=-1, keepdims=True)
    c, s = np.cos(np.radians(roll)), np.sin(np.radians(roll))
    dz = s * d_nadir[..., 0] + c * d_nadir[..., 2]  # roll about north tilts -z toward +x
    inc = np.degrees(np.arccos(-dz))
    margin = np.degrees(0.5e-3) + 1e-3
    assert scan.valid[inc < 80.0 - margin].all()
    assert not scan.valid[inc > 80.0 + margin].any()
    assert 0 < scan.valid.sum() < scan.valid.size


def test_seeded_determinism_and_attitude_jitter(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _flat()
    h = 60.0
    m = LidarModel(rows=16, cols=16, jitter_deg=0.5)
    a = scan_lidar(ts, Pose(0, 0, h), m, seed=11)
    b = scan_lidar(ts, Pose(0, 0, h), m, seed=11)
    c = scan_lidar(ts, Pose(0, 0, h), m, seed=12)
    for name in ("range_m", "valid", "x_m", "y_m", "z_m", "intensity"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.pose == b.pose and a.pose != c.pose
    assert not np.array_equal(a.range_m, c.range_m)
    assert a.metadata["nominal_pose"] == Pose(0, 0, h).to_dict()
    # jittered attitude: Gaussian draws with sigma 0.5 deg, so within 5 sigma
    att = a.pose.attitude
    for v in (att.roll_deg, att.pitch_deg, att.yaw_deg):
        assert 0 < abs(v) < 2.5
    # the ranges follow the jittered pose, not the nominal one
    ideal = scan_lidar(ts, Pose(0, 0, h), LidarModel(rows=16, cols=16, jitter_deg=0.5,
                                                     range_mode="mean", **IDEAL), seed=11)
    np.testing.assert_allclose(ideal.range_m, h / -ideal.directions[..., 2], atol=1e-3)


def test_mount_offset_and_tilt_follow_paper_eq_3(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _flat(n=64, cell=1.0)
    h, ox, tilt = 40.0, 2.0, 10.0
    mount = Mount(offset_x_m=ox, offset_y_m=-1.0, tilt=Attitude(roll_deg=tilt))
    scan = scan_lidar(ts, Pose(0, 0, h), LidarModel(rows=3, cols=3, **IDEAL), mount=mount)
    # centre beam on the boresight: o'_x = h tan(theta_x) + o_x, o'_y = o_y
    assert scan.x_m[1, 1] == pytest.approx(h * np.tan(np.radians(tilt)) + ox, abs=1e-3)
    assert scan.y_m[1, 1] == pytest.approx(-1.0, abs=1e-3)
    assert scan.metadata["spacecraft_pose"]["z_m"] == h


def test_albedo_map_scales_intensity(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    g = GeoGrid.centered(64, 64, 0.5)
    albedo = np.where(g.meshgrid()[0] < 0, 0.1, 0.4).astype(np.float32)
    ts = _flat(surface=Surface(albedo_map=albedo))
    scan = scan_lidar(ts, Pose(0, 0, 50.0), LidarModel(rows=8, cols=16, fov_x_deg=20,
                                                       fov_y_deg=5, **IDEAL))
    theta = _off_nadir(*_beam_angles(8, 16, 20.0, 5.0))
    base = np.cos(theta) / (50.0 / np.cos(theta)) ** 2
    west, east = scan.x_m < -1.0, scan.x_m > 1.0
    np.testing.assert_allclose(scan.intensity[west], 0.1 * base[west], rtol=1e-3)
    np.testing.assert_allclose(scan.intensity[east], 0.4 * base[east], rtol=1e-3)


def test_dem_holes_give_no_return(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar
    from landsight.renderers.scene import build_scene

    g = GeoGrid.centered(64, 64, 0.5)
    hole = np.zeros(g.shape, bool)
    hole[:, 40:] = True  # x > 4 m has no data
    ts = build_scene(Terrain(np.zeros(g.shape, np.float32), g, nodata_mask=hole))
    scan = scan_lidar(ts, Pose(0, 0, 50.0), LidarModel(rows=4, cols=40, fov_x_deg=20,
                                                       fov_y_deg=2, **IDEAL))
    ax, _ = _beam_angles(4, 40, 20.0, 2.0)
    ground_x = 50.0 * np.tan(ax)
    assert scan.valid[ground_x < 3.5].all()
    assert not scan.valid[ground_x > 4.5].any()


def test_no_ground_in_view_gives_all_unknown_map(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _flat()
    with pytest.warns(RuntimeWarning, match="no beam returned"):
        scan = scan_lidar(ts, Pose(0, 0, 50.0, Attitude(pitch_deg=120.0)),
                          LidarModel(rows=8, cols=8))
    assert not scan.valid.any()
    assert np.all(scan.range_m == 0)
    emap = grid_points(*scan.valid_points(), ts.terrain.grid)
    assert emap.unknown.all()


@pytest.mark.parametrize("bad", [
    {"divergence_mrad": 0.0}, {"divergence_mrad": -1.0}, {"rows": 0}, {"cols": 0},
    {"subrays": 0}, {"range_mode": "median"}, {"fov_x_deg": 0.0}, {"noise_m": -0.1},
    {"min_range_m": 10.0, "max_range_m": 5.0}, {"max_incidence_deg": 0.0},
    {"jitter_deg": -1.0}, {"rows": 2.5}, {"cols": 5000},
])
def test_bad_model_raises_input_error(bad):
    from landsight.renderers.lidar import LidarModel

    with pytest.raises(InputError) as err:
        LidarModel(**bad)
    assert err.value.field in bad


def test_default_field_of_view_must_stay_below_170_deg():
    from landsight.renderers.lidar import LidarModel

    # 3000 beams x 1 mrad = 171.9 deg
    with pytest.raises(InputError) as err:
        LidarModel(rows=8, cols=3000)
    assert err.value.field == "fov_x_deg"
    assert LidarModel(rows=8, cols=3000, fov_x_deg=30.0).field_of_view_deg[0] == 30.0


def test_bad_seed_and_pattern(variant):
    from landsight.renderers.lidar import LidarModel, scan_lidar

    ts = _flat(n=8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InputError, match="seed"):
            scan_lidar(ts, Pose(0, 0, 10.0), LidarModel(rows=2, cols=2), seed=-1)
        with pytest.raises(InputError, match="beam_tangents"):
            scan_lidar(ts, Pose(0, 0, 10.0), beam_tangents=(np.zeros((2, 2)), np.zeros(3)))
