"""The sensor protocol: every sensor a study config knows is an object built from its
section, senses without writing, declares its products, and the one writer writes them."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.studies.config.sensor_plugins import BUILT_IN_NAMES
from landsight.studies.config.study import SENSOR_NAMES, SensorsConfig, parse_study
from landsight.studies.sensors import (
    Sensor,
    StudySettings,
    build_sensors,
    sensor_classes,
    write_products,
)
from landsight.studies.sensors.base import SensorProducts


def test_registry_matches_the_config_sections():
    assert tuple(sensor_classes()) == SENSOR_NAMES == BUILT_IN_NAMES == \
        tuple(SensorsConfig.model_fields)


def test_every_sensor_implements_the_protocol():
    for name, cls in sensor_classes().items():
        assert issubclass(cls, Sensor) and not inspect.isabstract(cls), name
        assert list(inspect.signature(cls.sense).parameters) == ["self", "world", "pose",
                                                                 "seed"], name
        assert cls.products and all("{name}" in f for f in cls.products), name
        section = getattr(SensorsConfig(), name)
        assert isinstance(section, cls.config_model), name


def test_sensors_are_built_from_their_sections_in_suite_order():
    config = parse_study({"suite": ["radar", "camera"],
                          "sensors": {"radar": {"beams": 12}},
                          "spacecraft": {"altitude_m": 90.0}})
    sensors = build_sensors(config)
    assert [s.name for s in sensors] == ["radar", "camera"]
    assert sensors[0].section.beams == 12 and sensors[0].settings.altitude_m == 90.0
    assert sensors[0].file_names() == ["radar.exr", "radar_elevation.tif", "radar_hazard.exr"]


def test_a_section_is_validated_by_the_sensors_model():
    cls = sensor_classes()["lidar"]
    with pytest.raises(InputError, match="sensors.lidar.beams"):
        cls.from_config("lidar", {"beams": 0}, StudySettings(altitude_m=100.0))


def test_unknown_sensors_are_one_line():
    with pytest.raises(InputError, match="suite: no sensor 'sonar'; known: camera, lidar, "
                                         "radar"):
        parse_study({"suite": ["camera", "sonar"]})
    with pytest.raises(InputError, match="sensors.sonar: no such sensor"):
        parse_study({"sensors": {"sonar": {}}})


def test_the_writer_writes_what_is_declared_and_nothing_else(tmp_path):
    from landsight.fusion.sensors import SensorMapInput
    from landsight.hazard.maps import HazardMap
    from landsight.scenes.grid import GeoGrid
    from landsight.studies.products.mapfiles import read_hazard_map

    grid = GeoGrid(0.0, 4.0, 1.0, 4, 4)
    hz = HazardMap(np.full((4, 4), 200.0, np.float32), np.zeros((4, 4), bool), grid,
                   sensor="probe", metadata={"altitude_m": 50.0})
    products = SensorProducts("probe", {"probe_hazard.exr": hz},
                              SensorMapInput("probe", hz, altitude_m=50.0))
    (path,) = write_products(products, ["probe_hazard.exr"], tmp_path)
    back = read_hazard_map(path)
    assert np.array_equal(back.value, hz.value) and back.sensor == "probe"
    with pytest.raises(InputError, match="produced .*declared"):
        write_products(products, ["probe_hazard.exr", "probe.exr"], tmp_path / "x")
    assert not (tmp_path / "x").exists()
    bad = SensorProducts("probe", {"probe_hazard.tif": hz}, products.fusion)
    with pytest.raises(InputError, match="no writer for a HazardMap as '.tif'"):
        write_products(bad, ["probe_hazard.tif"], tmp_path)


def test_a_frame_smaller_than_one_footprint_window_gives_an_unknown_camera_map(variant,
                                                                             tmp_path):
    """As a range sensor that saw less ground than one window: the camera's map is all
    UNKNOWN with a note, the sample runs, and the lidar's map carries the fusion."""
    from landsight.studies.experiment.pipeline import sense_one_sample
    from landsight.studies.products.mapfiles import read_hazard_map

    config = parse_study({"suite": ["camera", "lidar"],
                          "terrain": {"kind": "rockfield", "size_cells": 64},
                          "spacecraft": {"altitude_m": 60.0},
                          # 16 px of 0.075 m: 1.2 m across, under the 3.4 m lander
                          "sensors": {"camera": {"resolution_px": 16, "spp": 1},
                                      "lidar": {"beams": 32, "subrays": 1,
                                                "fov_deg": 20.0}}})
    sensed = sense_one_sample(config, tmp_path)
    camera = sensed.products[0]
    assert camera.hazard.unknown.all() and "smaller than one" in camera.hazard.metadata["note"]
    assert read_hazard_map(tmp_path / "camera_hazard.exr").unknown.all()
    assert not sensed.products[1].hazard.unknown.all()
