"""The T-hazard map: hazard values on a grid (ground or image pixels) with an UNKNOWN mask.

Values follow the paper's display convention (Howard & Seraji 2004, Fig. 2):
gray levels 0..255, 255 = safe (light), 0 = unsafe (black). Cells a sensor did
not observe, or where no rule fired, are UNKNOWN: a boolean mask, never a gray
level. The same type carries the fused F-hazard map (with a certainty layer).

Plain arrays, no files: :mod:`landsight.studies.products.mapfiles` writes a map as EXR (and its
:meth:`HazardMap.preview` as PNG) and reads it back.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.image_grid import ImageGrid

HAZARD_MIN = 0.0
HAZARD_MAX = 255.0
#: Colour (B, G, R) of UNKNOWN cells in previews: a dim red, never mistaken for a hazard
#: level of the gray scale.
UNKNOWN_BGR = (40, 40, 120)


def unknown_mask(values: np.ndarray, unknown: np.ndarray | None, of: str,
                 field: str | None = None, cell: str = "cell") -> np.ndarray:
    """The UNKNOWN cells of a 2-D array: those of ``unknown`` and the non-finite values.

    Parameters
    ----------
    values : ndarray (rows, cols)
        The array (elevations, intensities...).
    unknown : array_like of bool (rows, cols) or None
        UNKNOWN cells given with it (None: none).
    of : str
        How the shape error names ``values`` (``"the image"``, ``"elevation"``).
    field : str, optional
        When given, an array without a known cell is an error naming this field.
    cell : str
        What one cell is called in that error (``"cell"``, ``"pixel"``).

    Returns
    -------
    ndarray of bool (rows, cols)

    Raises
    ------
    InputError
        ``unknown`` of another shape; with ``field``, no known cell.
    """
    unk = np.zeros(values.shape, bool) if unknown is None else np.asarray(unknown, dtype=bool)
    if unk.shape != values.shape:
        raise InputError("unknown", f"shape {unk.shape} differs from {of} {values.shape}")
    unk = unk | ~np.isfinite(values)
    if field is not None and unk.all():
        raise InputError(field, f"has no valid {cell} (all UNKNOWN or NaN)")
    return unk


def gray_preview(gray: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    """A uint8 gray image as BGR, shape (rows, cols, 3), UNKNOWN cells in
    :data:`UNKNOWN_BGR`."""
    bgr = np.stack([gray, gray, gray], axis=-1)
    bgr[unknown] = UNKNOWN_BGR
    return bgr


class UnknownMasked:
    """``known``, ``coverage`` and ``masked()`` of a map with an ``unknown`` mask; the
    values are the attribute named by ``_values``."""

    _values = "value"

    @property
    def known(self) -> np.ndarray:
        return ~self.unknown

    @property
    def coverage(self) -> float:
        """Share of cells that are not UNKNOWN."""
        return float(self.known.mean())

    def masked(self) -> np.ma.MaskedArray:
        """The values as a numpy masked array (mask = UNKNOWN)."""
        return np.ma.MaskedArray(getattr(self, self._values), mask=self.unknown)


@dataclass(frozen=True, eq=False)
class HazardMap(UnknownMasked):
    """Hazard values on a grid.

    Parameters
    ----------
    value : ndarray, shape (rows, cols), float32
        Hazard 0..255 (255 safe). Under ``unknown`` the value is meaningless (set to 0).
    unknown : ndarray of bool, shape (rows, cols)
        True where the hazard is UNKNOWN.
    grid : GeoGrid or ImageGrid
        Where the cells are: on the ground, or (a camera map before fusion) the pixels of
        an image (:mod:`landsight.scenes.image_grid`).
    sensor : str
        Which sensor (``"camera"``, ``"lidar"``, ``"radar"``, ``"fused"``, ``"truth"``...).
    layers : dict of str to ndarray (rows, cols)
        The inputs the map came from (``slope_deg``, ``roughness_m``, ``intensity_std``,
        fired-rule strengths ``rule:<name>``, a fused ``certainty``...), for inspection.
    metadata : dict
        Provenance (rule base, lander spec, altitude, pose...), JSON-serialisable.
    """

    value: np.ndarray
    unknown: np.ndarray
    grid: GeoGrid | ImageGrid
    sensor: str = "unknown"
    layers: dict = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        v = np.asarray(self.value, dtype=np.float32)
        u = np.asarray(self.unknown, dtype=bool) | ~np.isfinite(v)
        self.grid.check_array(v, "value")
        self.grid.check_array(u, "unknown")
        v = np.where(u, np.float32(0.0), v).astype(np.float32)
        if np.any((v < HAZARD_MIN) | (v > HAZARD_MAX)):
            raise InputError("value", f"hazard values must lie in [{HAZARD_MIN:g}, {HAZARD_MAX:g}]")
        for name, layer in self.layers.items():
            self.grid.check_array(layer, f"layer {name!r}")
        object.__setattr__(self, "value", v)
        object.__setattr__(self, "unknown", u)

    def landable(self, certainty: np.ndarray | None = None) -> np.ndarray:
        """Where the map's landing decision (``metadata["decision"]``,
        :mod:`landsight.hazard.landing`) calls the lander landable; False under
        ``unknown``. ``certainty``: the fused certainty, for a decision that needs it.

        Returns
        -------
        ndarray of bool (rows, cols)
        """
        from landsight.hazard.landing import map_decision

        cell = self.grid.cell_size_m if isinstance(self.grid, GeoGrid) else None
        return map_decision(self.metadata).landable(self.value, self.unknown, cell, certainty)

    def preview(self) -> np.ndarray:
        """The map as a uint8 BGR image, shape (rows, cols, 3): the paper's gray scale
        (255 light = safe), UNKNOWN in :data:`UNKNOWN_BGR`."""
        return gray_preview(np.clip(self.value, 0, 255).astype(np.uint8), self.unknown)
