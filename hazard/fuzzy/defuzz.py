"""Defuzzification of an aggregated fuzzy output, exact and vectorised over cells.

Howard & Seraji 2004 (section II-B, and eq. 5 for fusion) defuzzify the rule-base
output into a crisp hazard value. Three methods are implemented:

* ``centroid``: exact centroid ``int y mu(y) dy / int mu(y) dy`` of the aggregated
  output over the output variable's range. The output sets are piecewise linear and
  implication clips (min) or scales (product) them, aggregation takes the max or the
  bounded sum, so the aggregated function is piecewise linear. Its vertices are the
  sets' breakpoints, the crossings of set edges, and (per cell) the points where an
  edge reaches a firing strength (clip) or two scaled edges cross (product). All of
  them are computed in closed form per cell, and the function is integrated exactly
  between consecutive vertices - no sampling grid.
* ``mom``: mean of maxima of the same aggregated function (the centre of mass of the
  set of maximising points: plateaus by length, isolated maxima counted once each).
* ``peak_area``: the paper's weighted form ``sum_j w_j A_j p_j / sum_j w_j A_j`` over
  output sets ``j`` with strength ``w_j``, area ``A_j`` and peak ``p_j`` - the same
  expression as fusion eq. 5, exposed as :func:`peak_area_average`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.fuzzy.membership import Membership, PiecewiseLinear
from landsight.hazard.fuzzy.variables import FuzzyVariable

IMPLICATIONS = ("min", "product")
AGGREGATIONS = ("max", "sum")
DEFUZZIFIERS = ("centroid", "mom", "peak_area")

_TOL = 1e-12


def peak_area_average(weights: Mapping[str, np.ndarray],
                      sets: FuzzyVariable | Mapping[str, Membership]) -> np.ndarray:
    """The peak/area weighted average ``sum_j w_j A_j p_j / sum_j w_j A_j``.

    This is the defuzzifier of Howard & Seraji's rule bases and, with ``w`` the
    certainty-weighted degrees of each sensor's hazard in each output set, their
    fusion eq. 5.

    Parameters
    ----------
    weights : dict of set name to ndarray
        Strength ``w_j`` (>= 0) of each output set, arrays of one common shape.
    sets : FuzzyVariable or dict of set name to Membership
        Where peaks ``p_j`` and areas ``A_j`` come from: a variable's sets within its
        range, or memberships' own ``.peak``/``.area`` (bounded sets only).

    Returns
    -------
    ndarray, float64
        The average; NaN where ``sum_j w_j A_j == 0`` (no set has weight).
    """
    if not weights:
        raise InputError("weights", "needs at least one output set")
    num = None
    den = None
    for name, w in weights.items():
        if isinstance(sets, FuzzyVariable):
            p, a = sets.peak(name), sets.area(name)
        else:
            if name not in sets:
                raise InputError("weights", f"set {name!r} is not among {list(sets)}")
            p, a = float(sets[name].peak), float(sets[name].area)
        wa = np.asarray(w, dtype=np.float64) * a
        num = wa * p if num is None else num + wa * p
        den = wa.copy() if den is None else den + wa
    with np.errstate(invalid="ignore", divide="ignore"):
        out = num / den
    return np.where(den > 0, out, np.nan)


@dataclass(frozen=True, eq=False)
class OutputGeometry:
    """The output sets sliced at their common breakpoints (precomputed once).

    Attributes
    ----------
    x : ndarray (K + 1,)
        Sorted distinct breakpoints of all sets inside the range, plus the range ends.
    v0, v1 : ndarray (K, S)
        Value of each set at the start (right limit) and end (left limit) of each of
        the ``K`` intervals; each set is linear on every interval.
    names : tuple of str
        Set names, the ``S`` columns.
    """

    x: np.ndarray
    v0: np.ndarray
    v1: np.ndarray
    names: tuple

    @classmethod
    def of(cls, variable: FuzzyVariable) -> OutputGeometry:
        lo, hi = variable.range
        pts = [lo, hi]
        for name, m in variable.sets.items():
            if not isinstance(m, PiecewiseLinear):
                raise InputError(f"{variable.name}.sets.{name}",
                                 "centroid and mom defuzzification need piecewise-linear output "
                                 "sets (triangle, trapezoid, shoulder); use defuzz='peak_area'")
            pts.extend(b for b in m.breakpoints if lo < b < hi)
        x = np.unique(np.asarray(pts, dtype=np.float64))
        sets = list(variable.sets.values())
        v0 = np.array([[m.limits(p)[1] for m in sets] for p in x[:-1]])
        v1 = np.array([[m.limits(q)[0] for m in sets] for q in x[1:]])
        return cls(x=x, v0=v0, v1=v1, names=tuple(variable.sets))


# Internally the vertices are laid out (P, N) - one row per vertex slot, cells along
# the rows - so that every operation runs on contiguous rows of N cells.


def _combined(t, w, v0, d, implication, aggregation):
    """Max or (unbounded) sum over terms of the implied memberships at positions ``t``
    (P, N); ``w`` is (T, N)."""
    acc = None
    for i in range(w.shape[0]):
        val = t * d[i]
        val += v0[i]
        if implication == "min":
            np.minimum(val, w[i], out=val)
        else:
            val *= w[i]
        if acc is None:
            acc = val
        elif aggregation == "max":
            np.maximum(acc, val, out=acc)
        else:
            acc += val
    return acc


def _candidates(w, v0, d, implication, aggregation):
    """Local positions in [0, 1], (P, N) sorted along P, where the aggregated function
    may have a vertex; ``w`` is (T, N)."""
    nt, n = w.shape
    fixed = [0.0, 1.0]
    for i in range(nt):  # crossings of two set edges (cell independent)
        for j in range(i + 1, nt):
            dd = d[i] - d[j]
            if dd != 0.0:
                t = (v0[j] - v0[i]) / dd
                if 0.0 < t < 1.0:
                    fixed.append(float(t))
    rows = [np.full(n, t) for t in fixed]
    with np.errstate(divide="ignore", invalid="ignore"):
        if implication == "min":
            # an edge reaching a firing strength: of any term (max) / its own term (sum)
            for i in range(nt):
                if d[i] == 0.0:
                    continue
                levels = range(nt) if aggregation == "max" else (i,)
                for q in levels:
                    rows.append((w[q] - v0[i]) / d[i])
        elif aggregation == "max":
            for i in range(nt):  # two scaled edges crossing
                for j in range(i + 1, nt):
                    den = w[i] * d[i] - w[j] * d[j]
                    rows.append(-(w[i] * v0[i] - w[j] * v0[j]) / den)
    t = np.stack(rows, axis=0)
    t[~np.isfinite(t)] = 0.0
    np.clip(t, 0.0, 1.0, out=t)
    t.sort(axis=0)
    return t


def _interval_vertices(w: np.ndarray, term_sets: np.ndarray, geometry: OutputGeometry,
                       implication: str, aggregation: str):
    """Yield vertices ``(y, mu)``, each (P_k, N), interval by interval; ``w`` is (T, N)."""
    n = w.shape[1]
    for k in range(len(geometry.x) - 1):
        x0, x1 = geometry.x[k], geometry.x[k + 1]
        v0 = geometry.v0[k][term_sets]
        v1 = geometry.v1[k][term_sets]
        active = (v0 > 0) | (v1 > 0)
        if not active.any():
            yield np.tile([[x0], [x1]], (1, n)), np.zeros((2, n))
            continue
        wa = w[active]
        v0, d = v0[active], v1[active] - v0[active]
        t = _candidates(wa, v0, d, implication, aggregation)
        if aggregation == "max":
            mu = _combined(t, wa, v0, d, implication, aggregation)
        else:
            s = _combined(t, wa, v0, d, implication, aggregation)
            # split each segment where the unbounded sum crosses 1 so min(1, s) stays linear
            s0, s1 = s[:-1], s[1:]
            with np.errstate(divide="ignore", invalid="ignore"):
                tau = (1.0 - s0) / (s1 - s0)
            cross = ((s0 - 1.0) * (s1 - 1.0) < 0) & np.isfinite(tau)
            tau = np.where(cross, tau, 1.0)
            tm = t[:-1] + tau * (t[1:] - t[:-1])
            t = np.concatenate([t[:1], np.stack([tm, t[1:]], axis=1).reshape(-1, n)], axis=0)
            sm = np.where(cross, 1.0, s1)
            s = np.concatenate([s[:1], np.stack([sm, s1], axis=1).reshape(-1, n)], axis=0)
            mu = np.minimum(s, 1.0)
        t *= x1 - x0
        t += x0
        yield t, mu


def _check_strengths(strengths: np.ndarray, term_sets: np.ndarray) -> np.ndarray:
    w = np.asarray(strengths, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != len(term_sets):
        raise InputError("strengths", f"must be (N, {len(term_sets)}), got {w.shape}")
    return np.ascontiguousarray(w.T)


def aggregated_centroid(strengths: np.ndarray, term_sets: np.ndarray,
                        geometry: OutputGeometry, implication: str = "min",
                        aggregation: str = "max") -> tuple[np.ndarray, np.ndarray]:
    """Exact ``(area, centroid)`` (N,) of the aggregated output, integrated interval by
    interval (arguments as :func:`aggregated_polyline`; centroid NaN where area is 0)."""
    w = _check_strengths(strengths, term_sets)
    n_terms, n = w.shape
    # Cells whose terms all fire fully or not at all (deep inside a set's core: most
    # cells of a real map) share a handful of patterns; integrate each pattern once.
    crisp = np.all((w == 0.0) | (w == 1.0), axis=0)
    if n_terms <= 62 and crisp.sum() > 256:
        codes = (w[:, crisp] > 0.0).T.astype(np.int64) @ (np.int64(1) << np.arange(n_terms))
        patterns, inverse = np.unique(codes, return_inverse=True)
        bits = ((patterns[:, None] >> np.arange(n_terms)) & 1).astype(np.float64)
        a_p, c_p = _integrate(np.ascontiguousarray(bits.T), term_sets, geometry, implication,
                              aggregation)
        area, centroid = np.empty(n), np.empty(n)
        area[crisp], centroid[crisp] = a_p[inverse], c_p[inverse]
        if (~crisp).any():
            area[~crisp], centroid[~crisp] = _integrate(
                np.ascontiguousarray(w[:, ~crisp]), term_sets, geometry, implication,
                aggregation)
        return area, centroid
    return _integrate(w, term_sets, geometry, implication, aggregation)


def _integrate(w: np.ndarray, term_sets: np.ndarray, geometry: OutputGeometry,
               implication: str, aggregation: str) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``(area, centroid)`` of strengths ``w`` given as (T, N)."""
    area = np.zeros(w.shape[1])
    moment = np.zeros(w.shape[1])
    for y, mu in _interval_vertices(w, term_sets, geometry, implication, aggregation):
        a, m = _segment_integrals(y, mu)
        area += a
        moment += m
    with np.errstate(invalid="ignore", divide="ignore"):
        c = moment / area
    return area, np.where(area > 0, c, np.nan)


def aggregated_polyline(strengths: np.ndarray, term_sets: np.ndarray, geometry: OutputGeometry,
                        implication: str = "min", aggregation: str = "max"
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(y, mu)`` of the aggregated output of each cell, sorted by ``y``.

    Parameters
    ----------
    strengths : ndarray (N, T)
        Firing strength of each term (a rule, or an output set when aggregation is max).
    term_sets : ndarray (T,) of int
        Output set index (column of ``geometry``) of each term.
    geometry : OutputGeometry
    implication : {"min", "product"}
        Clip or scale the consequent set by the strength.
    aggregation : {"max", "sum"}
        Max, or bounded sum ``min(1, sum)``, of the implied sets.

    Returns
    -------
    y, mu : ndarray (N, P)
        The aggregated function is linear between consecutive vertices (a repeated
        ``y`` may occur; segments of zero length contribute nothing).
    """
    w = _check_strengths(strengths, term_sets)
    ys, mus = zip(*_interval_vertices(w, term_sets, geometry, implication, aggregation),
                  strict=True)
    return np.concatenate(ys, axis=0).T, np.concatenate(mus, axis=0).T


def _segment_integrals(y: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``int mu dy`` and ``int y mu dy`` (N,) of polylines with vertices (P, N) sorted
    along axis 0 (exact for a piecewise-linear ``mu``)."""
    y0, y1 = y[:-1], y[1:]
    f0, f1 = mu[:-1], mu[1:]
    dy = y1 - y0
    area = 0.5 * np.sum(dy * (f0 + f1), axis=0)
    moment = np.sum(dy * ((2.0 * y0 + y1) * f0 + (y0 + 2.0 * y1) * f1), axis=0) / 6.0
    return area, moment


def polyline_mean_of_maxima(y: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Mean of maxima of piecewise-linear functions given by sorted vertices.

    The maximum of a piecewise-linear function is reached at vertices; where it is
    reached on segments of positive length (plateaus) the result is their centre of
    mass, otherwise the mean of the distinct maximising vertices. NaN where the
    maximum is 0 (nothing fired).
    """
    top = mu.max(axis=1, keepdims=True)
    at = mu >= top - _TOL
    dy = np.diff(y, axis=1)
    plateau = at[:, :-1] & at[:, 1:] & (dy > 0)
    length = np.sum(np.where(plateau, dy, 0.0), axis=1)
    moment = np.sum(np.where(plateau, dy * 0.5 * (y[:, :-1] + y[:, 1:]), 0.0), axis=1)
    # a maximising vertex repeated at the same y (duplicates from clamping, or the two
    # sides of a vertical edge) is counted once
    dup = np.zeros_like(at)
    dup[:, 1:] = at[:, :-1] & (y[:, 1:] == y[:, :-1])
    pts = at & ~dup
    cnt = pts.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mom = np.where(length > 0, moment / length,
                       np.sum(np.where(pts, y, 0.0), axis=1) / cnt)
    return np.where(top[:, 0] > 0, mom, np.nan)
