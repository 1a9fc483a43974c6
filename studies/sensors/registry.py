"""The sensors a study may name, as classes: the built-ins and the installed plugins
(:mod:`landsight.studies.config.sensor_plugins`, entry-point group ``landsight.sensors``), and
the sensors of a study's suite built from their config sections.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from landsight.core.errors import InputError
from landsight.studies.config.sensor_plugins import ENTRY_POINT_GROUP, plugin_sensor_classes
from landsight.studies.sensors.base import Sensor, StudySettings, certainty_rules_of
from landsight.studies.sensors.beam import LidarSensor, RadarSensor
from landsight.studies.sensors.camera import CameraSensor

if TYPE_CHECKING:
    from landsight.studies.config.study import StudyConfig

#: The built-in sensors, in the order of their config sections.
BUILT_IN = {"camera": CameraSensor, "lidar": LidarSensor, "radar": RadarSensor}


def sensor_classes() -> dict[str, type[Sensor]]:
    """Every sensor a study may name: the built-ins first, then the plugins by name.

    Raises
    ------
    InputError
        A plugin whose object is not a :class:`~landsight.studies.sensors.base.Sensor`.
    """
    plugins = plugin_sensor_classes()
    for name, cls in plugins.items():
        if not issubclass(cls, Sensor):
            raise InputError(f"sensor plugin {name!r}", f"{cls.__module__}."
                                                        f"{cls.__qualname__} is not a "
                                                        "landsight Sensor subclass")
    return {**BUILT_IN, **plugins}


def sensor_class(name: str) -> type[Sensor]:
    """The class of the sensor named ``name`` (one line listing the known ones if none)."""
    classes = sensor_classes()
    if name not in classes:
        raise InputError("suite", f"no sensor {name!r}; known: {', '.join(classes)} "
                                  f"(plugins register under '{ENTRY_POINT_GROUP}')")
    return classes[name]


def build_sensors(config: StudyConfig) -> list[Sensor]:
    """The sensors of ``config.suite``, in its order, each from its ``[sensors.<name>]``
    section and the study's shared settings (:class:`StudySettings`)."""
    settings = StudySettings.of(config)
    return [sensor_class(name).from_config(name, getattr(config.sensors, name), settings)
            for name in config.suite]


def configured_sensors(config: StudyConfig) -> list[Sensor]:
    """Every sensor with a section in ``config.sensors`` (the built-ins, and the plugins
    any suite of the study names), whether or not this sample's suite has it: what a
    study's samples share, e.g. the DEM window they read (common random numbers across
    suites need one world)."""
    settings = StudySettings.of(config)
    names = [*BUILT_IN, *sorted(config.sensors.model_extra or {})]
    return [sensor_class(name).from_config(name, getattr(config.sensors, name), settings)
            for name in names]


def certainty_rules_for(name: str, family: str = "paper") -> str:
    """The certainty rules of a map of sensor ``name`` in a rule-set family, for maps read
    from files (``landsight fuse``): a plugin sensor's own, a built-in's by name."""
    return certainty_rules_of(sensor_classes().get(name), name, family)
