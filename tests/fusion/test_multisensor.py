"""The whole fusion of one frame; a fourth sensor is configuration, not code."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.fusion.multisensor import fuse_sensors
from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.scenes.image_grid import ImageGrid
from landsight.scenes.pose import Pose

# A fourth sensor (an infrared camera, the paper's "future research") with its own rule set.
IR_RULES = """
name = "infrared"
defuzz = "peak_area"
[inputs.altitude_m]
range = [0, 10000]
sets.ANY = { type = "trapezoid", points = [-1, 0, 10000, 10001] }
[output]
name = "certainty"
range = [0, 1]
sets.MEDIUM = { type = "triangle", points = [0.1, 0.5, 0.9] }
[[rules]]
if = { altitude_m = "ANY" }
then = "MEDIUM"
"""


def test_four_sensors_with_an_image_space_camera(tmp_path):
    rules = tmp_path / "infrared.toml"
    rules.write_text(IR_RULES)
    grid = GeoGrid.centered(8, 8, 1.0)
    pose = Pose(0.0, 0.0, 100.0)
    # Camera in image space, nadir at 100 m with a field of view spanning exactly 8 m.
    fov = 2 * np.degrees(np.arctan(4.0 / 100.0))
    image = ImageGrid(8, 8, SensorIntrinsics(fov, 8, 8), pose)
    cam = SensorMapInput("camera", HazardMap(np.full((8, 8), 255.0), np.zeros((8, 8), bool),
                                             image, "camera"), pose, altitude_m=100.0)
    lidar = SensorMapInput("lidar", HazardMap(np.full((8, 8), 170.0), np.zeros((8, 8), bool),
                                              grid, "lidar"), pose, altitude_m=100.0)
    radar = SensorMapInput("radar", HazardMap(np.full((8, 8), 85.0), np.zeros((8, 8), bool),
                                              grid, "radar"), pose, altitude_m=100.0)
    ir = SensorMapInput("infrared", HazardMap(np.full((8, 8), 0.0), np.zeros((8, 8), bool),
                                              grid, "infrared"), pose, altitude_m=100.0,
                        certainty_rules=str(rules))
    fm = fuse_sensors([cam, lidar, radar, ir])
    assert fm.grid.shape == (8, 8) and fm.sensors == ("camera", "lidar", "radar", "infrared")
    b = (1.0, 0.5, 0.1, 0.5)
    h = (b[0] * 255 * 42.5 + b[1] * 170 * 85 + b[2] * 85 * 85 + b[3] * 0 * 42.5) / (
        b[0] * 42.5 + b[1] * 85 + b[2] * 85 + b[3] * 42.5)
    np.testing.assert_allclose(fm.hazard.value, h, rtol=1e-5)
    np.testing.assert_allclose(fm.certainty, sum(b) / 4, rtol=1e-5)
    assert fm.metadata["certainty_rules"]["infrared"] == "infrared"


def test_sun_aware_camera_uses_per_cell_incidence_layer():
    grid = GeoGrid.centered(1, 2, 1.0)
    inc = np.array([[20.0, 130.0]])  # lit facet, facet facing away from the sun
    cam = SensorMapInput("camera", HazardMap(np.full((1, 2), 255.0), np.zeros((1, 2), bool),
                                             grid, "camera", layers={"incidence_deg": inc}),
                         Pose(0, 0, 100.0), altitude_m=100.0, certainty_rules="camera_sun",
                         context={"sun_elevation_deg": 60.0})
    fm = fuse_sensors([cam])
    np.testing.assert_allclose(fm.betas[0][0], [1.0, 0.1], rtol=1e-6)
    assert fm.certainty[0].tolist() == pytest.approx([1.0, 0.1])
