"""Surface reflectance models, chosen by name: the registry of Mitsuba BSDFs.

:class:`landsight.scenes.surface.Surface` names its model (``reflectance``); this module maps the
name to a factory that returns the Mitsuba BSDF description. ``"lambert"`` is
Mitsuba's ``diffuse``; the regolith models (``"lommel-seeliger"``, ``"lunar-lambert"``,
``"hapke"``) are Python ``mi.BSDF`` plugins of :mod:`landsight.renderers.regolith`, registered
at import through :func:`register_reflectance` like any further model would be.

An albedo map (``Surface.albedo_map``, one value per terrain cell) is carried on the
mesh as the per-vertex attribute :data:`ALBEDO_ATTRIBUTE` (one vertex per cell
centre, see :mod:`landsight.renderers.mesh`) and read by a ``mesh_attribute`` texture, so the
albedo is interpolated barycentrically between cell centres.
"""

from __future__ import annotations

from collections.abc import Callable

from landsight.core.errors import InputError
from landsight.scenes.surface import Surface

#: Name of the per-vertex RGB albedo attribute on the terrain mesh.
ALBEDO_ATTRIBUTE = "vertex_albedo"

#: A factory turns a Surface into a Mitsuba BSDF dictionary (for ``mi.load_dict``).
BsdfFactory = Callable[[Surface], dict]

_REGISTRY: dict[str, BsdfFactory] = {}


def albedo_texture(surface: Surface) -> dict:
    """The albedo as a Mitsuba texture: the mesh attribute if a map is given, else a constant."""
    if surface.albedo_map is not None:
        return {"type": "mesh_attribute", "name": ALBEDO_ATTRIBUTE}
    return {"type": "rgb", "value": float(surface.albedo)}


def lambert_bsdf(surface: Surface) -> dict:
    """Lambertian reflector: BRDF ``albedo / pi`` (Mitsuba ``diffuse``)."""
    return {"type": "diffuse", "reflectance": albedo_texture(surface)}


def register_reflectance(name: str, factory: BsdfFactory) -> None:
    """Make the model ``name`` available to :func:`bsdf_dict` (replaces an existing one)."""
    _REGISTRY[name] = factory


def available_reflectances() -> tuple[str, ...]:
    """Names of the models that can be rendered now."""
    return tuple(sorted(_REGISTRY))


def bsdf_dict(surface: Surface) -> dict:
    """The Mitsuba BSDF description of ``surface`` (model chosen by name).

    Raises
    ------
    InputError
        When the named model has no registered implementation.
    """
    factory = _REGISTRY.get(surface.reflectance)
    if factory is None:
        raise InputError("reflectance", f"model {surface.reflectance!r} is not available; "
                                        f"available: {', '.join(available_reflectances())}")
    return factory(surface)


register_reflectance("lambert", lambert_bsdf)

# the regolith models (imported last: renderers.regolith uses this module's helpers)
from landsight.renderers import regolith as _regolith  # noqa: E402

_regolith.register_all()
