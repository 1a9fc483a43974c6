"""Data transformation: eqs. 2-4 (nadir form) against the general full-pose form."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.fusion.alignment import (
    align,
    boresight_centroid,
    centroid_offset_nadir,
    common_centre_cells,
    common_grid,
    measured_ground_z,
    place_general,
    place_nadir,
)
from landsight.fusion.projection import image_footprint, place_image_map
from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.scenes.image_grid import ImageGrid
from landsight.scenes.pose import Attitude, Mount, Pose

H = 500.0  # spacecraft height above the ground plane z = 0


def _image_map(rows=16, cols=16, seed=0, sensor="camera", fov=40.0):
    v = np.random.default_rng(seed).uniform(0, 255, (rows, cols)).astype(np.float32)
    grid = ImageGrid(rows, cols, SensorIntrinsics(fov, rows, cols))
    return HazardMap(v, np.zeros((rows, cols), bool), grid, sensor=sensor)


def _camera(pose=None, mount=None, fov=40.0, hm=None, name="camera"):
    hm = hm if hm is not None else _image_map(sensor=name, fov=fov)
    rows, cols = hm.value.shape
    intrinsics = SensorIntrinsics(fov, rows, cols)
    hm = HazardMap(hm.value, hm.unknown, ImageGrid(rows, cols, intrinsics), sensor=hm.sensor)
    return SensorMapInput(name, hm, pose or Pose(10.0, 20.0, H), intrinsics,
                          mount or Mount(), altitude_m=H)


def test_eqs_2_3_closed_form():
    m = Mount(offset_x_m=1.2, offset_y_m=-0.7, tilt=Attitude(roll_deg=5.0, pitch_deg=-3.0))
    ox, oy = centroid_offset_nadir(1000.0, m)
    assert ox == pytest.approx(1000.0 * np.tan(np.radians(5.0)) + 1.2)
    assert oy == pytest.approx(1000.0 * np.tan(np.radians(-3.0)) - 0.7)


def test_eq4_literal_and_metric_centre_agree_for_equal_resolution():
    offs = [(3.0, -1.0), (5.0, 2.0), (-2.0, 0.5)]
    cx, cy = common_centre_cells(offs, [0.5, 0.5, 0.5])
    assert (cx, cy) == pytest.approx((6.0 / 3 / 0.5, 1.5 / 3 / 0.5))
    # mixed resolutions: each offset in its own map's cells
    cx, cy = common_centre_cells(offs, [1.0, 2.0, 4.0])
    assert cx == pytest.approx((3.0 / 1 + 5.0 / 2 - 2.0 / 4) / 3)
    with pytest.raises(InputError):
        common_centre_cells(offs, [1.0, 0.0, 1.0])


@pytest.mark.parametrize("tilt", [Attitude(roll_deg=7.0), Attitude(pitch_deg=-9.0)])
def test_general_centroid_equals_eqs_2_3_for_nadir_spacecraft(tilt):
    # Single-axis mount tilts: the boresight meets the ground at exactly h tan(theta) + o.
    mount = Mount(offset_x_m=2.0, offset_y_m=-1.5, tilt=tilt)
    s = _camera(mount=mount)
    ox, oy = centroid_offset_nadir(H, mount)
    assert boresight_centroid(s, 0.0) == pytest.approx((10.0 + ox, 20.0 + oy), abs=1e-9)


def test_general_form_equals_nadir_form_for_nadir_pose():
    s = _camera(mount=Mount(offset_x_m=3.0, offset_y_m=-2.0))
    a, b = place_nadir(s), place_general(s, 0.0)
    assert a.grid.shape == b.grid.shape
    assert a.grid.cell_size_m == pytest.approx(b.grid.cell_size_m)
    assert (a.grid.origin_x_m, a.grid.origin_y_m) == pytest.approx(
        (b.grid.origin_x_m, b.grid.origin_y_m), abs=1e-9)
    np.testing.assert_array_equal(a.value, b.value)
    assert not b.unknown.any()
    # whole transformation, three sensors of different fields of view
    sensors = [_camera(mount=Mount(offset_x_m=3.0)),
               _camera(fov=20.0, hm=_image_map(8, 8, 1, "lidar"), name="lidar"),
               _camera(fov=60.0, hm=_image_map(4, 4, 2, "radar"), name="radar")]
    ga = align(sensors, form="nadir")
    gb = align(sensors, form="general", grid=ga.grid)
    np.testing.assert_allclose(ga.centroids_m, gb.centroids_m, atol=1e-9)
    for ma, mb in zip(ga.maps, gb.maps, strict=True):
        np.testing.assert_array_equal(ma.unknown, mb.unknown)
        np.testing.assert_array_equal(ma.value, mb.value)


def test_nadir_form_is_off_by_h_tan_tilt_for_tilted_spacecraft():
    phi = 12.0
    rows = cols = 16
    v = np.full((rows, cols), 255.0, np.float32)
    v[7:9, 7:9] = 0.0  # an UNSAFE block around the boresight
    hm = HazardMap(v, np.zeros_like(v, bool), GeoGrid(0, 0, 1, rows, cols), sensor="camera")
    s = _camera(pose=Pose(10.0, 20.0, H, Attitude(roll_deg=phi)), hm=hm, fov=20.0)
    shift = H * np.tan(np.radians(phi))
    gx, gy = boresight_centroid(s, 0.0)
    nx, ny = place_nadir(s).grid.center_m
    assert gx - nx == pytest.approx(shift, rel=1e-9)
    assert gy == pytest.approx(ny, abs=1e-9)
    # The rock lands where the rays say in the general form, h tan(phi) east of the nadir form.
    g = place_general(s, 0.0, grid=GeoGrid.centered(400, 400, 0.5, 10.0 + shift / 2, 20.0))
    x, y = g.grid.meshgrid()
    rock = g.known & (g.value == 0.0)
    assert x[rock].mean() == pytest.approx(10.0 + shift, abs=1.0)
    n = place_nadir(s)
    xn, _ = n.grid.meshgrid()
    assert xn[n.value == 0.0].mean() == pytest.approx(10.0, abs=1e-6)


def test_place_image_map_matches_forward_ray_casting():
    rows, cols = 12, 10
    v = np.random.default_rng(5).uniform(0, 255, (rows, cols))
    intr = SensorIntrinsics(30.0, rows, cols)
    pose = Pose(-4.0, 7.0, 300.0, Attitude(roll_deg=6.0, pitch_deg=-4.0, yaw_deg=25.0))
    pitch = intr.tan_pitch(cols)
    # Fine target cells (pixels are ~5 m on the ground): a cell centre near a ray's ground
    # point lies in that ray's pixel.
    hm = place_image_map(v, np.zeros_like(v, bool), pose, intr, -2.0, cell_size_m=0.25)
    for r in range(rows):
        for c in range(cols):
            d = pose.directions((c + 0.5 - cols / 2) * pitch, (rows / 2 - r - 0.5) * pitch)
            t = (-2.0 - pose.z_m) / d[2]
            x, y = pose.x_m + t * d[0], pose.y_m + t * d[1]
            i, j = hm.grid.rc_of(x, y)
            assert not hm.unknown[i, j]
            assert hm.value[i, j] == pytest.approx(v[r, c], abs=1e-4)
    # Cells outside the footprint are UNKNOWN: known area = footprint quadrilateral area.
    q = image_footprint(pose, intr, -2.0, (rows, cols))
    area = 0.5 * abs(np.dot(q[:, 0], np.roll(q[:, 1], -1)) - np.dot(q[:, 1], np.roll(q[:, 0], -1)))
    assert hm.known.sum() * 0.25 ** 2 == pytest.approx(area, rel=0.01)


def test_area_placement_averages_known_pixels_only():
    v = np.array([[100.0, 200.0]])
    u = np.array([[False, True]])
    intr = SensorIntrinsics(20.0, 1, 2)
    pose = Pose(0.0, 0.0, 100.0)
    grid = GeoGrid.centered(1, 1, 100.0 * intr.tan_pitch(2) * 2, 0.0, 0.0)  # whole image
    hm = place_image_map(v, u, pose, intr, 0.0, grid=grid, method="area", supersample=4)
    assert hm.value[0, 0] == pytest.approx(100.0) and not hm.unknown[0, 0]
    hm = place_image_map(v, np.ones_like(u), pose, intr, 0.0, grid=grid, method="area")
    assert hm.unknown[0, 0]


def test_measured_ground_z_never_uses_truth():
    g = GeoGrid(0, 4, 1, 4, 4)
    elev = np.full((4, 4), -3.0)
    lidar = SensorMapInput("lidar", HazardMap(np.zeros((4, 4)), np.zeros((4, 4), bool), g,
                                              layers={"elevation_m": elev}),
                           Pose(0, 0, 500.0), altitude_m=510.0)
    cam = _camera()
    assert measured_ground_z([cam, lidar]) == pytest.approx(-3.0)
    # Without an elevation layer: the on-board altitude, pose.z - altitude.
    assert measured_ground_z([cam]) == pytest.approx(0.0)
    assert measured_ground_z([SensorMapInput("radar", lidar.hazard.__class__(
        np.zeros((4, 4)), np.zeros((4, 4), bool), g), Pose(0, 0, 500.0),
        altitude_m=510.0)]) == pytest.approx(-10.0)


def test_common_grid_coarsest_cell_largest_extent():
    a = HazardMap(np.zeros((40, 40)), np.zeros((40, 40), bool), GeoGrid.centered(40, 40, 0.5))
    b = HazardMap(np.zeros((4, 4)), np.zeros((4, 4), bool), GeoGrid.centered(4, 4, 2.0))
    g = common_grid([a, b], (0.0, 0.0))
    assert g.cell_size_m == 2.0 and g.shape == (10, 10) and g.center_m == (0.0, 0.0)
    g = common_grid([a, b], (0.0, 0.0), cell_size_m=0.25)
    assert g.shape == (80, 80)


def test_align_rejects_bad_configuration():
    s = _camera()
    with pytest.raises(InputError):
        align([s], form="tilted")
    with pytest.raises(InputError):
        align([s], methods={"lidar": "area"})
    with pytest.raises(InputError):
        align([s, _camera()])  # duplicate names
    assert s.in_image_space and SensorMapInput("camera", s.hazard).intrinsics == s.intrinsics
    with pytest.raises(InputError, match="differ from those of the image grid"):
        SensorMapInput("camera", s.hazard, intrinsics=SensorIntrinsics(41.0, 16, 16))
    ground = HazardMap(s.hazard.value, s.hazard.unknown, GeoGrid(0, 0, 1, 16, 16))
    assert not SensorMapInput("lidar", ground).in_image_space


def test_homography_warp_equals_explicit_projection():
    from landsight.fusion.projection import _project_points, project_image_array

    rng = np.random.default_rng(11)
    v = rng.uniform(0, 255, (20, 24))
    known = rng.random((20, 24)) > 0.1
    intr = SensorIntrinsics(50.0, 20, 24)
    pose = Pose(3.0, -2.0, 250.0, Attitude(roll_deg=-8.0, pitch_deg=5.0, yaw_deg=-40.0))
    grid = GeoGrid.centered(90, 110, 2.1, 0.0, 0.0)
    a, ka = project_image_array(v, known, pose, intr, 1.5, grid, "nearest")
    b, kb = _project_points(v, known, pose, intr, 1.5, grid, "nearest", 1)
    assert (ka == kb).all() and ka.sum() > 1000 and (~ka).sum() > 1000
    np.testing.assert_allclose(a[ka], b[kb], rtol=1e-6)


def test_cells_behind_the_sensor_are_unknown():
    # Looking 60 deg off nadir: the target grid reaches behind the sensor (x < -100 m).
    v = np.full((8, 8), 200.0)
    pose = Pose(0.0, 0.0, 100.0, Attitude(roll_deg=60.0))
    grid = GeoGrid.centered(50, 50, 20.0)
    hm = place_image_map(v, np.zeros((8, 8), bool), pose, SensorIntrinsics(20.0, 8, 8), 0.0,
                         grid=grid)
    x, _ = grid.meshgrid()
    assert not hm.known[x < 0].any()  # the camera looks east only
    assert hm.known.any()
