"""The landing decision's part of a calibration: thresholds, their scores, the choice.

Every calibration of this project (:mod:`landsight.studies.calibration.lidar` for Table I,
:mod:`landsight.studies.calibration.radar`, :mod:`landsight.studies.calibration.camera`,
:mod:`landsight.studies.calibration.fused`) fits the decision of
:mod:`landsight.hazard.landing` beside the set shapes, with one objective, **precision
first and recall second**:

1. score every candidate (set shapes x ``landing_threshold`` x margin, or x
   ``min_certainty`` for a fused map) on every calibration group (terrain kind x noise
   level or sun elevation): the landable calls' precision (landable calls that are
   truly landable) and recall (truly landable cells called landable);
2. give every group a precision floor: the smaller of the target
   :data:`TARGET_PRECISION` and the best precision any candidate reaches there while
   still finding :data:`USEFUL_RECALL` of the most landable ground any candidate finds
   there (a fused map beyond the lidar's view can find only what the finer sensors
   resolve), less :data:`PRECISION_SLACK` - a group where the sensor cannot resolve
   the hazards is held near what the sensor can do there, and does not dictate the
   decision of every other terrain;
3. of the candidates at every floor (where none reaches them all, those that fall least
   short of them, within :data:`SHORTFALL_TIE`), take the largest smallest recall over
   the groups;
   ties: the larger mean recall, then the order of the candidates (the caller lists the
   more conservative first).

Thresholds: a grid from :data:`THRESHOLD_LOW` to :data:`THRESHOLD_HIGH` gray levels in
steps of :data:`THRESHOLD_STEP`, less every candidate within :data:`ATOM_CLEARANCE` of a
value that whole classes of cells take (``atoms``: a T map's plateau values, the fused
plateau values of :mod:`landsight.fusion.plateaus`), so that no decision is taken by
rounding.

Counting is by histogram: the counts of every threshold at once, from the values of the
truly landable and truly unlandable cells.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

#: Smallest precision of the landable calls on every calibration group (0.98 held out,
#: with a margin); a group's floor is the smaller of it and the best precision any
#: candidate reaches there at :data:`USEFUL_RECALL` less :data:`PRECISION_SLACK`.
TARGET_PRECISION = 0.985
USEFUL_RECALL = 0.6
PRECISION_SLACK = 0.01
#: Where no candidate reaches every floor: how far beyond the smallest shortfall a
#: candidate may fall short and still compete.
SHORTFALL_TIE = 0.0025
#: Landing-threshold grid (gray levels).
THRESHOLD_LOW = 100.0
THRESHOLD_HIGH = 225.0
THRESHOLD_STEP = 2.5
#: No candidate threshold lies this close to a value whole classes of cells take.
ATOM_CLEARANCE = 0.05
#: Grid of the shoulder-and-triangle set breakpoints ``(u, v)`` of the ground sensors'
#: rule bases, in units of the lander's limit.
U_GRID = tuple(round(0.1 * k, 2) for k in range(2, 10))
V_STEPS = (0.1, 0.2, 0.3, 0.4)


def candidates() -> list[tuple[float, float]]:
    """The ``(u, v)`` pairs of :data:`U_GRID` and :data:`V_STEPS` with ``v < 1``."""
    return [(u, round(u + dv, 2)) for u in U_GRID for dv in V_STEPS if u + dv < 1.0 - 1e-9]


def floor_text() -> str:
    """The precision floor of the objective, in words (for the files' headers)."""
    return (f"precision >= a floor per group: the smaller of {TARGET_PRECISION} and the best "
            f"precision any candidate reaches there at a recall >= {USEFUL_RECALL:g} x the "
            f"largest any reaches there, less {PRECISION_SLACK:g} "
            "(studies/calibration/decision.py)")


def threshold_grid(atoms: Iterable[float] = ()) -> np.ndarray:
    """The candidate landing thresholds (module docstring), ascending, float64."""
    grid = np.arange(THRESHOLD_LOW, THRESHOLD_HIGH + 1e-9, THRESHOLD_STEP)
    a = np.asarray(sorted(atoms), dtype=np.float64)
    if a.size:
        near = np.abs(grid[:, None] - a[None, :]).min(axis=1) < ATOM_CLEARANCE
        grid = grid[~near]
    return grid


@dataclass(frozen=True)
class Counts:
    """Landable calls against the truth, per candidate threshold (arrays of one length)."""

    tp: np.ndarray  # truly landable, called landable
    fp: np.ndarray  # truly unlandable, called landable
    fn: np.ndarray  # truly landable, not called landable
    tn: np.ndarray  # truly unlandable, not called landable

    def __add__(self, other: Counts) -> Counts:
        return Counts(self.tp + other.tp, self.fp + other.fp, self.fn + other.fn,
                      self.tn + other.tn)

    @staticmethod
    def zeros(n: int) -> Counts:
        z = np.zeros(n, np.int64)
        return Counts(z, z.copy(), z.copy(), z.copy())

    @property
    def precision(self) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.tp + self.fp > 0, self.tp / (self.tp + self.fp), np.nan)

    @property
    def recall(self) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.tp + self.fn > 0, self.tp / (self.tp + self.fn), np.nan)


def threshold_counts(values: np.ndarray, truth_safe: np.ndarray, evaluated: np.ndarray,
                     thresholds: np.ndarray) -> Counts:
    """Counts of the calls ``value >= t`` for every ``t`` of ``thresholds`` (ascending)
    over the ``evaluated`` cells; a cell whose value is NaN (UNKNOWN) is never landable.

    Parameters
    ----------
    values : ndarray
        Hazard values, gray levels (UNKNOWN as NaN or below every threshold).
    truth_safe : ndarray of bool
        Truly landable cells.
    evaluated : ndarray of bool
        Cells scored.
    thresholds : ndarray (k,)
        Ascending thresholds.
    """
    v = np.asarray(values, dtype=np.float64)
    e = np.asarray(evaluated, bool)
    ts = np.asarray(truth_safe, bool)
    t = np.asarray(thresholds, dtype=np.float64)
    # value >= t  <=>  t <= value: how many thresholds each value clears (float32 values
    # compared at float32, as the decision compares them)
    tf = t.astype(np.float32)

    def called(mask: np.ndarray) -> np.ndarray:
        x = v[mask & np.isfinite(v)].astype(np.float32)
        cleared = np.searchsorted(tf, x, side="right")  # thresholds <= value
        hist = np.bincount(cleared, minlength=len(t) + 1)
        # called at threshold k: every value that clears more than k thresholds
        return np.cumsum(hist[::-1])[::-1][1:]

    pos, neg = e & ts, e & ~ts
    tp = called(pos)
    fp = called(neg)
    return Counts(tp, fp, int(pos.sum()) - tp, int(neg.sum()) - fp)


@dataclass(frozen=True)
class Choice:
    """The chosen candidate (index into the caller's list) and how it was chosen."""

    index: int
    floors: np.ndarray  # per group, in the caller's group order
    best_precision: float  # the best smallest precision over the groups any candidate reaches
    n_candidates: int


def group_matrix(groups: dict[str, Counts], names: list[str]
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Per threshold (rows) and group (columns, in ``names`` order): precision and recall,
    NaN where undefined.

    Returns
    -------
    (ndarray (k, g), ndarray (k, g))
    """
    p = np.stack([groups[g].precision for g in names], axis=1)
    r = np.stack([groups[g].recall for g in names], axis=1)
    return p, r


def group_floors(precision: np.ndarray, recall: np.ndarray) -> np.ndarray:
    """Each group's precision floor (module docstring): ``min(TARGET_PRECISION, best -
    PRECISION_SLACK)`` with ``best`` the best precision any candidate reaches there while
    finding at least :data:`USEFUL_RECALL` of the most landable ground any candidate finds
    there.

    Parameters
    ----------
    precision, recall : ndarray (candidates, groups)
        NaN where undefined (no call; no landable ground).
    """
    p = np.nan_to_num(precision, nan=1.0)
    r = np.nan_to_num(recall, nan=0.0)
    has_ground = ~np.isnan(recall).all(axis=0)
    # useful: a share of the most any candidate finds there (a map that sees a third of
    # the ground - a fused grid beyond the lidar's view - is held to its own best)
    useful = (r >= USEFUL_RECALL * r.max(axis=0)[None, :]) | ~has_ground[None, :]
    best = np.where(useful, p, 0.0).max(axis=0)
    # continuous in the best: a group just short of the target is held as firmly as one
    # just above it (a jump there would hand the choice to whichever crossed it)
    return np.minimum(TARGET_PRECISION, best - PRECISION_SLACK)


def choose(precision: np.ndarray, recall: np.ndarray) -> Choice:
    """The objective of the module docstring: among the candidates (rows, in the caller's
    order of preference for ties) whose precision reaches every group's floor
    (:func:`group_floors`; where none does, those that fall least short), the largest
    smallest recall over the groups with landable ground, then the largest mean recall,
    then the first listed."""
    p = np.nan_to_num(precision, nan=1.0)
    has_ground = ~np.isnan(recall).all(axis=0)
    r = np.where(has_ground[None, :], np.nan_to_num(recall, nan=0.0), 1.0)
    floors = group_floors(precision, recall)
    # the floors come from each group's own best, so no candidate may reach them all:
    # then those that fall least short of them (within SHORTFALL_TIE) compete
    shortfall = np.maximum(floors[None, :] - p, 0.0).max(axis=1)
    ok = np.flatnonzero(shortfall <= shortfall.min() + (SHORTFALL_TIE if shortfall.min() > 0
                                                         else 1e-12))
    mean_r = r[:, has_ground].mean(axis=1) if has_ground.any() else np.zeros(len(p))
    min_r = r.min(axis=1)
    order = np.lexsort((ok, -mean_r[ok], -min_r[ok]))
    return Choice(int(ok[order[0]]), floors, float(np.nanmax(p.min(axis=1))), int(p.shape[0]))


def at(counts: Counts, k: int) -> tuple[int, int, int, int]:
    """``(tp, fp, fn, tn)`` of candidate threshold ``k``."""
    return (int(counts.tp[k]), int(counts.fp[k]), int(counts.fn[k]), int(counts.tn[k]))


def rate(num: int, den: int) -> float:
    """``num / den``, NaN for an empty denominator (never a met target)."""
    return num / den if den else math.nan
