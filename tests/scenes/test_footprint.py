"""Sensor footprints on the ground, against the closed form of a nadir pinhole."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.footprint import (
    check_footprint_on_terrain,
    footprint_gap_m,
    ground_footprint,
)
from landsight.scenes.pose import Attitude, Pose


def test_nadir_footprint_is_the_closed_form_rectangle():
    pose = Pose(10.0, -5.0, 200.0)
    pts = ground_footprint(pose, 40.0, 30.0, ground_z_m=0.0)
    hx, hy = 200 * math.tan(math.radians(20)), 200 * math.tan(math.radians(15))
    np.testing.assert_allclose(np.sort(pts[:4, 0]), np.sort([10 - hx, 10 + hx] * 2), atol=1e-9)
    np.testing.assert_allclose(np.sort(pts[:4, 1]), np.sort([-5 - hy, -5 + hy] * 2), atol=1e-9)
    np.testing.assert_allclose(pts[4], [10.0, -5.0], atol=1e-9)


def test_gap_to_the_terrain():
    pts = np.array([[0.0, 0.0], [10.0, 10.0]])
    assert footprint_gap_m(pts, (5.0, 5.0, 20.0, 20.0)) == 0.0
    assert footprint_gap_m(pts, (13.0, 14.0, 20.0, 20.0)) == pytest.approx(5.0)  # 3-4-5


def test_a_footprint_off_the_terrain_or_above_the_horizon_is_one_line():
    bounds = (-50.0, -50.0, 50.0, 50.0)
    check_footprint_on_terrain("camera", Pose(0.0, 0.0, 100.0), 40.0, 40.0, 0.0, bounds)
    with pytest.raises(InputError, match="misses the terrain by 79914 m"):
        check_footprint_on_terrain("camera", Pose(8e4, 0.0, 100.0), 40.0, 40.0, 0.0, bounds)
    up = Pose(0.0, 0.0, 100.0, Attitude(pitch_deg=180.0))
    with pytest.raises(InputError, match="above the horizon"):
        check_footprint_on_terrain("lidar", up, 10.0, 10.0, 0.0, bounds)
