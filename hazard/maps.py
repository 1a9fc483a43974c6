"""The T-hazard map: a georeferenced grid of hazard values with an UNKNOWN mask.

Values follow the paper's display convention (Howard & Seraji 2004, Fig. 2):
gray levels 0..255, 255 = safe (light), 0 = unsafe (black). Cells a sensor did
not observe, or where no rule fired, are UNKNOWN: a boolean mask, never a gray
level. The same type carries the fused F-hazard map (with a certainty layer).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.core.exr import DEFAULT_COMPRESSION, read_exr, write_exr
from landsight.core.png import write_png
from landsight.scenes.grid import GeoGrid

HAZARD_MIN = 0.0
HAZARD_MAX = 255.0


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
    grid : GeoGrid
        Where the cells are.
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
    grid: GeoGrid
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

    # --- files ----------------------------------------------------------------------
    def write(self, path: str | Path, value_channel: str = "T",
              compression: str = DEFAULT_COMPRESSION) -> Path:
        """Write ``value_channel``, ``unknown`` and the layers; grid and metadata in the
        header; ``compression`` one of :data:`landsight.core.exr.COMPRESSIONS`."""
        ch = {value_channel: self.value, "unknown": self.unknown.astype(np.float32)}
        for k, layer in self.layers.items():
            ch[k] = np.asarray(layer, dtype=np.float32)
        meta = {"grid": self.grid.to_dict(), "sensor": self.sensor, "metadata": self.metadata,
                "value_channel": value_channel}
        return write_exr(path, ch, meta, compression=compression)

    @classmethod
    def read(cls, path: str | Path, value_channel: str | None = None) -> HazardMap:
        """Read a map written by :meth:`write` (``value_channel`` default: as recorded)."""
        ch, meta = read_exr(path)
        if "grid" not in meta:
            raise InputError(str(path), "EXR header has no landsight grid (not a hazard map)")
        name = value_channel or meta.get("value_channel", "T")
        if name not in ch:
            raise InputError(str(path), f"has no channel {name!r} (channels: {sorted(ch)})")
        unknown = ch.pop("unknown", np.zeros_like(ch[name])) > 0.5
        value = ch.pop(name)
        return cls(value=value, unknown=unknown, grid=GeoGrid.from_dict(meta["grid"]),
                   sensor=meta.get("sensor", "unknown"), layers=ch,
                   metadata=meta.get("metadata", {}))

    def to_png(self, path: str | Path) -> Path:
        """Paper gray scale (255 light = safe); UNKNOWN drawn in a dim red so it is never
        mistaken for a hazard level."""
        gray = np.clip(self.value, 0, 255).astype(np.uint8)
        bgr = np.stack([gray, gray, gray], axis=-1)
        bgr[self.unknown] = (40, 40, 120)
        return write_png(path, bgr)
