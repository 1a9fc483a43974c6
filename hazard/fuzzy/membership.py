"""Fuzzy membership functions (Howard & Seraji 2004, sections II-B/II-C, Fig. 2).

The paper draws its fuzzy sets but leaves their shapes open, so every set is data:
a frozen dataclass with vectorised evaluation, its peak (point of maximum
membership; the centre of a plateau) and its closed-form area. Piecewise-linear
sets also expose their breakpoints as a polyline, which the inference engine uses
to compute the exact centroid of an aggregated output (see :mod:`landsight.hazard.fuzzy.defuzz`).

Conventions
-----------
* Membership functions are defined on the whole real line; a variable's range
  (``lo, hi``) only bounds the open plateau of a shoulder when its area or peak is
  needed, and the integration domain of a defuzzifier.
* A degenerate edge (``a == b`` of a triangle) is a vertical edge: the set is 1 at
  ``b`` and 0 left of ``a`` - the same convention as scikit-fuzzy's ``trimf``.
* NaN inputs have membership 0 everywhere (the engine marks them UNKNOWN first).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from landsight.core.errors import InputError

Range = tuple[float, float]


def _as_float_array(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _rising(x: np.ndarray, a: float, b: float) -> np.ndarray:
    """0 at/below ``a``, 1 at/above ``b``, linear between (vertical step at ``a == b``)."""
    if b > a:
        return np.clip((x - a) / (b - a), 0.0, 1.0)
    return (x >= b).astype(np.float64)


def _falling(x: np.ndarray, c: float, d: float) -> np.ndarray:
    """1 at/below ``c``, 0 at/above ``d``, linear between (vertical step at ``c == d``)."""
    if d > c:
        return np.clip((d - x) / (d - c), 0.0, 1.0)
    return (x <= c).astype(np.float64)


def _finish(mu: np.ndarray, x: np.ndarray) -> np.ndarray:
    nan = np.isnan(x)
    if nan.any():
        mu = np.where(nan, 0.0, mu)
    return mu


def _check_order(kind: str, values: tuple[float, ...]) -> None:
    if not all(math.isfinite(v) for v in values):
        raise InputError(kind, f"breakpoints must be finite, got {values}")
    if any(values[i] > values[i + 1] for i in range(len(values) - 1)):
        raise InputError(kind, f"breakpoints must be non-decreasing, got {values}")


def _check_range(rng: Range | None) -> Range | None:
    if rng is None:
        return None
    lo, hi = float(rng[0]), float(rng[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise InputError("range", f"must be finite (lo, hi) with hi > lo, got {rng}")
    return (lo, hi)


class Membership(ABC):
    """Base of all membership functions: ``mu = f(x)`` with ``0 <= mu <= 1``."""

    #: Name of the shape in TOML/dict form (``type = "triangle"``...).
    kind: str = ""

    @abstractmethod
    def __call__(self, x) -> np.ndarray:
        """Membership degree of each ``x`` (float64 array of the same shape)."""

    @abstractmethod
    def peak_within(self, lo: float, hi: float) -> float:
        """Point of maximum membership restricted to ``[lo, hi]`` (plateau centre)."""

    @abstractmethod
    def area_within(self, lo: float, hi: float) -> float:
        """Closed-form area under the function over ``[lo, hi]``."""

    @abstractmethod
    def to_dict(self) -> dict:
        """The TOML/dict form accepted by :func:`membership_from_dict`."""

    @property
    def is_piecewise_linear(self) -> bool:
        return isinstance(self, PiecewiseLinear)


class PiecewiseLinear(Membership):
    """A membership function given by a polyline (``xs`` non-decreasing, ``ys`` in 0..1)."""

    @abstractmethod
    def polyline(self) -> tuple[np.ndarray, np.ndarray]:
        """``(xs, ys)``: vertices; a repeated ``x`` is a vertical edge (left then right
        value); beyond the first/last vertex the function is constant ``ys[0]``/``ys[-1]``."""

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The distinct x positions where the slope changes."""
        return tuple(float(v) for v in np.unique(self.polyline()[0]))

    def limits(self, p: float) -> tuple[float, float]:
        """One-sided limits ``(mu(p-), mu(p+))`` of the function at ``p``."""
        xs, ys = self.polyline()
        return _polyline_limit(xs, ys, p, "left"), _polyline_limit(xs, ys, p, "right")

    def area_within(self, lo: float, hi: float) -> float:
        lo, hi = float(lo), float(hi)
        if hi <= lo:
            return 0.0
        xs, ys = self.polyline()
        pts = np.unique(np.concatenate([[lo, hi], xs[(xs > lo) & (xs < hi)]]))
        total = 0.0
        for p, q in zip(pts[:-1], pts[1:], strict=True):
            total += 0.5 * (q - p) * (_polyline_limit(xs, ys, p, "right")
                                      + _polyline_limit(xs, ys, q, "left"))
        return float(total)

    def peak_within(self, lo: float, hi: float) -> float:
        """Centre of the set of points of ``[lo, hi]`` where the function is maximal."""
        lo, hi = float(lo), float(hi)
        xs, ys = self.polyline()
        pts = np.unique(np.concatenate([[lo, hi], xs[(xs > lo) & (xs < hi)]]))
        # values approaching each point from either side inside [lo, hi]
        vals = []
        for i, p in enumerate(pts):
            left = _polyline_limit(xs, ys, p, "left") if i > 0 else -1.0
            right = _polyline_limit(xs, ys, p, "right") if i < len(pts) - 1 else -1.0
            at = float(self(np.array([p]))[0])
            vals.append(max(left, right, at))
        vals = np.asarray(vals)
        top = vals.max()
        where = np.flatnonzero(vals >= top - 1e-12)
        # maximal points are a union of plateaus/vertices: take the centre of their hull,
        # which for a single plateau is its centre and for a single vertex the vertex.
        return float(0.5 * (pts[where[0]] + pts[where[-1]]))


def _polyline_limit(xs: np.ndarray, ys: np.ndarray, p: float, side: str) -> float:
    """One-sided limit of the polyline at ``p`` (``side`` = "left" or "right")."""
    n = len(xs)
    if side == "right":
        i = int(np.searchsorted(xs, p, side="right")) - 1  # last vertex <= p
        if i < 0:
            return float(ys[0])
        if xs[i] == p or i == n - 1:
            return float(ys[i])
        t = (p - xs[i]) / (xs[i + 1] - xs[i])
        return float(ys[i] + t * (ys[i + 1] - ys[i]))
    j = int(np.searchsorted(xs, p, side="left"))  # first vertex >= p
    if j >= n:
        return float(ys[-1])
    if xs[j] == p or j == 0:
        return float(ys[j])
    t = (p - xs[j - 1]) / (xs[j] - xs[j - 1])
    return float(ys[j - 1] + t * (ys[j] - ys[j - 1]))


@dataclass(frozen=True)
class Triangle(PiecewiseLinear):
    """Triangle rising from ``a`` to 1 at ``b``, falling to 0 at ``c`` (``a <= b <= c``).

    ``a == b`` or ``b == c`` gives a right-angled triangle with a vertical edge
    (e.g. the paper's UNSAFE ``(0, 0, 85)``).
    """

    a: float
    b: float
    c: float
    kind = "triangle"

    def __post_init__(self) -> None:
        _check_order("triangle", (self.a, self.b, self.c))
        if self.c <= self.a:
            raise InputError("triangle", f"needs a < c, got {(self.a, self.b, self.c)}")

    def __call__(self, x) -> np.ndarray:
        x = _as_float_array(x)
        mu = np.minimum(_rising(x, self.a, self.b), _falling(x, self.b, self.c))
        return _finish(mu, x)

    def polyline(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([self.a, self.b, self.c], float), np.array([0.0, 1.0, 0.0])

    @property
    def peak(self) -> float:
        return float(self.b)

    @property
    def area(self) -> float:
        return 0.5 * float(self.c - self.a)

    def to_dict(self) -> dict:
        return {"type": self.kind, "points": [self.a, self.b, self.c]}


@dataclass(frozen=True)
class Trapezoid(PiecewiseLinear):
    """Trapezoid: 0 at ``a``, 1 on ``[b, c]``, 0 at ``d`` (``a <= b <= c <= d``)."""

    a: float
    b: float
    c: float
    d: float
    kind = "trapezoid"

    def __post_init__(self) -> None:
        _check_order("trapezoid", (self.a, self.b, self.c, self.d))
        if self.d <= self.a:
            raise InputError("trapezoid", f"needs a < d, got {(self.a, self.b, self.c, self.d)}")

    def __call__(self, x) -> np.ndarray:
        x = _as_float_array(x)
        mu = np.minimum(_rising(x, self.a, self.b), _falling(x, self.c, self.d))
        return _finish(mu, x)

    def polyline(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.array([self.a, self.b, self.c, self.d], float),
                np.array([0.0, 1.0, 1.0, 0.0]))

    @property
    def peak(self) -> float:
        return 0.5 * float(self.b + self.c)

    @property
    def area(self) -> float:
        return 0.5 * float((self.d - self.a) + (self.c - self.b))

    def to_dict(self) -> dict:
        return {"type": self.kind, "points": [self.a, self.b, self.c, self.d]}


@dataclass(frozen=True)
class Shoulder(PiecewiseLinear):
    """Open shoulder: ``side="left"`` is 1 at/below ``a`` falling to 0 at ``b``;
    ``side="right"`` is 0 at/below ``a`` rising to 1 at ``b`` and 1 beyond.

    The plateau is open, so :attr:`area` and :attr:`peak` need ``range`` (the
    variable's ``(lo, hi)``); :meth:`area_within`/:meth:`peak_within` take it explicitly.
    """

    a: float
    b: float
    side: str = "left"
    range: Range | None = None

    def __post_init__(self) -> None:
        _check_order(f"{self.side}_shoulder", (self.a, self.b))
        if self.side not in ("left", "right"):
            raise InputError("side", f"must be 'left' or 'right', got {self.side!r}")
        object.__setattr__(self, "range", _check_range(self.range))

    @property
    def kind(self) -> str:  # type: ignore[override]
        return f"{self.side}_shoulder"

    def __call__(self, x) -> np.ndarray:
        x = _as_float_array(x)
        mu = _falling(x, self.a, self.b) if self.side == "left" else _rising(x, self.a, self.b)
        return _finish(mu, x)

    def polyline(self) -> tuple[np.ndarray, np.ndarray]:
        ys = [1.0, 0.0] if self.side == "left" else [0.0, 1.0]
        return np.array([self.a, self.b], float), np.array(ys)

    def _require_range(self) -> Range:
        if self.range is None:
            raise InputError(self.kind, "an open shoulder needs range=(lo, hi) for area/peak")
        return self.range

    @property
    def peak(self) -> float:
        return self.peak_within(*self._require_range())

    @property
    def area(self) -> float:
        return self.area_within(*self._require_range())

    def to_dict(self) -> dict:
        return {"type": self.kind, "points": [self.a, self.b]}


@dataclass(frozen=True)
class LeftShoulder(Shoulder):
    """1 at/below ``a``, falling linearly to 0 at ``b`` (open to the left)."""

    side: str = field(default="left", init=False)


@dataclass(frozen=True)
class RightShoulder(Shoulder):
    """0 at/below ``a``, rising linearly to 1 at ``b`` and 1 beyond (open to the right)."""

    side: str = field(default="right", init=False)


@dataclass(frozen=True)
class Gaussian(Membership):
    """``exp(-(x - mean)^2 / (2 sigma^2))``, ``sigma > 0``."""

    mean: float
    sigma: float
    kind = "gaussian"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean) and math.isfinite(self.sigma) and self.sigma > 0):
            raise InputError("gaussian", f"needs finite mean and sigma > 0, got "
                                         f"{(self.mean, self.sigma)}")

    def __call__(self, x) -> np.ndarray:
        x = _as_float_array(x)
        return _finish(np.exp(-0.5 * ((x - self.mean) / self.sigma) ** 2), x)

    @property
    def peak(self) -> float:
        return float(self.mean)

    @property
    def area(self) -> float:
        """Area over the whole real line, ``sigma sqrt(2 pi)``."""
        return float(self.sigma * math.sqrt(2.0 * math.pi))

    def peak_within(self, lo: float, hi: float) -> float:
        return float(min(max(self.mean, lo), hi))

    def area_within(self, lo: float, hi: float) -> float:
        s = self.sigma * math.sqrt(2.0)
        return float(0.5 * self.area * (math.erf((hi - self.mean) / s)
                                        - math.erf((lo - self.mean) / s)))

    def to_dict(self) -> dict:
        return {"type": self.kind, "mean": self.mean, "sigma": self.sigma}


_SHAPES = {
    "triangle": (Triangle, 3),
    "trapezoid": (Trapezoid, 4),
    "left_shoulder": (LeftShoulder, 2),
    "right_shoulder": (RightShoulder, 2),
}


def membership_from_dict(d: dict, range: Range | None = None) -> Membership:  # noqa: A002
    """Build a membership function from its TOML/dict form.

    Parameters
    ----------
    d : dict
        ``{"type": "triangle", "points": [a, b, c]}``, ``"trapezoid"`` (4 points),
        ``"left_shoulder"``/``"right_shoulder"`` (2 points; or ``"shoulder"`` with
        ``side = "left"|"right"``) or
        ``{"type": "gaussian", "mean": m, "sigma": s}``.
    range : (lo, hi), optional
        The variable's range, stored on shoulders for their area and peak.

    Raises
    ------
    InputError
        Unknown type, wrong number of points, or invalid breakpoints.
    """
    if not isinstance(d, dict) or "type" not in d:
        raise InputError("membership", f"needs a 'type' key, got {d!r}")
    kind = str(d["type"]).lower().replace("-", "_")
    if kind == "shoulder":
        side = str(d.get("side", "")).lower()
        if side not in ("left", "right"):
            raise InputError("shoulder.side", f"must be 'left' or 'right', got {d.get('side')!r}")
        kind = f"{side}_shoulder"
    if kind == "gaussian":
        try:
            return Gaussian(float(d["mean"]), float(d["sigma"]))
        except KeyError as exc:
            raise InputError("gaussian", f"missing key {exc.args[0]!r}") from None
    if kind not in _SHAPES:
        raise InputError("membership.type",
                         f"must be one of {sorted([*_SHAPES, 'gaussian'])}, got {d['type']!r}")
    cls, n = _SHAPES[kind]
    pts = d.get("points")
    if pts is None or len(pts) != n:
        raise InputError(f"{kind}.points", f"needs exactly {n} numbers, got {pts!r}")
    try:
        vals = [float(p) for p in pts]
    except (TypeError, ValueError):
        raise InputError(f"{kind}.points", f"must be numbers, got {pts!r}") from None
    if cls in (LeftShoulder, RightShoulder):
        return cls(*vals, range=range)
    return cls(*vals)
