"""The sensor registry: every sensor a study config knows can be sensed, and only those."""

from __future__ import annotations

import inspect

from landsight.studies.config import SENSOR_NAMES, SensorsConfig
from landsight.studies.sensing import SENSORS


def test_registry_matches_the_config_sections():
    assert tuple(SENSORS) == SENSOR_NAMES == tuple(SensorsConfig.model_fields)


def test_every_sensor_takes_the_same_arguments():
    params = {name: list(inspect.signature(fn).parameters) for name, fn in SENSORS.items()}
    assert all(p == ["config", "world", "sc_pose", "seed", "out"] for p in params.values()), \
        params
