"""Metrics of hazard maps against ground truth (cell level and site level).

Classes follow the output sets (:mod:`landsight.hazard.classes`): a hazard value belongs to the
set of largest membership, split at the crossovers of the default triangles (UNSAFE
below 42.5, VERY-RISKY below 127.5, RISKY below 212.5, SAFE from 212.5). The binary call
is "safe" for the SAFE class only (a default of this project).

All functions take the prediction and the truth on the same grid; UNKNOWN cells
of the prediction are excluded from rates and reported through ``coverage``.
"""

from __future__ import annotations

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.classes import CLASS_NAMES, SAFE_CLASS, hazard_class


def confusion_matrix(pred_class: np.ndarray, true_class: np.ndarray, mask: np.ndarray | None = None,
                     n_classes: int = 4) -> np.ndarray:
    """Counts ``C[true, pred]`` over cells where ``mask`` is True (int64, n x n)."""
    p = np.asarray(pred_class).ravel()
    t = np.asarray(true_class).ravel()
    if p.shape != t.shape:
        raise InputError("pred_class", f"shape {np.shape(pred_class)} differs from truth "
                                       f"{np.shape(true_class)}")
    if mask is not None:
        m = np.asarray(mask, dtype=bool).ravel()
        p, t = p[m], t[m]
    return np.bincount(t.astype(np.int64) * n_classes + p.astype(np.int64),
                       minlength=n_classes * n_classes).reshape(n_classes, n_classes)


def _rate(num: int, den: int) -> float:
    return float(num) / float(den) if den else float("nan")


def cell_metrics(pred_value: np.ndarray, pred_unknown: np.ndarray, true_safe: np.ndarray,
                 true_value: np.ndarray | None = None, truth_valid: np.ndarray | None = None
                 ) -> dict:
    """Cell-level scores of one hazard map.

    Parameters
    ----------
    pred_value, pred_unknown : ndarray (rows, cols)
        Predicted hazard 0..255 and its UNKNOWN mask.
    true_safe : ndarray of bool (rows, cols)
        Binary truth (lander-safe).
    true_value : ndarray (rows, cols), optional
        Graded truth hazard 0..255, for the 4-class confusion.
    truth_valid : ndarray of bool, optional
        Cells where the truth is defined (default all).

    Returns
    -------
    dict
        ``coverage`` (share not UNKNOWN), ``missed_hazard_rate`` (truly unsafe called
        safe / truly unsafe), ``false_alarm_rate`` (truly safe called not safe / truly
        safe), ``accuracy`` (binary), counts, and ``confusion`` (4 x 4 list) when
        ``true_value`` is given.
    """
    valid = np.ones(np.shape(true_safe), bool) if truth_valid is None else np.asarray(
        truth_valid, bool)
    known = valid & ~np.asarray(pred_unknown, bool)
    pred_safe = hazard_class(pred_value) == SAFE_CLASS
    ts = np.asarray(true_safe, bool)
    unsafe_n = int((known & ~ts).sum())
    safe_n = int((known & ts).sum())
    missed = int((known & ~ts & pred_safe).sum())
    false_alarm = int((known & ts & ~pred_safe).sum())
    out = {
        "coverage": _rate(int(known.sum()), int(valid.sum())),
        "missed_hazard_rate": _rate(missed, unsafe_n),
        "false_alarm_rate": _rate(false_alarm, safe_n),
        "accuracy": _rate(int((known & (pred_safe == ts)).sum()), int(known.sum())),
        "n_known": int(known.sum()), "n_truly_unsafe": unsafe_n, "n_truly_safe": safe_n,
    }
    if true_value is not None:
        cm = confusion_matrix(hazard_class(pred_value), hazard_class(true_value), known)
        out["confusion"] = cm.tolist()
    return out


def decision_metrics(landable: np.ndarray, pred_unknown: np.ndarray, true_safe: np.ndarray,
                     truth_valid: np.ndarray | None = None) -> dict:
    """Scores of a map's landing decision (its ``landable`` mask) against the truth.

    Over the cells the map knows and the truth judges: ``landable_precision`` (landable
    calls that are truly safe), ``landable_recall`` (truly safe cells called landable),
    ``landable_false_alarm_rate`` (truly safe cells not called landable, over the truly
    safe: ``1 - recall``) and ``landable_missed_hazard_rate`` (truly unsafe cells called
    landable, over the truly unsafe), with the counts ``n_landable_calls``. NaN where a
    denominator is empty.
    """
    valid = np.ones(np.shape(true_safe), bool) if truth_valid is None else np.asarray(
        truth_valid, bool)
    known = valid & ~np.asarray(pred_unknown, bool)
    call = np.asarray(landable, bool) & known
    ts = np.asarray(true_safe, bool)
    tp, fp = int((call & ts).sum()), int((call & ~ts).sum())
    fn, tn = int((~call & known & ts).sum()), int((~call & known & ~ts).sum())
    return {"landable_precision": _rate(tp, tp + fp), "landable_recall": _rate(tp, tp + fn),
            "landable_false_alarm_rate": _rate(fn, tp + fn),
            "landable_missed_hazard_rate": _rate(fp, fp + tn), "n_landable_calls": tp + fp}


def call_counts(pred_value: np.ndarray, pred_unknown: np.ndarray, true_safe: np.ndarray,
                truth_valid: np.ndarray | None = None) -> dict:
    """The whole confusion of a map's class calls against the binary truth: per truth
    (``truly_safe``, ``truly_unsafe``) the known cells called each class
    (:data:`landsight.hazard.classes.CLASS_NAMES`), so that a cell called RISKY counts
    somewhere."""
    valid = np.ones(np.shape(true_safe), bool) if truth_valid is None else np.asarray(
        truth_valid, bool)
    known = valid & ~np.asarray(pred_unknown, bool)
    cls = hazard_class(pred_value)
    ts = np.asarray(true_safe, bool)
    return {truth: {name: int((known & sel & (cls == k)).sum())
                    for k, name in enumerate(CLASS_NAMES)}
            for truth, sel in (("truly_safe", ts), ("truly_unsafe", ~ts))}


def shadow_misclassification(pred_value: np.ndarray, pred_unknown: np.ndarray,
                             true_safe: np.ndarray, shadow: np.ndarray) -> dict:
    """Among truly safe cells, the share called not safe in shadow and when lit.

    Parameters
    ----------
    shadow : ndarray of bool (rows, cols)
        True where the cell is in shadow (ground truth from the renderer).
    """
    known = ~np.asarray(pred_unknown, bool)
    ts = np.asarray(true_safe, bool)
    sh = np.asarray(shadow, bool)
    not_safe = hazard_class(pred_value) != SAFE_CLASS
    in_sh = known & ts & sh
    lit = known & ts & ~sh
    return {"shadowed_safe_called_unsafe": _rate(int((in_sh & not_safe).sum()), int(in_sh.sum())),
            "lit_safe_called_unsafe": _rate(int((lit & not_safe).sum()), int(lit.sum())),
            "n_shadowed_safe": int(in_sh.sum()), "n_lit_safe": int(lit.sum())}


def footprint_truly_safe(true_safe: np.ndarray, grid, x_m: float, y_m: float,
                         footprint_m: float, truth_valid: np.ndarray | None = None) -> bool:
    """Whether every truth cell whose centre lies in the footprint disc is safe.

    Cells outside the grid or where the truth is undefined count as not safe.
    """
    xs, ys = grid.meshgrid()
    inside = (xs - x_m) ** 2 + (ys - y_m) ** 2 <= (0.5 * footprint_m) ** 2
    if not inside.any():
        r, c = grid.rc_of(x_m, y_m)
        if not (0 <= r < grid.rows and 0 <= c < grid.cols):
            return False
        inside = np.zeros(grid.shape, bool)
        inside[r, c] = True
    # a footprint reaching past the map edge is not known to be safe
    x0, y0, x1, y1 = grid.bounds
    r = 0.5 * footprint_m
    if x_m - r < x0 or x_m + r > x1 or y_m - r < y0 or y_m + r > y1:
        return False
    ok = np.asarray(true_safe, bool)
    if truth_valid is not None:
        ok = ok & np.asarray(truth_valid, bool)
    return bool(ok[inside].all())


def site_truly_safe(truth, x_m: float, y_m: float) -> bool:
    """Whether a lander centred at ``(x_m, y_m)`` is truly safe.

    Contact truth already judges the whole lander at every centre, so the site is safe
    where the truth cell holding the centre is known and safe; plane-fit truth judges
    windows, so every truth cell under the footprint disc must be
    (:func:`footprint_truly_safe`). Off the truth grid is not safe.

    Parameters
    ----------
    truth : hazard.truth.TruthMaps
    x_m, y_m : float
        Site centre (m, world frame).
    """
    if truth.model == "plane-fit":
        return footprint_truly_safe(truth.safe, truth.grid, x_m, y_m, truth.lander.footprint_m,
                                    ~truth.unknown)
    r, c = truth.grid.rc_of(x_m, y_m)
    if not (0 <= r < truth.grid.rows and 0 <= c < truth.grid.cols):
        return False
    return bool(truth.safe[int(r), int(c)])


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (default 95 %)."""
    if n <= 0:
        return (float("nan"), float("nan"))
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (float(centre - half), float(centre + half))


#: Fewest independent values (clusters, samples) an interval is claimed at its level from;
#: with fewer, a percentile bootstrap is about their range (two replicates: [min, max],
#: 51 % coverage for a nominal 95 %), so the range is given and called so.
MIN_FOR_INTERVAL = 10


def interval_kind(n: int, level: float = 0.95) -> str:
    """What an interval over ``n`` values is: ``"95 % bootstrap"`` or ``"range"``."""
    return f"{level:.0%} bootstrap".replace("%", " %") if n >= MIN_FOR_INTERVAL else "range"


def bootstrap_mean_interval(values, n_resamples: int = 2000, level: float = 0.95,
                            seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values``; with fewer than
    :data:`MIN_FOR_INTERVAL` values their range ``(min, max)`` instead (no interval is
    claimed at ``level``; :func:`interval_kind` says which).

    The ``n_resamples`` means of resamples drawn with replacement (a fixed ``seed``, so
    a report is the same every time it is built) give the interval as their
    ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles.

    Parameters
    ----------
    values : array_like (n,)
        Per-sample numbers (e.g. a map's missed-hazard rate per replicate); NaN values
        are dropped.
    n_resamples : int
        Bootstrap resamples, >= 1.
    level : float
        Confidence level in (0, 1).
    seed : int
        Seed of the resampling.

    Returns
    -------
    (float, float)
        The interval; NaN for fewer than two values (nothing to resample from).
    """
    if n_resamples < 1 or not 0 < level < 1:
        raise InputError("n_resamples", f"need n_resamples >= 1 and 0 < level < 1, got "
                                        f"{n_resamples}, {level}")
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size < 2:
        return (float("nan"), float("nan"))
    if v.size < MIN_FOR_INTERVAL:
        return (float(v.min()), float(v.max()))
    rng = np.random.default_rng(seed)
    # in blocks of about 1e6 draws: memory stays flat for thousands of samples
    block = max(1, 1_000_000 // v.size)
    means = np.concatenate([v[rng.integers(0, v.size, (min(block, n_resamples - i), v.size))]
                            .mean(axis=1) for i in range(0, n_resamples, block)])
    lo, hi = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    # all values equal: the quantiles equal the mean up to rounding
    return (float(min(lo, v.mean())), float(max(hi, v.mean())))
