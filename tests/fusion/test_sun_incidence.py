"""The sun-aware camera certainty sees the local slope: incidence from the measured elevation.

Closed forms: the slope, aspect and incidence of tilted planes; a paraboloid bowl (a
crater) whose 3x3 plane-fit gradient is exact; and a study sample on cratered terrain.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from landsight.fusion.certainty import (
    certainty_factor,
    load_certainty_rules,
    local_incidence_deg,
    slope_aspect_deg,
    surface_gradient,
)
from landsight.fusion.multisensor import fuse_sensors
from landsight.fusion.sensors import SensorMapInput
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose

GRID = GeoGrid.centered(41, 41, 0.5)
ALT = 100.0
# A 20 deg sun: SUN HIGH and LOW 0.5 each, flat-ground incidence 70 deg. Under a 10 deg
# sun the shipped camera_sun rules give LOW (0.1) whatever the incidence (docs/method.md
# section 6), so no slope could change the camera certainty there.
SUN_EL, SUN_AZ = 20.0, 135.0
FLAT_BETA = 0.55  # (1.0 * 0.25 * 0.5 + 0.1 * 0.25 * 0.5) / (0.25 * 0.5 + 0.25 * 0.5)


def sun_vector(el_deg: float, az_deg: float) -> np.ndarray:
    """Unit vector toward the sun in world ENU (landsight.scenes.sun)."""
    el, az = np.radians(el_deg), np.radians(az_deg)
    return np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])


def angle_to_sun_deg(dzdx, dzdy, el_deg: float, az_deg: float) -> np.ndarray:
    """Angle between the upward normal (-dz/dx, -dz/dy, 1) and the sun, by a dot product."""
    n = np.stack(np.broadcast_arrays(-np.asarray(dzdx, float), -np.asarray(dzdy, float),
                                     np.ones_like(np.asarray(dzdx, float))), axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(n @ sun_vector(el_deg, az_deg), -1, 1)))


def camera(grid=GRID, context=None, unknown=None):
    unknown = np.zeros(grid.shape, bool) if unknown is None else unknown
    ctx = {"sun_elevation_deg": SUN_EL, "sun_azimuth_deg": SUN_AZ} if context is None \
        else context
    return SensorMapInput("camera", HazardMap(np.full(grid.shape, 255.0), unknown, grid,
                                              "camera"),
                          Pose(0.0, 0.0, ALT), altitude_m=ALT, certainty_rules="camera_sun",
                          context=ctx)


def ground(name, elevation_m, grid=GRID):
    layers = {} if elevation_m is None else {"elevation_m": elevation_m}
    return SensorMapInput(name, HazardMap(np.full(grid.shape, 200.0),
                                          np.zeros(grid.shape, bool), grid, name,
                                          layers=layers), Pose(0.0, 0.0, ALT), altitude_m=ALT)


def bowl(grid=GRID, radius_m=8.0, depth_m=2.0) -> np.ndarray:
    """A paraboloid crater centred on (0, 0), level ground around it."""
    x, y = grid.meshgrid()
    r2 = x ** 2 + y ** 2
    return np.where(r2 < radius_m ** 2, depth_m * (r2 / radius_m ** 2 - 1.0), 0.0)


@pytest.mark.parametrize("a, b", [(0.3, 0.0), (0.0, -0.5), (-0.2, 0.4), (0.0, 0.0)])
def test_plane_gradient_slope_and_aspect_closed_form(a, b):
    # z = a x + b y: rises east by a, north by b (y grows up the rows, row 0 north)
    x, y = GRID.meshgrid()
    gx, gy = surface_gradient(a * x + b * y + 7.0, GRID.cell_size_m)
    inner = (slice(1, -1), slice(1, -1))
    np.testing.assert_allclose(gx[inner], a, atol=1e-9)
    np.testing.assert_allclose(gy[inner], b, atol=1e-9)
    assert np.isnan(gx[0]).all() and np.isnan(gy[:, -1]).all()  # no 3x3 on the border
    slope, aspect = slope_aspect_deg(gx[inner], gy[inner])
    np.testing.assert_allclose(slope, np.degrees(np.arctan(np.hypot(a, b))), atol=1e-9)
    if a or b:  # faces downhill: (east, north) = (-a, -b), clockwise from north
        np.testing.assert_allclose(aspect, np.degrees(np.arctan2(-a, -b)) % 360, atol=1e-9)
    else:
        assert (aspect == 0).all()


def test_aspect_compass_directions():
    # a slope rising toward the east faces west, rising toward the north faces south
    assert slope_aspect_deg(1.0, 0.0)[1] == pytest.approx(270.0)
    assert slope_aspect_deg(0.0, 1.0)[1] == pytest.approx(180.0)
    assert slope_aspect_deg(-1.0, 0.0)[1] == pytest.approx(90.0)
    assert slope_aspect_deg(0.0, -1.0) == pytest.approx((45.0, 0.0))


@pytest.mark.parametrize("el, az", [(20.0, 135.0), (5.0, 300.0), (60.0, 0.0)])
@pytest.mark.parametrize("toward", [True, False])
def test_incidence_is_the_angle_between_normal_and_sun(el, az, toward):
    # a 25 deg plane tilted toward the sun (its aspect the sun's azimuth) or away from it
    g = np.tan(np.radians(25.0))
    facing = az if toward else az + 180.0
    a, b = -g * np.sin(np.radians(facing)), -g * np.cos(np.radians(facing))
    x, y = GRID.meshgrid()
    slope, aspect = slope_aspect_deg(*surface_gradient(a * x + b * y, GRID.cell_size_m))
    inc = local_incidence_deg(slope[1:-1, 1:-1], aspect[1:-1, 1:-1], el, az)
    np.testing.assert_allclose(inc, angle_to_sun_deg(a, b, el, az), atol=1e-6)
    # and in words: tilted toward the sun by 25 deg, the sun is 25 deg closer to the normal
    np.testing.assert_allclose(inc, 90.0 - el + (-25.0 if toward else 25.0), atol=1e-6)


def test_crater_under_a_low_sun_lowers_the_camera_on_the_wall_facing_away():
    z = bowl()
    fm = fuse_sensors([camera(), ground("lidar", z)])
    beta = fm.betas[0]
    # the paraboloid's central differences are exact: cells whose 3x3 lies in the bowl
    # get the closed-form incidence of its normal, (dz/dx, dz/dy) = 2 D (x, y) / R^2
    x, y = GRID.meshgrid()
    h = GRID.cell_size_m
    inside = np.hypot(np.abs(x) + h, np.abs(y) + h) < 8.0
    inc = angle_to_sun_deg(2 * 2.0 * x / 64.0, 2 * 2.0 * y / 64.0, SUN_EL, SUN_AZ)
    rules = load_certainty_rules("camera_sun")
    expected = certainty_factor(rules, {"altitude_m": ALT, "sun_elevation_deg": SUN_EL,
                                        "incidence_deg": inc[inside]})
    np.testing.assert_allclose(beta[inside], expected, rtol=1e-5)
    # the sun is in the south-east: the south-east wall faces away (north-west) from it
    away = beta[GRID.rc_of(4.24, -4.24)]
    lit = beta[GRID.rc_of(-4.24, 4.24)]
    assert away == pytest.approx(0.1) and lit == pytest.approx(FLAT_BETA)
    assert beta[0, 0] == pytest.approx(FLAT_BETA)  # level ground, as without a slope
    # about 8 % of the grid is on the wall with beta 0.1, 0.45 below the rest: a std of
    # at least 0.45 sqrt(0.08 * 0.92) ~ 0.12; a tenth of the 0.45 step is the threshold
    assert beta.std() > 0.045
    assert beta.max() == pytest.approx(FLAT_BETA)  # facing the sun: never above level
    assert fm.metadata["incidence_source"] == "lidar elevation"
    share = fm.metadata["incidence_share"]
    assert share == pytest.approx({"lidar elevation": 39 ** 2 / 41 ** 2,
                                   "flat ground": 1 - 39 ** 2 / 41 ** 2})
    # the fused certainty carries it: B = (beta_camera + beta_lidar) / 2
    np.testing.assert_allclose(fm.certainty, (beta + fm.betas[1]) / 2, rtol=1e-6)


def test_level_elevation_gives_one_camera_certainty():
    fm = fuse_sensors([camera(), ground("lidar", np.full(GRID.shape, -3.0))])
    np.testing.assert_allclose(fm.betas[0], FLAT_BETA, rtol=1e-6)
    assert np.ptp(fm.betas[0]) < 1e-6  # one value (a slope of 0 is 70 deg up to round-off)
    assert fm.metadata["incidence_source"] == "lidar elevation"


def test_flat_ground_where_no_slope_is_known():
    z = bowl()
    # no ground sensor with an elevation, or no sun azimuth: flat ground everywhere
    for sensors in ([camera(), ground("lidar", None)],
                    [camera(context={"sun_elevation_deg": SUN_EL}), ground("lidar", z)]):
        fm = fuse_sensors(sensors)
        np.testing.assert_allclose(fm.betas[0], FLAT_BETA, rtol=1e-6)
        assert fm.metadata["incidence_source"] == "flat ground"
        assert fm.metadata["incidence_share"]["flat ground"] == 1.0
    # unknown elevation in one cell on the wall facing away: its 8 neighbours lose their
    # plane fit (flat ground); the cell itself keeps its slope, from the neighbours
    r, c = GRID.rc_of(4.24, -4.24)
    holed = z.copy()
    holed[r, c] = np.nan
    fm = fuse_sensors([camera(), ground("lidar", holed)])
    beta = fm.betas[0]
    assert beta[r, c] == pytest.approx(0.1)
    assert beta[r - 1:r + 2, c - 1:c + 2].sum() == pytest.approx(0.1 + 8 * FLAT_BETA)
    assert beta[r, c + 2] == pytest.approx(0.1)
    assert fm.metadata["incidence_share"]["flat ground"] == pytest.approx(
        1 - (39 ** 2 - 8) / 41 ** 2)
    # the paper's rules take no incidence: nothing is recorded
    plain = fuse_sensors([SensorMapInput("camera", camera().hazard, Pose(0, 0, ALT),
                                         altitude_m=ALT), ground("lidar", z)])
    assert "incidence_source" not in plain.metadata


def test_finest_sensor_first_then_the_next():
    # lidar 0.5 m cells over the middle, radar 2 m cells over everything, tilted
    # differently: inside the lidar's interior its slope counts, the radar's elsewhere
    lidar_grid = GeoGrid.centered(12, 12, 0.5)
    radar_grid = GeoGrid.centered(10, 10, 2.0)
    lx, ly = lidar_grid.meshgrid()
    rx, ry = radar_grid.meshgrid()
    lidar = ground("lidar", 0.4 * lx, lidar_grid)  # rises east: faces west, away
    radar = ground("radar", -0.4 * rx, radar_grid)  # rises west: faces east, toward
    fm = fuse_sensors([camera(radar_grid), radar, lidar], cell_size_m=0.5)
    g = fm.grid
    inc_away = angle_to_sun_deg(0.4, 0.0, SUN_EL, SUN_AZ)
    rules = load_certainty_rules("camera_sun")
    low = certainty_factor(rules, {"altitude_m": ALT, "sun_elevation_deg": SUN_EL,
                                   "incidence_deg": np.array([inc_away])})[0]
    assert low < FLAT_BETA - 0.1
    assert fm.betas[0][g.rc_of(0.1, 0.1)] == pytest.approx(low)  # the lidar's slope
    assert fm.betas[0][g.rc_of(6.0, 6.0)] == pytest.approx(FLAT_BETA)  # the radar's
    assert fm.metadata["incidence_source"] == "lidar elevation"
    share = fm.metadata["incidence_share"]
    assert list(share) == ["lidar elevation", "radar elevation", "flat ground"]
    assert share["lidar elevation"] == pytest.approx(10 ** 2 / 40 ** 2)
    # the radar's border ring (2 m wide on the 0.5 m common grid) is flat ground
    assert share["flat ground"] == pytest.approx(1 - 32 ** 2 / 40 ** 2)


def test_study_sample_on_craters_camera_certainty_varies_in_the_frame(tmp_path, variant,
                                                                      tiny_study):
    """The issue's acceptance test: a full sample, sun-aware rules, craters, a low sun."""
    from landsight.core.exr import read_exr
    from landsight.studies.config.study import parse_study
    from landsight.studies.experiment.runner import run_study_inline

    doc = tomllib.loads(tiny_study(name="sun-slopes", sweep=""))
    doc["terrain"]["kind"] = "craters"
    # the tiny lidar's default field of view spans 2 m of the 30 m frame: widen it to
    # the camera's so that its elevation covers the frame
    doc["sensors"]["lidar"]["fov_deg"] = doc["sensors"]["camera"]["fov_deg"]
    doc.update(suite=["camera", "lidar"], rules={"certainty": "sun-aware"},
               sun={"elevation_deg": SUN_EL})
    run_study_inline(parse_study(doc), tmp_path / "o", threads=1)
    sdir = next((tmp_path / "o" / "samples").iterdir())
    ch, meta = read_exr(sdir / "fused.exr")
    assert {"H", "B", "unknown", "landable", "resolved", "B.camera", "B.lidar"} == set(ch)
    # cells the camera saw: beta_camera > 0 (at this sun some rule always fires, >= 0.1)
    seen = (ch["unknown"] < 0.5) & (ch["B.camera"] > 0)
    assert seen.sum() > 100
    b = ch["B.camera"][seen]
    assert b.std() > 0.0 and len(np.unique(b)) > 1
    assert b.max() == pytest.approx(FLAT_BETA, rel=1e-5)  # lowered where facing away only
    assert meta["metadata"]["incidence_source"] == "lidar elevation"
    assert meta["metadata"]["incidence_share"]["lidar elevation"] > 0.9
