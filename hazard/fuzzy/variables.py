"""Linguistic variables: a named quantity with its fuzzy sets and range.

Howard & Seraji 2004 (section II) describe each terrain characteristic and the
hazard itself by linguistic values (FLAT/SLOPED/STEEP, SAFE...UNSAFE); a
:class:`FuzzyVariable` holds those sets. The range bounds the integration domain of
an output variable and the open plateaus of shoulders; input values outside it are
still evaluated by the (whole-line) membership functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.fuzzy.membership import (
    Membership,
    PiecewiseLinear,
    Shoulder,
    membership_from_dict,
)


@dataclass(frozen=True, eq=False)
class FuzzyVariable:
    """A linguistic variable.

    Parameters
    ----------
    name : str
        Variable name (the key of the input array in :meth:`RuleBase.infer`).
    sets : dict of str to Membership
        Linguistic values in order (e.g. ``{"FLAT": ..., "SLOPED": ..., "STEEP": ...}``).
    range : (lo, hi)
        Finite range of the variable, in its units.
    units : str
        Units, for documentation (``"deg"``, ``"m"``, ``"gray level"``...).
    """

    name: str
    sets: dict
    range: tuple[float, float]
    units: str = ""

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise InputError("variable.name", f"must be a non-empty string, got {self.name!r}")
        lo, hi = (float(v) for v in self.range)
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise InputError(f"{self.name}.range", f"must be finite (lo, hi) with hi > lo, "
                                                   f"got {self.range}")
        if not self.sets:
            raise InputError(f"{self.name}.sets", "needs at least one fuzzy set")
        sets = {}
        for k, m in self.sets.items():
            if not isinstance(m, Membership):
                raise InputError(f"{self.name}.sets.{k}", f"must be a Membership, got {m!r}")
            # shoulders need the variable's range for area/peak: attach it
            if isinstance(m, Shoulder) and m.range is None:
                m = replace(m, range=(lo, hi))
            sets[str(k)] = m
        object.__setattr__(self, "sets", sets)
        object.__setattr__(self, "range", (lo, hi))

    # --- evaluation ------------------------------------------------------------------
    def fuzzify(self, x) -> dict[str, np.ndarray]:
        """Membership degree of ``x`` in every set, ``{set name: float64 array like x}``."""
        x = np.asarray(x, dtype=np.float64)
        return {k: m(x) for k, m in self.sets.items()}

    def degree(self, set_name: str, x) -> np.ndarray:
        """Membership degree of ``x`` in one set."""
        return self[set_name](x)

    def __getitem__(self, set_name: str) -> Membership:
        try:
            return self.sets[set_name]
        except KeyError:
            raise InputError(f"{self.name}", f"has no set {set_name!r} "
                                             f"(sets: {list(self.sets)})") from None

    def peak(self, set_name: str) -> float:
        """Peak of a set within the variable's range (plateau centre)."""
        return self[set_name].peak_within(*self.range)

    def area(self, set_name: str) -> float:
        """Closed-form area of a set within the variable's range."""
        return self[set_name].area_within(*self.range)

    @property
    def peaks(self) -> dict[str, float]:
        return {k: self.peak(k) for k in self.sets}

    @property
    def areas(self) -> dict[str, float]:
        return {k: self.area(k) for k in self.sets}

    @property
    def is_piecewise_linear(self) -> bool:
        return all(isinstance(m, PiecewiseLinear) for m in self.sets.values())

    # --- checks ----------------------------------------------------------------------
    def uncovered_points(self) -> np.ndarray:
        """Points of the range where no set has positive membership (empty when covered).

        Exact for piecewise-linear sets: between consecutive breakpoints every set is
        linear, so the union is positive on an open interval iff it is at its midpoint,
        and the breakpoints themselves are tested directly. Gaussians are positive
        everywhere.
        """
        lo, hi = self.range
        bps = [lo, hi]
        for m in self.sets.values():
            if isinstance(m, PiecewiseLinear):
                bps.extend(b for b in m.breakpoints if lo < b < hi)
        bps = np.unique(np.asarray(bps, dtype=np.float64))
        mids = 0.5 * (bps[:-1] + bps[1:])
        pts = np.concatenate([bps, mids])
        top = np.max(np.stack([m(pts) for m in self.sets.values()]), axis=0)
        return np.sort(pts[top <= 0.0])

    def check_covers_range(self) -> None:
        """Raise :class:`InputError` if some value of the range belongs to no set."""
        gaps = self.uncovered_points()
        if gaps.size:
            raise InputError(f"{self.name}.sets",
                             f"do not cover the range {self.range}: no set contains "
                             f"{', '.join(f'{g:g}' for g in gaps[:5])}")

    # --- dict form -------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"name": self.name, "range": list(self.range), "units": self.units,
                "sets": {k: m.to_dict() for k, m in self.sets.items()}}

    @classmethod
    def from_dict(cls, d: dict, name: str | None = None) -> FuzzyVariable:
        """From ``{"range": [lo, hi], "sets": {NAME: {type=..., points=[...]}}, "units": ...}``."""
        name = name or d.get("name")
        if "range" not in d or "sets" not in d:
            raise InputError(f"variable {name!r}", "needs 'range' and 'sets'")
        rng = tuple(float(v) for v in d["range"])
        if len(rng) != 2:
            raise InputError(f"{name}.range", f"must be [lo, hi], got {d['range']!r}")
        sets = {k: membership_from_dict(v, range=rng) for k, v in d["sets"].items()}
        return cls(name=name, sets=sets, range=rng, units=str(d.get("units", "")))
