"""Resampling of georeferenced maps onto another grid, keeping UNKNOWN honest.

Part of the data transformation of Howard & Seraji 2004 (section II-D, docs/method.md
section 5): after translation, every T-hazard map is "scaled to a common resolution".
Both grids are north-up :class:`landsight.scenes.grid.GeoGrid`; maps are matched through their
grids, never by array shape.

Two methods, chosen per map:

``"nearest"``
    Each target cell takes the source cell that contains the target cell's centre.
    It is UNKNOWN when that source cell is UNKNOWN or lies outside the source grid.
``"area"``
    Each target cell is the overlap-area-weighted mean of the **known** source cells
    it overlaps (UNKNOWN sources are ignored, never averaged in as a value). It is
    UNKNOWN when the known overlap covers no more than ``min_coverage`` of the target
    cell (default 0: any known overlap counts - a default of this project).

With either method a target cell whose source cells are all UNKNOWN (or outside the
source) is UNKNOWN. Axis-aligned grids make the area weights separable: the weight
of source cell (k, l) in target cell (i, j) is ``wy[i, k] * wx[j, l]``, so a map is
resampled with two sparse matrix products.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.sparse as sp

from landsight.core.errors import InputError, require_range
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid

Method = Literal["nearest", "area"]
METHODS = ("nearest", "area")


def check_method(method: str, field: str = "method") -> str:
    """Raise :class:`InputError` unless ``method`` is ``"nearest"`` or ``"area"``."""
    if method not in METHODS:
        raise InputError(field, f"must be one of {METHODS}, got {method!r}")
    return method


def _overlap_matrix(src_start: float, src_step: float, n_src: int, tgt_start: float,
                    tgt_step: float, n_tgt: int) -> sp.csr_matrix:
    """1-D overlap lengths (m) of target intervals with source intervals.

    Interval ``i`` of a axis spans ``[start + i step, start + (i + 1) step]``.
    Returns a sparse ``(n_tgt, n_src)`` matrix.
    """
    t0 = tgt_start + np.arange(n_tgt) * tgt_step
    t1 = t0 + tgt_step
    first = np.floor((t0 - src_start) / src_step).astype(np.int64)
    span = int(np.ceil(tgt_step / src_step)) + 1
    k = first[:, None] + np.arange(span)[None, :]
    s0 = src_start + k * src_step
    overlap = np.minimum(t1[:, None], s0 + src_step) - np.maximum(t0[:, None], s0)
    ok = (overlap > 1e-12 * tgt_step) & (k >= 0) & (k < n_src)
    rows = np.broadcast_to(np.arange(n_tgt)[:, None], k.shape)[ok]
    return sp.csr_matrix((overlap[ok], (rows, k[ok])), shape=(n_tgt, n_src))


def _nearest_index(src_start: float, src_step: float, n_src: int, tgt_start: float,
                   tgt_step: float, n_tgt: int) -> tuple[np.ndarray, np.ndarray]:
    """Source index containing each target centre, and whether it is inside the source."""
    centre = tgt_start + (np.arange(n_tgt) + 0.5) * tgt_step
    idx = np.floor((centre - src_start) / src_step).astype(np.int64)
    inside = (idx >= 0) & (idx < n_src)
    return np.clip(idx, 0, n_src - 1), inside


def resample_array(values: np.ndarray, known: np.ndarray, source: GeoGrid, target: GeoGrid,
                   method: Method = "nearest",
                   min_coverage: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Resample a 2-D array with a known-mask from ``source`` onto ``target``.

    Parameters
    ----------
    values : ndarray, shape ``source.shape``
        Cell values (any finite float; ignored where not ``known``).
    known : ndarray of bool, shape ``source.shape``
        True where the value is known (the complement of UNKNOWN).
    source, target : GeoGrid
        Grids of the input and of the result.
    method : {"nearest", "area"}
        See the module docstring.
    min_coverage : float
        ``"area"`` only: share of a target cell, in [0, 1), that known source cells must
        cover *more than* for the target cell to be known.

    Returns
    -------
    values : ndarray, shape ``target.shape``
        Resampled values, 0 where unknown: float64 for ``"area"``, the input's float
        type for ``"nearest"``.
    known : ndarray of bool, shape ``target.shape``
    """
    check_method(method)
    require_range("min_coverage", min_coverage, 0.0, 1.0, high_inclusive=False)
    source.check_array(values, "values")
    source.check_array(known, "known")
    values = np.asarray(values)
    if values.dtype.kind != "f":
        values = values.astype(np.float64)
    known = np.asarray(known, dtype=bool) & np.isfinite(values)
    # Columns run east from origin_x; rows run south from origin_y: use -y as the axis.
    x_args = (source.origin_x_m, source.cell_size_m, source.cols,
              target.origin_x_m, target.cell_size_m, target.cols)
    y_args = (-source.origin_y_m, source.cell_size_m, source.rows,
              -target.origin_y_m, target.cell_size_m, target.rows)
    zero = values.dtype.type(0.0)
    if method == "nearest":
        if source == target:
            return np.where(known, values, zero), known
        ci, cin = _nearest_index(*x_args)
        ri, rin = _nearest_index(*y_args)
        out_known = known.take(ri, axis=0).take(ci, axis=1)
        out_known &= rin[:, None] & cin[None, :]
        out = np.where(out_known, values.take(ri, axis=0).take(ci, axis=1), zero)
        return out, out_known
    values = np.where(known, values.astype(np.float64), 0.0)
    wx = _overlap_matrix(*x_args)
    wy = _overlap_matrix(*y_args)
    k = known.astype(np.float64)
    num = (wx @ (wy @ values).T).T
    den = (wx @ (wy @ k).T).T
    threshold = min_coverage * target.cell_size_m ** 2
    # Relative floor: overlaps below round-off of a cell area are not coverage.
    out_known = den > max(threshold, 1e-9 * target.cell_size_m ** 2)
    out = np.zeros(target.shape, dtype=np.float64)
    np.divide(num, den, out=out, where=out_known)
    return out, out_known


def resample_map(hazard: HazardMap, target: GeoGrid, method: Method = "nearest",
                 min_coverage: float = 0.0, layers=True) -> HazardMap:
    """A :class:`HazardMap` resampled onto ``target`` (see the module docstring).

    Parameters
    ----------
    hazard : HazardMap
        Map on its own grid.
    target : GeoGrid
        Grid of the result.
    method : {"nearest", "area"}
        Per-map choice.
    min_coverage : float
        ``"area"`` only, see :func:`resample_array`.
    layers : bool or iterable of str
        Which layers to resample too (each known where the map is known and the layer is
        finite): all (True), none (False) or those named; the others are dropped.

    Returns
    -------
    HazardMap
        Same sensor and metadata (plus ``resampled_from``), values float32 in 0..255.
    """
    if not isinstance(hazard, HazardMap):
        raise InputError("hazard", "must be a hazard.maps.HazardMap")
    value, known = resample_array(hazard.value, hazard.known, hazard.grid, target, method,
                                  min_coverage)
    out_layers = {}
    keep = set(hazard.layers) if layers is True else set(layers or ())
    for name, layer in hazard.layers.items():
        if name in keep:
            lv, lk = resample_array(np.asarray(layer, dtype=np.float64), hazard.known,
                                    hazard.grid, target, method, min_coverage)
            out_layers[name] = np.where(lk, lv, np.nan).astype(np.float32)
    meta = dict(hazard.metadata)
    meta["resampled_from"] = {"grid": hazard.grid.to_dict(), "method": method}
    return HazardMap(value=np.clip(value, 0.0, 255.0).astype(np.float32), unknown=~known,
                     grid=target, sensor=hazard.sensor, layers=out_layers, metadata=meta)
