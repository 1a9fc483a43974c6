"""Paired comparisons: two values of one swept key on samples that share everything else.

With common random numbers (:data:`landsight.studies.pipeline.PAIRED_KEYS`), two
samples of a study that differ only in, say, the sensor suite saw the very same
frames: the comparison is paired, and its uncertainty is that of the differences, not
of two independent groups.

* **Site safety** (a yes/no per sample): McNemar's exact test on the discordant pairs
  (two-sided binomial test of ``a_only`` against ``a_only + b_only`` at 1/2), and the
  difference of the two safe shares with Newcombe's (1998) hybrid score interval for
  paired proportions (his method 10, built on Wilson intervals). A bootstrap would give
  a zero-width interval whenever no pair is discordant; this one does not.
* **Map rates** (missed-hazard and false-alarm rates of the fused map, per sample): the
  mean paired difference with a percentile bootstrap interval over pairs.

Pairs are formed from the records' ``overrides``: every swept value except the compared
key, plus the replicate. A pair is kept only when both values of the key are present.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from landsight.core.errors import InputError
from landsight.studies.metrics import bootstrap_mean_interval, wilson_interval

#: Level of every paired interval.
LEVEL = 0.95
#: Per-sample numbers compared besides site safety: fused-map rates.
RATES = ("missed_hazard_rate", "false_alarm_rate")


@dataclass(frozen=True)
class Difference:
    """Mean of ``a - b`` over the pairs, with its bootstrap interval (NaN without pairs)."""

    mean: float
    ci_low: float
    ci_high: float
    n: int


@dataclass(frozen=True)
class PairedComparison:
    """``a`` against ``b`` for one swept key (see the module docstring)."""

    key: str
    a: str
    b: str
    n_pairs: int
    both_safe: int
    a_only_safe: int
    b_only_safe: int
    neither_safe: int
    mcnemar_p: float
    safe_difference: Difference
    rate_differences: dict[str, Difference] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"key": self.key, "a": self.a, "b": self.b, "n_pairs": self.n_pairs,
                "both_safe": self.both_safe, "a_only_safe": self.a_only_safe,
                "b_only_safe": self.b_only_safe, "neither_safe": self.neither_safe,
                "mcnemar_p": self.mcnemar_p, "level": LEVEL,
                "safe_difference": vars(self.safe_difference),
                "rate_differences": {k: vars(v) for k, v in self.rate_differences.items()}}


def mcnemar_exact_p(a_only: int, b_only: int) -> float:
    """Two-sided exact McNemar p-value of ``a_only`` and ``b_only`` discordant pairs
    (1 when there are none)."""
    n = int(a_only) + int(b_only)
    if n == 0:
        return 1.0
    return float(stats.binomtest(int(a_only), n, 0.5).pvalue)


def newcombe_paired_interval(both: int, a_only: int, b_only: int, neither: int,
                             z: float = 1.959963984540054) -> Difference:
    """Difference ``p_a - p_b`` of two paired proportions with Newcombe's hybrid score
    interval (Newcombe 1998, Statistics in Medicine 17, 2635-2650, method 10).

    ``p_a = (both + a_only) / n``, ``p_b = (both + b_only) / n``; each gets its Wilson
    interval ``(l, u)``, and with the phi coefficient of the 2 x 2 table (0 where a margin
    is empty) ``L = d - sqrt((p_a - l_a)^2 - 2 phi (p_a - l_a)(u_b - p_b) + (u_b - p_b)^2)``,
    ``U = d + sqrt((u_a - p_a)^2 - 2 phi (u_a - p_a)(p_b - l_b) + (p_b - l_b)^2)``.
    """
    a, b, c, d = (int(v) for v in (both, a_only, b_only, neither))
    n = a + b + c + d
    if n == 0:
        return Difference(math.nan, math.nan, math.nan, 0)
    pa, pb = (a + b) / n, (a + c) / n
    la, ua = wilson_interval(a + b, n, z)
    lb, ub = wilson_interval(a + c, n, z)
    den = math.sqrt((a + b) * (c + d) * (a + c) * (b + d))
    phi = (a * d - b * c) / den if den > 0 else 0.0
    diff = pa - pb
    low = diff - math.sqrt(max((pa - la) ** 2 - 2 * phi * (pa - la) * (ub - pb)
                               + (ub - pb) ** 2, 0.0))
    high = diff + math.sqrt(max((ua - pa) ** 2 - 2 * phi * (ua - pa) * (pb - lb)
                                + (pb - lb) ** 2, 0.0))
    return Difference(diff, max(low, -1.0), min(high, 1.0), n)


def bootstrap_mean(diffs: np.ndarray) -> Difference:
    """Mean of ``diffs`` (1-D, NaN dropped) with the report's percentile bootstrap
    interval (:func:`landsight.studies.metrics.bootstrap_mean_interval`, same resamples,
    level and seed, so a figure and ``landsight compare`` agree to the last digit)."""
    d = np.asarray(diffs, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return Difference(math.nan, math.nan, math.nan, 0)
    lo, hi = bootstrap_mean_interval(d, level=LEVEL)  # NaN for a single pair
    return Difference(float(d.mean()), float(lo), float(hi), int(d.size))


def _value_label(value) -> str:
    return "+".join(value) if isinstance(value, list) else str(value)


def _pair_key(record: dict, key: str) -> str:
    others = {k: v for k, v in record.get("overrides", {}).items() if k != key}
    others["replicate"] = record.get("replicate", others.get("replicate", 0))
    return json.dumps(others, sort_keys=True, default=str)


def _final_metrics(record: dict) -> dict:
    return record.get("metrics", {})


def paired_comparison(records: list[dict], key: str = "suite", a: str | None = None,
                      b: str | None = None) -> PairedComparison:
    """Compare two values of the swept ``key`` over the study's records.

    Parameters
    ----------
    records : list of dict
        The study's ``record.json`` documents (:meth:`landsight.studies.store.StudyStore.records`).
    key : str
        A swept key (``"suite"``, ``"rules.certainty"``...).
    a, b : str, optional
        The two values, as labels (a suite as ``"camera+lidar+radar"``); default the
        first two values found, in sweep order.

    Raises
    ------
    InputError
        ``key`` is not swept, has fewer than two values, or ``a``/``b`` are not among them.
    """
    labels = []
    for r in records:
        if key in r.get("overrides", {}):
            lab = _value_label(r["overrides"][key])
            if lab not in labels:
                labels.append(lab)
    if len(labels) < 2:
        raise InputError("--key", f"{key!r} takes {len(labels)} value(s) in this study; a "
                                  "paired comparison needs a key swept over two or more")
    a = labels[0] if a is None else a
    b = labels[1] if b is None else b
    for name, v in (("--a", a), ("--b", b)):
        if v not in labels:
            raise InputError(name, f"{v!r} is not a value of {key} here ({', '.join(labels)})")
    by_pair: dict[str, dict[str, dict]] = {}
    for r in records:
        if key in r.get("overrides", {}):
            by_pair.setdefault(_pair_key(r, key), {})[_value_label(r["overrides"][key])] = r
    pairs = [(p[a], p[b]) for p in by_pair.values() if a in p and b in p]
    safe = np.array([[bool(_final_metrics(ra).get("site", {}).get("truly_safe")),
                      bool(_final_metrics(rb).get("site", {}).get("truly_safe"))]
                     for ra, rb in pairs], dtype=bool).reshape(-1, 2)
    a_only = int((safe[:, 0] & ~safe[:, 1]).sum())
    b_only = int((~safe[:, 0] & safe[:, 1]).sum())
    rates = {}
    for rate in RATES:
        diffs = [_final_metrics(ra).get("fused", {}).get(rate, math.nan)
                 - _final_metrics(rb).get("fused", {}).get(rate, math.nan)
                 for ra, rb in pairs]
        rates[rate] = bootstrap_mean(np.array(diffs, dtype=float))
    return PairedComparison(
        key=key, a=a, b=b, n_pairs=len(pairs), both_safe=int((safe[:, 0] & safe[:, 1]).sum()),
        a_only_safe=a_only, b_only_safe=b_only,
        neither_safe=int((~safe[:, 0] & ~safe[:, 1]).sum()),
        mcnemar_p=mcnemar_exact_p(a_only, b_only),
        safe_difference=newcombe_paired_interval(int((safe[:, 0] & safe[:, 1]).sum()), a_only,
                                                 b_only, int((~safe[:, 0] & ~safe[:, 1]).sum())),
        rate_differences=rates)
