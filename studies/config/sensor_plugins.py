"""User sensors installed as plugins: their names and config sections, for the study
config (:mod:`landsight.studies.config.study`), without loading the pipeline.

A package registers a sensor under the entry-point group ``landsight.sensors``; the
entry point's name is the sensor's name in suites and its ``[sensors.<name>]`` section,
its object a :class:`landsight.studies.sensors.base.Sensor` subclass whose
``config_model`` (a pydantic model) validates that section. This module only reads the
entry points and the model; :mod:`landsight.studies.sensors.registry` builds the sensors.
"""

from __future__ import annotations

import functools
from importlib.metadata import entry_points

from pydantic import BaseModel

from landsight.core.errors import InputError

#: The entry-point group of user sensors.
ENTRY_POINT_GROUP = "landsight.sensors"
#: The built-in sensors, in the order of their config sections
#: (:class:`landsight.studies.config.sensors.SensorsConfig` has one field each).
BUILT_IN_NAMES = ("camera", "lidar", "radar")


@functools.cache
def plugin_sensor_classes() -> dict[str, type]:
    """The installed plugins' sensor classes by name, loaded once per process.

    Raises
    ------
    InputError
        A plugin that cannot be imported, or whose object has no pydantic
        ``config_model`` (one line naming the plugin, never a traceback).
    """
    found: dict[str, type] = {}
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        field = f"sensor plugin {ep.name!r}"
        if ep.name in BUILT_IN_NAMES:
            raise InputError(field, f"({ep.value}) takes the name of a built-in sensor")
        try:
            cls = ep.load()
        except Exception as exc:  # noqa: BLE001 - any import error of a user's package
            raise InputError(field, f"cannot be loaded from {ep.value!r}: "
                                    f"{type(exc).__name__}: {exc}") from None
        model = getattr(cls, "config_model", None)
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            raise InputError(field, f"{ep.value!r} has no pydantic config_model (a "
                                    "landsight.studies.sensors.Sensor subclass has)")
        found[ep.name] = cls
    return found


def plugin_names() -> tuple[str, ...]:
    """The names of the installed plugin sensors, sorted."""
    return tuple(plugin_sensor_classes())


def plugin_section(name: str, section: object) -> dict:
    """A plugin sensor's ``[sensors.<name>]`` section validated by its own model, as
    plain data with every default filled (so that sweeps find its keys).

    Raises
    ------
    ValueError
        ``section`` is not a table, or the model refuses it (the message names the key);
        a ValueError so that pydantic reports it under ``sensors.<name>``.
    """
    from pydantic import ValidationError

    from landsight.studies.config.validation import format_validation_error

    model = plugin_sensor_classes()[name].config_model
    if isinstance(section, BaseModel):
        section = section.model_dump(mode="json")
    if not isinstance(section, dict):
        raise ValueError(f"[sensors.{name}] must be a table, got {type(section).__name__}")
    try:
        return model.model_validate(section).model_dump(mode="json")
    except ValidationError as exc:
        err = format_validation_error(exc, model)
        raise ValueError(f"{err.field}: {err.message}") from None
