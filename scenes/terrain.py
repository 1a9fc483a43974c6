"""The terrain object: elevation on a georeferenced grid plus its ground truth.

Ground truth is known exactly because the terrain is built (or loaded) here, not
estimated: rock and crater tables and a per-cell label raster. The label raster
uses ``0`` for plain ground, ``ROCK_LABEL_BASE + i`` for rock ``i`` and
``CRATER_LABEL_BASE + j`` for crater ``j``, and ``-1`` for nodata cells.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid

#: Label of a plain ground cell.
GROUND_LABEL = 0
#: Label of a nodata cell.
NODATA_LABEL = -1
#: Rock ``i`` has label ``ROCK_LABEL_BASE + i``.
ROCK_LABEL_BASE = 1_000_000
#: Crater ``j`` has label ``CRATER_LABEL_BASE + j``.
CRATER_LABEL_BASE = 1

ROCK_DTYPE = np.dtype([("x_m", "f8"), ("y_m", "f8"), ("diameter_m", "f8"), ("height_m", "f8")])
CRATER_DTYPE = np.dtype([("x_m", "f8"), ("y_m", "f8"), ("diameter_m", "f8"), ("depth_m", "f8")])


def empty_rocks() -> np.ndarray:
    return np.zeros(0, dtype=ROCK_DTYPE)


def empty_craters() -> np.ndarray:
    return np.zeros(0, dtype=CRATER_DTYPE)


@dataclass(frozen=True, eq=False)
class Terrain:
    """A DEM with its grid, nodata mask and ground-truth tables.

    Parameters
    ----------
    elevation_m : ndarray, shape (rows, cols), float32
        Elevation in metres (world ``z``). Values under ``nodata_mask`` are
        meaningless (kept finite so they can never poison arithmetic).
    grid : GeoGrid
        Where the cells are (see :mod:`landsight.scenes.grid`).
    nodata_mask : ndarray of bool, shape (rows, cols)
        True where the DEM has no data.
    labels : ndarray of int32, shape (rows, cols)
        Ground-truth label per cell (see module docstring).
    rocks : structured ndarray of ``ROCK_DTYPE``
        ``x_m, y_m`` (centre, m), ``diameter_m``, ``height_m`` above the local surface.
    craters : structured ndarray of ``CRATER_DTYPE``
        ``x_m, y_m`` (centre, m), ``diameter_m`` (rim crest), ``depth_m`` (rim to floor).
    name : str
        Human-readable origin (e.g. ``"procedural:rockfield seed=1"`` or a file path).
    metadata : dict
        Free-form provenance (generator parameters, CRS of a real DEM, ...).
    """

    elevation_m: np.ndarray
    grid: GeoGrid
    nodata_mask: np.ndarray | None = None
    labels: np.ndarray | None = None
    rocks: np.ndarray = field(default_factory=empty_rocks)
    craters: np.ndarray = field(default_factory=empty_craters)
    name: str = "terrain"
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        z = np.asarray(self.elevation_m, dtype=np.float32)
        if z.ndim != 2:
            raise InputError("elevation_m", f"must be 2-D, got {z.ndim}-D")
        if z.shape[0] < 2 or z.shape[1] < 2:
            raise InputError("elevation_m", f"DEM must be at least 2 x 2 cells, got {z.shape}")
        self.grid.check_array(z, "elevation_m")
        mask = (np.zeros(z.shape, bool) if self.nodata_mask is None
                else np.asarray(self.nodata_mask, dtype=bool))
        self.grid.check_array(mask, "nodata_mask")
        mask = mask | ~np.isfinite(z)
        if mask.all():
            raise InputError("elevation_m", "DEM has no valid cell (all nodata)")
        if mask.any():
            z = z.copy()
            z[mask] = float(np.median(z[~mask]))
        labels = (np.zeros(z.shape, np.int32) if self.labels is None
                  else np.asarray(self.labels, dtype=np.int32))
        self.grid.check_array(labels, "labels")
        if mask.any():
            labels = labels.copy()
            labels[mask] = NODATA_LABEL
        object.__setattr__(self, "elevation_m", z)
        object.__setattr__(self, "nodata_mask", mask)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "rocks", np.asarray(self.rocks, dtype=ROCK_DTYPE))
        object.__setattr__(self, "craters", np.asarray(self.craters, dtype=CRATER_DTYPE))

    @property
    def shape(self) -> tuple[int, int]:
        return self.grid.shape

    @property
    def valid_mask(self) -> np.ndarray:
        return ~self.nodata_mask

    def elevation_range_m(self) -> tuple[float, float]:
        z = self.elevation_m[self.valid_mask]
        return float(z.min()), float(z.max())
