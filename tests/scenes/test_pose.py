"""Pose conventions against closed forms: nadir frame, tilt offsets h tan(theta)."""

import numpy as np
import pytest

from landsight.scenes.pose import Attitude, Mount, Pose, attitude_angles, attitude_matrix


def test_nadir_frame():
    p = Pose(0, 0, 100)
    np.testing.assert_allclose(p.boresight, [0, 0, -1])
    np.testing.assert_allclose(p.up, [0, 1, 0])
    np.testing.assert_allclose(p.right, [1, 0, 0])


@pytest.mark.parametrize("theta", [-20.0, 5.0, 30.0])
def test_roll_and_pitch_offsets_match_paper_eqs_2_3(theta):
    h = 250.0
    x, y = Pose(0, 0, h, Attitude(roll_deg=theta)).ground_intercept(0.0)
    assert x == pytest.approx(h * np.tan(np.radians(theta)), abs=1e-9) and abs(y) < 1e-9
    x, y = Pose(0, 0, h, Attitude(pitch_deg=theta)).ground_intercept(0.0)
    assert y == pytest.approx(h * np.tan(np.radians(theta)), abs=1e-9) and abs(x) < 1e-9


def test_yaw_turns_image_counter_clockwise():
    p = Pose(0, 0, 10, Attitude(yaw_deg=90))
    np.testing.assert_allclose(p.right, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(p.up, [-1, 0, 0], atol=1e-12)


def test_attitude_angles_inverse_and_orthonormal():
    rng = np.random.default_rng(3)
    for r, p, y in rng.uniform([-80, -80, -180], [80, 80, 180], size=(50, 3)):
        m = attitude_matrix(r, p, y)
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(attitude_angles(m), (r, p, y), atol=1e-9)


def test_mount_offset_and_tilt():
    sc = Pose(10.0, 20.0, 300.0)
    mount = Mount(offset_x_m=1.5, offset_y_m=-0.5, tilt=Attitude(roll_deg=10.0))
    s = mount.sensor_pose(sc)
    assert (s.x_m, s.y_m, s.z_m) == pytest.approx((11.5, 19.5, 300.0))
    x, _ = s.ground_intercept(0.0)
    # the paper's eq. 3: o'_x = h tan(theta_x) + o_x
    assert x - sc.x_m == pytest.approx(300.0 * np.tan(np.radians(10.0)) + 1.5)
