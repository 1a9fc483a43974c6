"""Paired comparisons: two values of one swept key on samples that share everything else.

With common random numbers (:data:`landsight.studies.experiment.pipeline.PAIRED_KEYS`), two samples
of a study that differ only in, say, the sensor suite saw the very same frames: the
comparison is paired, and its uncertainty is that of the differences. A key whose
samples draw their own random numbers (a sun elevation, a terrain seed) has no pairs and
is refused.

The unit of analysis is explicit. Pairs whose samples share a world and sensor draws
(the same sample seed: they differ only in paired keys, e.g. only in the landing target)
are one **cluster**; clusters are the independent units, and every interval resamples
them, never the pairs:

* **Safe landing, one target per sample and one pair per cluster** (yes/no per sample):
  McNemar's exact test on the discordant pairs, and the difference of the two safe
  shares with Newcombe's (1998) hybrid score interval for paired proportions with the
  continuity correction of phi (his method 10 as published and as its reference
  implementations apply it; Altman et al. 2000, *Statistics with Confidence*, p. 52).
* **Every other endpoint** (safe-landing rate over many targets, the fused map's
  landable precision and recall, divert, the class rates): the mean paired difference
  with a cluster bootstrap (:func:`cluster_bootstrap`).

With fewer than :data:`landsight.studies.experiment.metrics.MIN_FOR_INTERVAL` clusters no interval
is
claimed at 95 %: the range of the cluster means is given and called so. Warnings say
when pairs share clusters, when every pair comes from one terrain, and when a lander
without sensors already lands safely from nearly every target (a saturated endpoint).
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import stats

from landsight.core.errors import InputError
from landsight.studies.experiment.metrics import MIN_FOR_INTERVAL, wilson_interval

#: Level of every paired interval, and the bootstrap resamples.
LEVEL = 0.95
N_RESAMPLES = 2000
#: The endpoints compared: name -> (metrics section, key) of a record.
ENDPOINTS = {"safe_landing": ("site", "safe_landing_rate"),
             "landable_precision": ("fused", "landable_precision"),
             "landable_recall": ("fused", "landable_recall"),
             "divert_m": ("site", "mean_divert_m"),
             "missed_hazard_rate": ("fused", "missed_hazard_rate"),
             "false_alarm_rate": ("fused", "false_alarm_rate")}
#: A sensorless lander landing safely from at least this share of the targets saturates
#: the safe-landing endpoint (warned).
SATURATED = 0.95


@dataclass(frozen=True)
class Difference:
    """Mean of ``a - b`` with its interval (NaN without pairs).

    ``method``: ``"newcombe"``, ``"cluster bootstrap"`` or ``"range"`` (fewer than
    :data:`landsight.studies.experiment.metrics.MIN_FOR_INTERVAL` clusters); ``level`` is None for a
    range."""

    mean: float
    ci_low: float
    ci_high: float
    n: int  # pairs
    n_clusters: int = 0
    method: str = "none"
    level: float | None = None

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in asdict(self).items()}


@dataclass(frozen=True)
class PairedComparison:
    """``a`` against ``b`` for one swept key (see the module docstring)."""

    key: str
    a: str
    b: str
    n_pairs: int
    n_clusters: int
    n_worlds: int
    both_safe: int
    a_only_safe: int
    b_only_safe: int
    neither_safe: int
    mcnemar_p: float
    safe_difference: Difference
    differences: dict[str, Difference] = field(default_factory=dict)
    sensorless_safe_rate: float = math.nan
    warnings: tuple[str, ...] = ()
    stratum: dict | None = None
    means: dict[str, tuple[float, float]] = field(default_factory=dict)  # endpoint: (a, b)

    def to_dict(self) -> dict:
        def clean(v):
            return None if isinstance(v, float) and math.isnan(v) else v

        return {"key": self.key, "a": self.a, "b": self.b, "stratum": self.stratum,
                "n_pairs": self.n_pairs, "n_clusters": self.n_clusters,
                "n_worlds": self.n_worlds, "both_safe": self.both_safe,
                "a_only_safe": self.a_only_safe, "b_only_safe": self.b_only_safe,
                "neither_safe": self.neither_safe, "mcnemar_p": clean(self.mcnemar_p),
                "level": LEVEL, "safe_difference": self.safe_difference.to_dict(),
                "differences": {k: v.to_dict() for k, v in self.differences.items()},
                "sensorless_safe_rate": clean(self.sensorless_safe_rate),
                "means": {k: [clean(a), clean(b)] for k, (a, b) in self.means.items()},
                "warnings": list(self.warnings)}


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
    interval (Newcombe 1998, Statistics in Medicine 17, 2635-2650, method 10), phi with
    its continuity correction.

    ``p_a = (both + a_only) / n``, ``p_b = (both + b_only) / n``; each gets its Wilson
    interval ``(l, u)``; with ``A`` the product of the four margins and ``B = both *
    neither - a_only * b_only``, ``phi = (B - n/2) / sqrt(A)`` where ``B > n/2``, ``B /
    sqrt(A)`` where ``B < 0``, else 0; ``L = d - sqrt((p_a - l_a)^2 - 2 phi (p_a - l_a)(u_b
    - p_b) + (u_b - p_b)^2)``, ``U = d + sqrt((p_b - l_b)^2 - 2 phi (p_b - l_b)(u_a - p_a)
    + (u_a - p_a)^2)``. The worked example (8, 5, 4, 9) gives [-0.187, 0.258].
    """
    a, b, c, d = (int(v) for v in (both, a_only, b_only, neither))
    n = a + b + c + d
    if n == 0:
        return Difference(math.nan, math.nan, math.nan, 0, 0, "newcombe", LEVEL)
    pa, pb = (a + b) / n, (a + c) / n
    la, ua = wilson_interval(a + b, n, z)
    lb, ub = wilson_interval(a + c, n, z)
    margins = (a + b) * (c + d) * (a + c) * (b + d)
    cross = a * d - b * c
    corrected = cross - n / 2 if cross > n / 2 else (cross if cross < 0 else 0.0)
    phi = corrected / math.sqrt(margins) if margins > 0 else 0.0
    diff = pa - pb
    low = diff - math.sqrt(max((pa - la) ** 2 - 2 * phi * (pa - la) * (ub - pb)
                               + (ub - pb) ** 2, 0.0))
    high = diff + math.sqrt(max((pb - lb) ** 2 - 2 * phi * (pb - lb) * (ua - pa)
                                + (ua - pa) ** 2, 0.0))
    return Difference(diff, max(low, -1.0), min(high, 1.0), n, n, "newcombe", LEVEL)


def cluster_bootstrap(diffs: np.ndarray, clusters: np.ndarray, seed: int = 0) -> Difference:
    """Mean of the paired differences ``diffs`` (NaN dropped) with a cluster bootstrap:
    clusters drawn with replacement, the statistic the sum of their differences over the
    number of their pairs; the ``(1 - LEVEL) / 2`` and ``(1 + LEVEL) / 2`` quantiles of
    :data:`N_RESAMPLES` resamples (fixed ``seed``). Fewer than
    :data:`landsight.studies.experiment.metrics.MIN_FOR_INTERVAL` clusters: the range of the cluster
    means, ``method = "range"``, no level."""
    d = np.asarray(diffs, dtype=float)
    cl = np.asarray(clusters)
    ok = np.isfinite(d)
    d, cl = d[ok], cl[ok]
    if d.size == 0:
        return Difference(math.nan, math.nan, math.nan, 0, 0, "none", None)
    keys, inv = np.unique(cl, return_inverse=True)
    sums = np.bincount(inv, weights=d)
    counts = np.bincount(inv).astype(float)
    k = len(keys)
    mean = float(sums.sum() / counts.sum())
    if k < MIN_FOR_INTERVAL:
        means = sums / counts
        return Difference(mean, float(means.min()), float(means.max()), int(d.size), k,
                          "range", None)
    rng = np.random.default_rng(seed)
    draw = rng.integers(0, k, size=(N_RESAMPLES, k))
    boot = sums[draw].sum(axis=1) / counts[draw].sum(axis=1)
    lo, hi = np.quantile(boot, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    return Difference(mean, float(min(lo, mean)), float(max(hi, mean)), int(d.size), k,
                      "cluster bootstrap", LEVEL)


def _value_label(value) -> str:
    return "+".join(value) if isinstance(value, list) else str(value)


def _pair_key(record: dict, key: str) -> str:
    others = {k: v for k, v in record.get("overrides", {}).items() if k != key}
    others["replicate"] = record.get("replicate", others.get("replicate", 0))
    return json.dumps(others, sort_keys=True, default=str)


def _endpoint(record: dict, name: str) -> float:
    section, key = ENDPOINTS[name]
    m = record.get("metrics", {}).get(section, {})
    v = m.get(key)
    if v is None and name == "safe_landing":  # records of earlier versions: one target
        v = float(bool(m.get("truly_safe")))
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _world(record: dict) -> str:
    return json.dumps(record.get("config", {}).get("terrain", {}), sort_keys=True)


def values_of(records: list[dict], key: str) -> list[str]:
    """The labels of ``key``'s values in the records, in sweep order."""
    labels = []
    for r in records:
        if key in r.get("overrides", {}):
            lab = _value_label(r["overrides"][key])
            if lab not in labels:
                labels.append(lab)
    return labels


def paired_comparison(records: list[dict], key: str = "suite", a: str | None = None,
                      b: str | None = None, stratum: dict | None = None) -> PairedComparison:
    """Compare two values of the swept ``key`` over the study's records.

    Parameters
    ----------
    records : list of dict
        The study's ``record.json`` documents.
    key : str
        A swept paired key (``"suite"``, ``"rules.certainty"``...).
    a, b : str, optional
        The two values, as labels (a suite as ``"camera+lidar+radar"``); default the
        first two values found, in sweep order.
    stratum : dict, optional
        Recorded with the result (:func:`stratified`).

    Raises
    ------
    InputError
        ``key`` is not swept or has one value, ``a``/``b`` are not among its values or are
        the same, or its samples do not share random numbers (no pairs).
    """
    labels = values_of(records, key)
    if len(labels) < 2:
        raise InputError("--key", f"{key!r} takes {len(labels)} value(s) in this study; a "
                                  "paired comparison needs a key swept over two or more")
    a = labels[0] if a is None else a
    b = labels[1] if b is None else b
    for name, v in (("--a", a), ("--b", b)):
        if v not in labels:
            raise InputError(name, f"{v!r} is not a value of {key} here ({', '.join(labels)})")
    if a == b:
        raise InputError("--b", f"compares {a!r} with itself: give two different values")
    by_pair: dict[str, dict[str, dict]] = {}
    for r in records:
        if key in r.get("overrides", {}):
            by_pair.setdefault(_pair_key(r, key), {})[_value_label(r["overrides"][key])] = r
    pairs = [(p[a], p[b]) for p in by_pair.values() if a in p and b in p]
    if pairs and any(ra.get("seed") != rb.get("seed") for ra, rb in pairs):
        raise InputError("--key", f"{key!r} is not a paired key: its samples draw their own "
                                  "random numbers (only suite, rules.*, site.*, fusion.*, "
                                  "truth, lander.*, output.* share them), so there are no "
                                  "pairs to compare")
    clusters = np.array([ra.get("seed", i) for i, (ra, _) in enumerate(pairs)])
    n_clusters = len(set(clusters.tolist()))
    n_worlds = len({_world(ra) for ra, _ in pairs})
    one_target = all(_targets(r) == 1 for pr in pairs for r in pr)
    safe = np.array([[_endpoint(ra, "safe_landing"), _endpoint(rb, "safe_landing")]
                     for ra, rb in pairs], dtype=float).reshape(-1, 2)
    sa, sb = safe[:, 0] >= 0.5, safe[:, 1] >= 0.5
    counts = (int((sa & sb).sum()), int((sa & ~sb).sum()), int((~sa & sb).sum()),
              int((~sa & ~sb).sum()))
    diffs = {name: cluster_bootstrap(np.array([_endpoint(ra, name) - _endpoint(rb, name)
                                               for ra, rb in pairs]), clusters)
             for name in ENDPOINTS}
    if one_target and n_clusters == len(pairs) and len(pairs):
        safe_diff = newcombe_paired_interval(*counts)
        mcnemar = mcnemar_exact_p(counts[1], counts[2])
    else:  # rates over many targets, or pairs sharing clusters: the cluster bootstrap
        safe_diff, mcnemar = diffs["safe_landing"], math.nan
    diffs["safe_landing"] = safe_diff
    sensorless = np.array([_sensorless(ra) for ra, _ in pairs], dtype=float)
    sensorless_rate = float(np.nanmean(sensorless)) if np.isfinite(sensorless).any() \
        else math.nan
    warnings = _warnings(len(pairs), n_clusters, n_worlds, sensorless_rate)
    means = {name: (_nanmean([_endpoint(ra, name) for ra, _ in pairs]),
                    _nanmean([_endpoint(rb, name) for _, rb in pairs])) for name in ENDPOINTS}
    return PairedComparison(key, a, b, len(pairs), n_clusters, n_worlds, *counts,
                            mcnemar_p=mcnemar, safe_difference=safe_diff, differences=diffs,
                            sensorless_safe_rate=sensorless_rate, warnings=tuple(warnings),
                            stratum=stratum, means=means)


def _nanmean(values: list[float]) -> float:
    v = np.asarray(values, dtype=float)
    return float(v[np.isfinite(v)].mean()) if np.isfinite(v).any() else math.nan


def _targets(record: dict) -> int:
    return int(record.get("metrics", {}).get("site", {}).get("n_targets", 1) or 1)


def _sensorless(record: dict) -> float:
    v = record.get("metrics", {}).get("site", {}).get("sensorless_safe_rate")
    return math.nan if v is None else float(v)


def _warnings(n_pairs: int, n_clusters: int, n_worlds: int, sensorless: float) -> list[str]:
    out = []
    if n_pairs == 0:
        return ["no pairs: no sample has both values with everything else equal"]
    if n_clusters < n_pairs:
        out.append(f"{n_pairs} pairs come from {n_clusters} clusters (samples that share a "
                   "world and sensor draws, e.g. differing only in the target): they are "
                   "not independent, and the intervals resample the clusters")
    if n_clusters < MIN_FOR_INTERVAL:
        out.append(f"{n_clusters} clusters: fewer than {MIN_FOR_INTERVAL}, so no 95 % "
                   "interval is claimed; the range of the cluster means is shown")
    if n_worlds == 1:
        out.append("every pair comes from one terrain: the comparison says nothing about "
                   "other terrains (sweep terrain.seed or the DEM)")
    if math.isfinite(sensorless) and sensorless >= SATURATED:
        out.append(f"a lander without sensors lands safely from {sensorless:.0%} of the "
                   "targets: the safe-landing endpoint is saturated (targets on hazards: "
                   "[site] targets = \"hazardous\")".replace("%", " %"))
    return out


def stratified(records: list[dict], key: str, by: str, a: str | None = None,
               b: str | None = None) -> list[PairedComparison]:
    """:func:`paired_comparison` within each value of the swept key ``by`` (e.g. the sun
    elevation), in sweep order.

    Raises
    ------
    InputError
        ``by`` is not swept, or is ``key`` itself.
    """
    if by == key:
        raise InputError("--by", f"stratifies by {by!r}, the compared key itself")
    groups: dict[str, list[dict]] = defaultdict(list)
    order = values_of(records, by)
    if not order:
        raise InputError("--by", f"{by!r} is not swept in this study")
    for r in records:
        if by in r.get("overrides", {}):
            groups[_value_label(r["overrides"][by])].append(r)
    return [paired_comparison(groups[v], key, a, b, stratum={by: v}) for v in order]
