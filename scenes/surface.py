"""Surface reflectance parameters (the data; the Mitsuba plugins live in renderers).

The reflectance model is chosen by name so that regolith models can be added
without touching callers; ``"lambert"`` is the default.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError, require_range

REFLECTANCE_MODELS = ("lambert", "lommel-seeliger", "lunar-lambert", "hapke")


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
    """

    reflectance: str = "lambert"
    albedo: float = 0.25
    albedo_map: np.ndarray | None = None
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.reflectance not in REFLECTANCE_MODELS:
            raise InputError("reflectance", f"must be one of {', '.join(REFLECTANCE_MODELS)}, "
                                            f"got {self.reflectance!r}")
        require_range("albedo", self.albedo, 0.0, 1.0)
        if self.albedo_map is not None:
            a = np.asarray(self.albedo_map, dtype=np.float32)
            if a.ndim != 2 or not np.all((a >= 0) & (a <= 1)):
                raise InputError("albedo_map", "must be 2-D with values in [0, 1]")
            object.__setattr__(self, "albedo_map", a)
