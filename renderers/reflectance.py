"""Surface reflectance models, chosen by name: the registry of Mitsuba BSDFs.

:class:`landsight.scenes.surface.Surface` names its model (``reflectance``); this module maps the
name to a factory that returns the Mitsuba BSDF description. ``"lambert"`` is
Mitsuba's ``diffuse``; the regolith models (``"lommel-seeliger"``, ``"lunar-lambert"``,
``"hapke"``, the laws of :mod:`landsight.renderers.regolith`) are Python ``mi.BSDF``
plugins (:mod:`landsight.renderers.regolith_bsdf`), in the registry from the start;
:func:`register_reflectance` adds any further model. Every model takes its albedo texture
from :mod:`landsight.renderers.albedo`.
"""

from __future__ import annotations

from collections.abc import Callable

from landsight.core.errors import InputError
from landsight.renderers.albedo import albedo_texture
from landsight.renderers.regolith_bsdf import hapke_bsdf, lommel_seeliger_bsdf, lunar_lambert_bsdf
from landsight.scenes.surface import Surface

#: A factory turns a Surface into a Mitsuba BSDF dictionary (for ``mi.load_dict``).
BsdfFactory = Callable[[Surface], dict]


def lambert_bsdf(surface: Surface) -> dict:
    """Lambertian reflector: BRDF ``albedo / pi`` (Mitsuba ``diffuse``)."""
    return {"type": "diffuse", "reflectance": albedo_texture(surface)}


_REGISTRY: dict[str, BsdfFactory] = {
    "lambert": lambert_bsdf,
    "lommel-seeliger": lommel_seeliger_bsdf,
    "lunar-lambert": lunar_lambert_bsdf,
    "hapke": hapke_bsdf,
}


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
