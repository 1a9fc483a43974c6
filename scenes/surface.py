"""Surface reflectance parameters (the data; the Mitsuba plugins live in renderers).

The reflectance model is chosen by name so that regolith models can be added
without touching callers; ``"lambert"`` is the default. ``normals`` chooses the
*shading* normals of the terrain mesh (:data:`SHADING_NORMALS`): ``"smooth"`` (default)
interpolates per-vertex normals of the DEM across each triangle, ``"faceted"`` shades
every triangle with its flat face normal. The geometry (ranges, shadows, ground-truth
normals and incidence) is the same for both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError, require_range

REFLECTANCE_MODELS = ("lambert", "lommel-seeliger", "lunar-lambert", "hapke")
#: Shading normals of the terrain mesh: interpolated vertex normals, or flat face normals.
SHADING_NORMALS = ("smooth", "faceted")


@dataclass(frozen=True, eq=False)
class Surface:
    """How the terrain reflects light.

    Parameters
    ----------
    reflectance : str
        One of :data:`REFLECTANCE_MODELS`.
    albedo : float
        Lambertian albedo (or the model's albedo-like parameter), in [0, 1].
    albedo_map : ndarray, optional, shape (rows, cols)
        Per-cell albedo on the terrain grid, values in [0, 1]; overrides ``albedo``.
    params : dict
        Model-specific parameters (e.g. Hapke's ``w``, ``b``, ``theta_bar_deg``).
    normals : str
        Shading normals, one of :data:`SHADING_NORMALS` (default ``"smooth"``).
    """

    reflectance: str = "lambert"
    albedo: float = 0.25
    albedo_map: np.ndarray | None = None
    params: dict = field(default_factory=dict)
    normals: str = "smooth"

    def __post_init__(self) -> None:
        if self.normals not in SHADING_NORMALS:
            raise InputError("normals", f"must be one of {', '.join(SHADING_NORMALS)}, "
                                        f"got {self.normals!r}")
        if self.reflectance not in REFLECTANCE_MODELS:
            raise InputError("reflectance", f"must be one of {', '.join(REFLECTANCE_MODELS)}, "
                                            f"got {self.reflectance!r}")
        require_range("albedo", self.albedo, 0.0, 1.0)
        if self.albedo_map is not None:
            a = np.asarray(self.albedo_map, dtype=np.float32)
            if a.ndim != 2 or not np.all((a >= 0) & (a <= 1)):
                raise InputError("albedo_map", "must be 2-D with values in [0, 1]")
            object.__setattr__(self, "albedo_map", a)
