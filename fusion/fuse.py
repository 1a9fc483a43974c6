"""F-hazard and certainty maps: blending aligned T-hazard maps with certainty factors.

Implements Howard & Seraji 2004, section II-E, eqs. 5-7 (docs/method.md section 7). For
every cell each sensor's hazard value ``h_k`` is fuzzified against the output sets of
the hazard scale (docs/method.md section 2, :func:`landsight.hazard.scale.hazard_output_variable`):

literal form (the paper's eq. 5)
    ``p_k`` and ``A_k`` are the peak and area of the one set of largest degree
    (ties go to the less safe set, the first in the variable's order UNSAFE..SAFE):
    ``H = sum_k beta_k p_k A_k / sum_k beta_k A_k``.
general form
    every set ``j`` that ``h_k`` activates, weighted by its degree ``mu_kj``:
    ``H = sum_k beta_k sum_j mu_kj p_j A_j / sum_k beta_k sum_j mu_kj A_j``.

Both are a peak/area weighted average over the output sets with set weights
``w_j = sum_k beta_k [j = argmax]`` (literal) or ``w_j = sum_k beta_k mu_kj`` (general),
computed with the hazard engine's :func:`landsight.hazard.fuzzy.defuzz.peak_area_average`.

The fused certainty is eq. 7, ``B = (1/n) sum_k beta_k`` with ``n`` the number of
sensors, and ``beta_k = 0`` where sensor ``k`` is UNKNOWN (the unknown-cell rule), so
cells seen by all sensors are preferred. A cell no sensor saw is UNKNOWN in the F-hazard
map. A cell seen only by sensors whose certainty is 0 there has no weighted average;
its H is then the same average with equal weights over the sensors that saw it (a
default of this project: the value is kept, and ``B = 0`` says it is uncertain).

Plain arrays, no files: :mod:`landsight.studies.products.mapfiles` writes a :class:`FusedMap` as
EXR (and its :meth:`FusedMap.preview` as PNG) and reads it back.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from landsight.core.errors import InputError
from landsight.fusion.contributions import ContributionTable
from landsight.hazard.fuzzy.defuzz import peak_area_average
from landsight.hazard.fuzzy.variables import FuzzyVariable
from landsight.hazard.landing import LandingDecision
from landsight.hazard.maps import HazardMap, gray_preview
from landsight.scenes.grid import GeoGrid

FusionForm = Literal["literal", "general"]
FUSION_FORMS = ("literal", "general")


def default_output_variable() -> FuzzyVariable:
    """The hazard scale's output sets (UNSAFE, VERY-RISKY, RISKY, SAFE on 0..255)."""
    from landsight.hazard.scale import hazard_output_variable

    return hazard_output_variable()


def _check_stack(values, unknowns, betas):
    values = [np.asarray(v) for v in values]
    unknowns = [np.asarray(u, dtype=bool) for u in unknowns]
    betas = [np.broadcast_to(np.asarray(b, dtype=np.float32 if np.asarray(b).dtype == np.float32
                                        else np.float64), np.shape(v))
             for b, v in zip(betas, values, strict=False)]
    if not values or not (len(values) == len(unknowns) == len(betas)):
        raise InputError("maps", "need one value, unknown mask and beta per sensor, n >= 1")
    shape = values[0].shape
    for k, (v, u) in enumerate(zip(values, unknowns, strict=True)):
        if v.shape != shape or u.shape != shape:
            raise InputError(f"maps[{k}]", f"shape {v.shape} differs from {shape}: align first")
    for k, b in enumerate(betas):
        lo, hi = (float(b.min()), float(b.max())) if b.size else (0.0, 0.0)
        if not (0.0 <= lo and hi <= 1.0):  # NaN fails too
            raise InputError(f"betas[{k}]", "certainty factors must lie in [0, 1]")
    return values, unknowns, betas


def set_weights(values: Sequence[np.ndarray], unknowns: Sequence[np.ndarray],
                betas: Sequence[np.ndarray], output: FuzzyVariable,
                form: FusionForm = "literal") -> dict[str, np.ndarray]:
    """Weight ``w_j`` of every output set in eq. 5 (see the module docstring).

    Parameters
    ----------
    values : sequence of ndarray, each (rows, cols)
        Aligned hazard values ``h_k`` (0..255).
    unknowns : sequence of ndarray of bool, each (rows, cols)
        UNKNOWN masks; ``beta_k`` is taken as 0 there.
    betas : sequence of ndarray or float
        Certainty factors ``beta_k`` in [0, 1], per cell or scalar.
    output : FuzzyVariable
        Output sets with their peaks and areas.
    form : {"literal", "general"}

    Returns
    -------
    dict of set name to ndarray (rows, cols), float64
    """
    if form not in FUSION_FORMS:
        raise InputError("form", f"must be one of {FUSION_FORMS}, got {form!r}")
    values, unknowns, betas = _check_stack(values, unknowns, betas)
    names = list(output.sets)
    weights = {j: np.zeros(values[0].shape, dtype=np.float64) for j in names}
    for v, u, b in zip(values, unknowns, betas, strict=True):
        beta = np.where(u, 0.0, b)  # the unknown-cell rule
        degrees = output.fuzzify(np.where(u, np.nan, v))
        if form == "general":
            for j in names:
                weights[j] += beta * degrees[j]
            continue
        best = np.full(v.shape, -1.0)
        arg = np.zeros(v.shape, dtype=np.int8)
        for i, j in enumerate(names):
            better = degrees[j] > best  # strict: ties keep the earlier, less safe set
            best = np.where(better, degrees[j], best)
            arg[better] = i
        for i, j in enumerate(names):
            weights[j] += np.where(arg == i, beta, 0.0)
    return weights


def fuse_hazard(values: Sequence[np.ndarray], unknowns: Sequence[np.ndarray],
                betas: Sequence[np.ndarray], output: FuzzyVariable | None = None,
                form: FusionForm = "literal") -> tuple[np.ndarray, np.ndarray]:
    """The F-hazard map H by eq. 5 (literal or general form).

    Parameters are those of :func:`set_weights`; ``output`` defaults to
    :func:`default_output_variable`.

    Returns
    -------
    H : ndarray (rows, cols), float32
        Fused hazard 0..255 (0 where UNKNOWN).
    unknown : ndarray of bool (rows, cols)
        True where no sensor saw the cell.
    """
    output = default_output_variable() if output is None else output
    if form not in FUSION_FORMS:
        raise InputError("form", f"must be one of {FUSION_FORMS}, got {form!r}")
    values, unknowns, betas = _check_stack(values, unknowns, betas)
    unknown = np.logical_and.reduce(unknowns)
    if ContributionTable.supports(output):
        h = _fuse_tables(values, unknowns, betas, _table(output, form))
    else:
        h = peak_area_average(set_weights(values, unknowns, betas, output, form), output)
    # Seen, but every sensor that saw it has beta = 0: equal weights (module docstring).
    flat = np.isnan(h) & ~unknown
    if flat.any():
        ones = [np.ones(int(flat.sum()))] * len(values)
        h_eq = peak_area_average(set_weights([v[flat] for v in values],
                                             [u[flat] for u in unknowns], ones, output, form),
                                 output)
        h[flat] = h_eq
    h = np.where(unknown, 0.0, h)
    return np.clip(h, 0.0, 255.0).astype(np.float32), unknown


#: Cells per tile of the table path: small enough for every temporary to stay in cache.
TILE_CELLS = 1 << 16


def _fuse_tables(values, unknowns, betas, table: ContributionTable) -> np.ndarray:
    """Eq. 5 by contribution tables, tile by tile; NaN where ``sum beta A == 0``."""
    shape = values[0].shape
    flat_v = [np.ascontiguousarray(v, dtype=np.float32).reshape(-1) for v in values]
    flat_u = [np.ascontiguousarray(u).reshape(-1) for u in unknowns]
    flat_b = [np.ascontiguousarray(np.broadcast_to(b, shape), dtype=np.float32).reshape(-1)
              if b.ndim else b for b in betas]
    out = np.empty(int(np.prod(shape)), np.float32)
    zero = np.float32(0.0)
    for start in range(0, out.size, TILE_CELLS):
        sl = slice(start, start + TILE_CELLS)
        num = den = None
        for v, u, b in zip(flat_v, flat_u, flat_b, strict=True):
            n_k, d_k = table(v[sl])
            beta = np.where(u[sl], zero, b[sl])  # the unknown-cell rule
            n_k *= beta
            d_k *= beta
            if num is None:
                num, den = n_k, d_k
            else:
                num += n_k
                den += d_k
        with np.errstate(invalid="ignore", divide="ignore"):
            out[sl] = np.where(den > 0, num / den, np.float32(np.nan))
    return out.reshape(shape)


#: Contribution tables by (output sets in dict form, eq. 5 form): built once per variable.
_TABLES: dict = {}


def _table(variable: FuzzyVariable, form: str) -> ContributionTable:
    key = (json.dumps(variable.to_dict(), sort_keys=True), form)
    if key not in _TABLES:
        _TABLES[key] = ContributionTable.of(variable, form)
    return _TABLES[key]


def fused_certainty(betas: Sequence[np.ndarray], unknowns: Sequence[np.ndarray] | None = None,
                    n: int | None = None) -> np.ndarray:
    """Fused certainty, eq. 7: ``B = (1/n) sum_k beta_k`` (``beta_k = 0`` where UNKNOWN).

    Parameters
    ----------
    betas : sequence of ndarray
        Certainty factors ``beta_k`` in [0, 1], one per sensor (per cell or scalar).
    unknowns : sequence of ndarray of bool, optional
        UNKNOWN masks applying the unknown-cell rule.
    n : int, optional
        Number of on-board sensors (default: ``len(betas)``).

    Returns
    -------
    ndarray, float32, in [0, 1]
    """
    betas = [np.asarray(b, dtype=np.float32) for b in betas]
    if not betas:
        raise InputError("betas", "need at least one sensor")
    n = len(betas) if n is None else int(n)
    if n < len(betas):
        raise InputError("n", f"must be >= the number of maps ({len(betas)}), got {n}")
    if unknowns is None:
        unknowns = [None] * len(betas)
    total = None
    for b, u in zip(betas, unknowns, strict=True):
        term = b if u is None else np.where(np.asarray(u, dtype=bool), np.float32(0.0), b)
        total = term.astype(np.float32, copy=True) if total is None else total + term
    total /= np.float32(n)
    return total


@dataclass(frozen=True, eq=False)
class FusedMap:
    """The fused result of one frame.

    Attributes
    ----------
    hazard : HazardMap
        F-hazard H (0..255, 255 safe) with its UNKNOWN mask, sensor ``"fused"``.
    certainty : ndarray (rows, cols), float32
        Fused certainty B in [0, 1] (eq. 7); 0 where UNKNOWN.
    sensors : tuple of str
        Names of the fused sensors, in order.
    aligned : tuple of HazardMap
        Each sensor's map on the common grid (empty for a map read from a file).
    betas : tuple of ndarray
        Each sensor's certainty factor per cell, in the order of ``sensors``, 0 where it
        is UNKNOWN (a file keeps them as channels ``B.<sensor>``; empty for a file
        without them).
    metadata : dict
        Provenance (forms, rule sets, altitude, ...), JSON-serialisable.
    resolved : ndarray of bool (rows, cols) or None
        Cells that a sensor whose cells resolve the lander saw
        (:func:`landsight.fusion.multisensor.fuse_sensors` with ``footprint_m``); only they
        can be landable. None: every known cell (a fusion without a lander).
    """

    hazard: HazardMap
    certainty: np.ndarray
    sensors: tuple = ()
    aligned: tuple = ()
    betas: tuple = ()
    metadata: dict = field(default_factory=dict)
    resolved: np.ndarray | None = None

    def __post_init__(self) -> None:
        b = np.asarray(self.certainty, dtype=np.float32)
        self.hazard.grid.check_array(b, "certainty")
        object.__setattr__(self, "certainty", np.where(self.hazard.unknown, 0.0, b)
                           .astype(np.float32))
        if self.resolved is not None:
            r = self.hazard.grid.check_array(np.asarray(self.resolved, dtype=bool), "resolved")
            object.__setattr__(self, "resolved", r & self.hazard.known)

    @property
    def grid(self) -> GeoGrid:
        return self.hazard.grid

    def landable(self) -> np.ndarray:
        """Where the fused map's landing decision (``metadata["decision"]``) calls the
        lander landable: H and, where the decision asks, B, on ``resolved`` cells only
        (bool, False where UNKNOWN): a sensor coarser than the lander never blesses a
        site on its own."""
        ok = self.hazard.landable(certainty=self.certainty)
        return ok if self.resolved is None else ok & self.resolved

    @property
    def unknown(self) -> np.ndarray:
        return self.hazard.unknown

    def preview(self) -> np.ndarray:
        """Two panels side by side as a uint8 BGR image: H in the paper's gray scale (255
        light = safe) and B (white = certain), UNKNOWN in
        :data:`landsight.hazard.maps.UNKNOWN_BGR` on both, a white gap between."""
        h = np.clip(self.hazard.value, 0, 255).astype(np.uint8)
        b = np.clip(self.certainty * 255.0 + 0.5, 0, 255).astype(np.uint8)
        panels = [gray_preview(gray, self.unknown) for gray in (h, b)]
        gap = np.full((self.grid.rows, max(2, self.grid.cols // 64), 3), 255, np.uint8)
        return np.concatenate([panels[0], gap, panels[1]], axis=1)


def fuse_maps(maps: Sequence[HazardMap], betas: Sequence[np.ndarray],
              names: Sequence[str] | None = None, output: FuzzyVariable | None = None,
              form: FusionForm = "literal", n: int | None = None,
              metadata: dict | None = None,
              decision: LandingDecision | None = None,
              resolved: np.ndarray | None = None) -> FusedMap:
    """Fuse maps already on one grid (eqs. 5 and 7).

    Parameters
    ----------
    maps : sequence of HazardMap
        Aligned T-hazard maps, all on the same grid.
    betas : sequence of ndarray or float
        Each sensor's certainty factor, per cell (shape of the grid) or scalar.
    names : sequence of str, optional
        Sensor names (default: each map's ``sensor``).
    output : FuzzyVariable, optional
        Output sets (default: :func:`default_output_variable`).
    form : {"literal", "general"}
        Eq. 5 form.
    n : int, optional
        Number of on-board sensors in eq. 7 (default ``len(maps)``).
    metadata : dict, optional
        Provenance stored with the result.
    decision : LandingDecision, optional
        The fused map's landing decision (default: the shipped one of ``form``,
        :func:`landsight.fusion.decision.fused_decision`), in ``metadata["decision"]``.
    resolved : ndarray of bool, optional
        :attr:`FusedMap.resolved`.
    """
    maps = list(maps)
    if not maps:
        raise InputError("maps", "at least one map is required")
    grid = maps[0].grid
    for k, m in enumerate(maps):
        if m.grid != grid:
            raise InputError(f"maps[{k}]", f"grid {m.grid} differs from {grid}: align first")
    names = tuple(names) if names is not None else tuple(m.sensor for m in maps)
    if len(names) != len(maps) or len(betas) != len(maps):
        raise InputError("betas", "need one beta and one name per map")
    unknowns = [m.unknown for m in maps]
    full = [np.where(u, np.float32(0.0), np.asarray(b, dtype=np.float32))
            for b, u in zip(betas, unknowns, strict=True)]
    h, unknown = fuse_hazard([m.value for m in maps], unknowns, full, output, form)
    b = fused_certainty(full, n=n)
    if decision is None:
        from landsight.fusion.decision import fused_decision

        decision = fused_decision(form)
    meta = {"form": form, **(metadata or {}), "decision": decision.to_dict()}
    hz = HazardMap(value=h, unknown=unknown, grid=grid, sensor="fused", metadata=meta)
    return FusedMap(hazard=hz, certainty=b, sensors=names, aligned=tuple(maps),
                    betas=tuple(full), metadata=meta, resolved=resolved)
