"""A long-range lidar for landsight studies: the built-in flash lidar's scan and
plane-fit hazard map (Howard & Seraji 2004, section II-C) with a narrow field, a longer
range window and its own certainty rules (``certainty.toml``: HIGH from 1 to 6 km).

Installed (``pip install examples/sensor_plugin``), it is the sensor ``lidar_lr``::

    suite = ["camera", "lidar", "lidar_lr"]

    [sensors.lidar_lr]
    beams = 48
"""

from __future__ import annotations

from pathlib import Path

from landsight.renderers.beam_sensor import FIELD_RANGES
from landsight.studies.config import build
from landsight.studies.config.base import within
from landsight.studies.config.sensors import LidarConfig
from landsight.studies.sensors import LidarSensor

#: The range window of this lidar, metres (the built-in's ends at 1.5 km).
MAX_RANGE_M = 6000.0


class LongRangeLidarConfig(LidarConfig):
    """``[sensors.lidar_lr]``: the lidar's keys, with this sensor's defaults."""

    beams: within(FIELD_RANGES["rows"]) = 64
    fov_deg: within(FIELD_RANGES["fov_x_deg"], float) | None = 8.0
    noise_m: within(FIELD_RANGES["noise_m"], float) = 0.08


class LongRangeLidar(LidarSensor):
    """The built-in lidar's scan and map with this plugin's section and certainty."""

    config_model = LongRangeLidarConfig
    certainty_rules = Path(__file__).with_name("certainty.toml")

    def model(self):
        return build.lidar(self.section, max_range_m=MAX_RANGE_M)
