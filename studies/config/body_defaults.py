"""Body-aware defaults: the values a study or a CLI command leaves to the body, filled in.

The config fields whose default depends on the body the terrain lies on are optional
(None = "from the body"): ``sun.distance_au``, ``sun.irradiance_w_m2`` and
``surface.reflectance`` (with ``regolith_preset``). :func:`resolve` fills them, the
one place that does, for the study pipeline (:func:`resolve_study`, called for every
sample of a sweep, so that each record shows the values it used) and for the CLI
commands (with the option names in the errors):

* the body: the one given (``body``, ``--body``), else the DEM's CRS radius
  (:func:`landsight.scenes.body.dem_body`), else :data:`landsight.scenes.body.DEFAULT_BODY`
  (mars: procedural results do not change);
* the sun: a given distance must lie in the body's perihelion-aphelion range; without
  one, the body's mean distance. A given irradiance wins; else ``TSI / d^2`` where the
  distance is given, the body's published mean irradiance where it is not (Mars: 586.2
  W/m^2 at 1.524 AU, as before);
* the surface (:func:`landsight.scenes.body.surface_choice`): a given reflectance wins; a
  ``regolith_preset`` alone brings its body's model (moon: Hapke); neither: the body's
  model and preset (moon: Hapke with the Moon preset; mars: Lambert, albedo 0.25).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from landsight.core.errors import InputError
from landsight.scenes.body import (
    BODIES,
    DEFAULT_BODY,
    Body,
    declared_body,
    dem_body,
    get_body,
    surface_choice,
)
from landsight.studies.config.study import StudyConfig, SunConfig, SurfaceConfig

#: Where each resolved value is given in a study (the names in its errors).
STUDY_KEYS = {"body": "body", "distance_au": "sun.distance_au",
              "irradiance_w_m2": "sun.irradiance_w_m2",
              "reflectance": "surface.reflectance",
              "regolith_preset": "surface.regolith_preset",
              "reflectance_params": "surface.reflectance_params",
              "albedo": "surface.albedo", "preset_albedo": "surface.preset_albedo"}
#: The same, as the options of ``landsight render``, ``demo`` and ``scan``.
CLI_OPTIONS = {"body": "--body", "distance_au": "--sun-distance-au",
               "irradiance_w_m2": "--irradiance", "reflectance": "--reflectance",
               "regolith_preset": "--regolith-preset",
               "reflectance_params": "--reflectance-param", "albedo": "--albedo",
               "preset_albedo": "--albedo"}

#: The surface's albedo when none is given (its config default).
DEFAULT_ALBEDO = SurfaceConfig.model_fields["albedo"].default


@dataclass(frozen=True)
class Resolved:
    """A body and the sun and surface sections with every body-dependent value filled."""

    body: Body
    sun: SunConfig
    surface: SurfaceConfig


def body_for(name: str | None, dem: str | None, field: str = "body") -> Body:
    """The body: ``name`` when given, else the DEM's (from its CRS radius), else the
    default (:data:`landsight.scenes.body.DEFAULT_BODY`).

    A ``name`` that is not the body the DEM's CRS names is used as given, with a one-line
    :class:`RuntimeWarning` (Mars' sun on a Moon DEM is most likely a slip).
    """
    if name is not None:
        body = get_body(name, field)
        declared = declared_body(dem) if dem is not None else None
        if declared is not None and declared is not body:
            warnings.warn(f"landsight: {field} {body.name} on a DEM whose CRS radius is the "
                          f"{declared.name}'s ({declared.mean_radius_m / 1e3:.1f} km): lit as "
                          f"{body.name} as asked (leave {field} out to use the DEM's body)",
                          RuntimeWarning, stacklevel=2)
        return body
    inferred = dem_body(dem) if dem is not None else None
    return inferred or BODIES[DEFAULT_BODY]


def resolve_sun(sun: SunConfig, body: Body, keys: dict = STUDY_KEYS) -> SunConfig:
    """``sun`` with its distance and irradiance from ``body`` where not given.

    Raises
    ------
    InputError
        ``keys["distance_au"]``: a distance outside the body's perihelion-aphelion range.
    """
    distance = sun.distance_au
    if distance is not None:
        body.check_distance(distance, keys["distance_au"])
    irradiance = sun.irradiance_w_m2
    if irradiance is None:
        irradiance = (body.mean_irradiance_w_m2 if distance is None
                      else body.irradiance_at(distance))
    return sun.model_copy(update={"distance_au": (body.mean_distance_au if distance is None
                                                  else distance),
                                  "irradiance_w_m2": float(irradiance)})


def resolve_surface(cc: SurfaceConfig, body: Body, keys: dict = STUDY_KEYS) -> SurfaceConfig:
    """``cc`` with its reflectance model and preset from ``body`` where not given.

    Raises
    ------
    InputError
        ``keys["albedo"]``: an albedo that the body's own preset would silently replace;
        ``keys["reflectance_params"]`` (or ``albedo``, ``regolith_preset``): parameters the
        resolved model does not take.
    """
    from landsight.renderers.regolith import PRESETS, make_surface

    reflectance, preset = surface_choice(cc.reflectance, cc.regolith_preset, body)
    implied = cc.reflectance is None and cc.regolith_preset is None and preset is not None
    if implied and cc.preset_albedo and cc.albedo != DEFAULT_ALBEDO:
        raise InputError(keys["albedo"], f"{cc.albedo:g} would not be used: the {body.name}'s "
                                         f"default surface is {reflectance} with the {preset} "
                                         f"preset, albedo "
                                         f"{PRESETS[(preset, reflectance)]['albedo']:g}; set "
                                         f"{keys['preset_albedo']} = false to use it, or give "
                                         f"{keys['reflectance']}")
    try:
        make_surface(reflectance, None if (preset and cc.preset_albedo) else cc.albedo,
                     cc.reflectance_params, preset)
    except InputError as exc:
        key = exc.field if exc.field in ("albedo", "regolith_preset") else "reflectance_params"
        # say which model the parameters met where the user did not name it
        why = ("" if cc.reflectance is not None
               else f" ({reflectance}: the default model of {preset or body.name})")
        raise InputError(keys[key], f"{exc.message}{why}") from None
    return cc.model_copy(update={"reflectance": reflectance, "regolith_preset": preset})


def resolve(body: str | None, dem: str | None, sun: SunConfig, surface: SurfaceConfig,
            keys: dict = STUDY_KEYS) -> Resolved:
    """The body (given, else the DEM's, else the default) and the ``sun`` and ``surface``
    sections with every value left to it filled in; errors name ``keys`` (study keys, or
    :data:`CLI_OPTIONS`)."""
    b = body_for(body, dem, keys["body"])
    return Resolved(body=b, sun=resolve_sun(sun, b, keys),
                    surface=resolve_surface(surface, b, keys))


def resolve_study(config: StudyConfig) -> StudyConfig:
    """``config`` with its body, sun and surface resolved (:func:`resolve`); a config
    already resolved comes back equal."""
    r = resolve(config.body, config.terrain.dem, config.sun, config.surface)
    return config.model_copy(update={"body": r.body.name, "sun": r.sun, "surface": r.surface})
