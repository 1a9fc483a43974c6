"""Exact per-sensor terms of eq. 5 as tables over the hazard value (a fast path).

For one sensor, the numerator and denominator terms of Howard & Seraji's eq. 5
(docs/method.md section 7) depend only on its hazard value ``h``:

* literal form: ``num(h) = p_j* A_j*`` and ``den(h) = A_j*`` with ``j*`` the set of
  largest degree (ties: the earlier, less safe set);
* general form: ``num(h) = sum_j mu_j(h) p_j A_j`` and ``den(h) = sum_j mu_j(h) A_j``.

With piecewise-linear output sets (triangles, trapezoids, shoulders) both are piecewise
linear in ``h`` (literal: piecewise constant): linear between the sets' breakpoints and,
for the literal form, the crossings of two sets' edges, where the largest set is fixed.
:class:`ContributionTable` slices the range there once, from the hazard engine's own
membership functions, peaks and areas (:class:`landsight.hazard.fuzzy.defuzz.OutputGeometry`,
``FuzzyVariable.peak/area``), and evaluates a whole map with a bucket search (a few
compares) and two gathers per sensor - the same numbers as fuzzifying every cell, far
faster. The value
*at* every slice point is taken from the memberships themselves, so vertical edges
(the UNSAFE set's at 0) and ties are exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.hazard.fuzzy.defuzz import OutputGeometry
from landsight.hazard.fuzzy.membership import PiecewiseLinear
from landsight.hazard.fuzzy.variables import FuzzyVariable


def _literal_terms(variable: FuzzyVariable, x) -> tuple[np.ndarray, np.ndarray]:
    """``(p A, A)`` of the set of largest degree at the values ``x`` (ties: earlier set)."""
    x = np.atleast_1d(np.asarray(x, dtype=np.float64))
    names = list(variable.sets)
    deg = np.stack([variable.sets[n](x) for n in names])
    j = np.argmax(deg, axis=0)  # first maximum: the less safe set on ties
    pa = np.array([variable.peak(n) * variable.area(n) for n in names])
    a = np.array([variable.area(n) for n in names])
    return pa[j], a[j]


def _general_terms(variable: FuzzyVariable, x) -> tuple[np.ndarray, np.ndarray]:
    """``(sum_j mu_j p_j A_j, sum_j mu_j A_j)`` at the values ``x``."""
    x = np.atleast_1d(np.asarray(x, dtype=np.float64))
    num = np.zeros_like(x)
    den = np.zeros_like(x)
    for n, m in variable.sets.items():
        mu = m(x)
        num += mu * variable.peak(n) * variable.area(n)
        den += mu * variable.area(n)
    return num, den


@dataclass(frozen=True, eq=False)
class ContributionTable:
    """Piecewise-linear tables of one sensor's eq. 5 terms over the output range.

    Bucket ``i`` of a value ``h`` is ``searchsorted(points, h)``: bucket 0 is
    ``h <= points[0]``, bucket ``i`` is ``points[i-1] < h <= points[i]``. On its open
    part the terms are ``a + b h``; at its right end ``points[i]`` they are ``at_point``.

    Attributes
    ----------
    points : ndarray (K,)
        Slice points (range ends, breakpoints and, literal form, crossings).
    num_a, num_b, den_a, den_b : ndarray (K + 1,)
        Intercept and slope of the numerator and denominator terms per bucket.
    num_at, den_at : ndarray (K,)
        Exact terms at each slice point.
    form : str
    """

    points: np.ndarray
    num_a: np.ndarray
    num_b: np.ndarray
    den_a: np.ndarray
    den_b: np.ndarray
    num_at: np.ndarray
    den_at: np.ndarray
    form: str

    @staticmethod
    def supports(variable: FuzzyVariable) -> bool:
        """Whether the tables are exact for these sets (all piecewise linear)."""
        return all(isinstance(m, PiecewiseLinear) for m in variable.sets.values())

    @classmethod
    def of(cls, variable: FuzzyVariable, form: str) -> ContributionTable:
        geo = OutputGeometry.of(variable)
        pts = list(geo.x)
        if form == "literal":
            # Where two sets' edges cross inside an interval the largest set may change.
            d = geo.v1 - geo.v0
            for k in range(len(geo.x) - 1):
                for i in range(d.shape[1]):
                    for j in range(i + 1, d.shape[1]):
                        dd = d[k, i] - d[k, j]
                        if dd != 0.0:
                            t = (geo.v0[k, j] - geo.v0[k, i]) / dd
                            if 0.0 < t < 1.0:
                                pts.append(geo.x[k] + t * (geo.x[k + 1] - geo.x[k]))
        points = np.unique(np.asarray(pts, dtype=np.float64))
        terms = _literal_terms if form == "literal" else _general_terms
        num_at, den_at = terms(variable, points)
        k = len(points)
        num_a = np.zeros(k + 1)
        num_b = np.zeros(k + 1)
        den_a = np.zeros(k + 1)
        den_b = np.zeros(k + 1)
        num_a[0], den_a[0] = num_at[0], den_at[0]  # h <= lo: the range end itself
        for i in range(1, k):
            x0, x1 = points[i - 1], points[i]
            # Terms are linear on the open interval: fit through two interior points.
            q = np.array([x0 + 0.25 * (x1 - x0), x0 + 0.75 * (x1 - x0)])
            n, dn = terms(variable, q)
            num_b[i] = (n[1] - n[0]) / (q[1] - q[0])
            den_b[i] = (dn[1] - dn[0]) / (q[1] - q[0])
            num_a[i] = n[0] - num_b[i] * q[0]
            den_a[i] = dn[0] - den_b[i] * q[0]
        num_a[k], den_a[k] = num_at[-1], den_at[-1]  # h > hi: clamped to the range end
        return cls(points, num_a, num_b, den_a, den_b, num_at, den_at, form)

    def __post_init__(self) -> None:
        # float32 copies for evaluation, and the slice points whose exact value differs
        # from the bucket's line there (vertical edges): only those need a fix-up.
        k = len(self.points)
        i = np.arange(k)
        line_num = self.num_a[i] + self.num_b[i] * self.points
        line_den = self.den_a[i] + self.den_b[i] * self.points
        tol = 1e-9 * max(1.0, float(np.max(np.abs(self.num_at))))
        fix = (np.abs(line_num - self.num_at) > tol) | (np.abs(line_den - self.den_at) > tol)
        fix[0] = False  # bucket 0 is the range end itself, exact by construction
        object.__setattr__(self, "_f32", tuple(np.asarray(t, np.float32) for t in (
            self.points, self.num_a, self.num_b, self.den_a, self.den_b)))
        object.__setattr__(self, "_fix", np.flatnonzero(fix))

    def __call__(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` terms for every value of ``h`` (float32 arrays like ``h``).

        Values outside the output range are clamped to its ends (hazard maps hold
        0..255, the range of the hazard scale).
        """
        h = np.asarray(h, dtype=np.float32)
        pts, na, nb, da, db = self._f32
        if len(pts) < 255:
            # count of points below h (= searchsorted 'left'); a few branch-free compares
            # beat a binary search per cell.
            idx = np.zeros(h.shape, np.uint8)
            for p in pts:
                idx += h > p
        else:
            idx = np.searchsorted(pts, h, side="left")
        num = na.take(idx)
        den = da.take(idx)
        if self.form == "general":
            num += nb.take(idx) * h
            den += db.take(idx) * h
        for j in self._fix:  # exactly on a vertical edge: the memberships' own value
            on = h == pts[j]
            num[on] = np.float32(self.num_at[j])
            den[on] = np.float32(self.den_at[j])
        return num, den
