"""Paired comparisons: McNemar's exact test, Newcombe's interval as published, the cluster
bootstrap, and the unit of analysis (clusters, one terrain, saturated endpoints)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.studies.report.paired import (
    cluster_bootstrap,
    mcnemar_exact_p,
    newcombe_paired_interval,
    paired_comparison,
    stratified,
)


@pytest.mark.parametrize("b, c", [(0, 5), (1, 9), (3, 3), (0, 0), (7, 2)])
def test_mcnemar_is_the_two_sided_binomial_tail(b, c):
    n = b + c
    if n == 0:
        assert mcnemar_exact_p(b, c) == 1.0
        return
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    assert mcnemar_exact_p(b, c) == pytest.approx(min(1.0, 2 * tail), rel=1e-12)


def test_newcombe_interval_is_the_published_one():
    """Newcombe (1998) / Altman et al. (2000) worked example: (8, 5, 4, 9) gives
    -0.187 to 0.258 with the continuity-corrected phi (-0.175 to 0.246 without)."""
    d = newcombe_paired_interval(8, 5, 4, 9)
    assert d.mean == pytest.approx(1 / 26)
    assert (round(d.ci_low, 3), round(d.ci_high, 3)) == (-0.187, 0.258)
    assert d.method == "newcombe" and d.level == 0.95


def test_newcombe_symmetry_and_limits():
    from landsight.studies.experiment.metrics import wilson_interval

    # no discordant pair: an interval of the Wilson half-width on either side, not zero
    d = newcombe_paired_interval(100, 0, 0, 0)
    low, _ = wilson_interval(100, 100)
    assert d.mean == 0.0 and d.ci_low == pytest.approx(-(1 - low)) and \
        d.ci_high == pytest.approx(1 - low)
    e, f = newcombe_paired_interval(30, 12, 3, 55), newcombe_paired_interval(30, 3, 12, 55)
    assert e.mean == pytest.approx(9 / 100) and f.mean == pytest.approx(-e.mean)
    assert (e.ci_low, e.ci_high) == pytest.approx((-f.ci_high, -f.ci_low))
    assert e.ci_low < e.mean < e.ci_high and 0 < e.ci_low
    # independent margins (A D = B C: phi = 0): Newcombe's unpaired hybrid interval
    g = newcombe_paired_interval(25, 25, 25, 25)
    la, ua = wilson_interval(50, 100)
    assert g.ci_high == pytest.approx(np.hypot(ua - 0.5, 0.5 - la))


def test_cluster_bootstrap_resamples_clusters_not_pairs():
    rng = np.random.default_rng(3)
    # 40 clusters of 25 pairs each: a shared cluster effect (sd 0.5) and pair noise (0.1)
    effect = rng.normal(0.0, 0.5, 40)
    d = np.repeat(effect, 25) + rng.normal(0.0, 0.1, 1000)
    cl = np.repeat(np.arange(40), 25)
    c = cluster_bootstrap(d, cl)
    assert c.method == "cluster bootstrap" and c.n == 1000 and c.n_clusters == 40
    # the width is the cluster means' (sd 0.5 / sqrt 40), not the pairs' (0.5 / sqrt 1000)
    half = 1.96 * np.std(d.reshape(40, 25).mean(axis=1), ddof=1) / np.sqrt(40)
    assert c.ci_high - c.ci_low == pytest.approx(2 * half, rel=0.2)
    # fewer than 10 clusters: the range of their means, and no level
    few = cluster_bootstrap(d[:75], cl[:75])
    means = d[:75].reshape(3, 25).mean(axis=1)
    assert few.method == "range" and few.level is None
    assert (few.ci_low, few.ci_high) == pytest.approx((means.min(), means.max()))


def _record(suite, target, replicate, safe, missed, seed=None, terrain_seed=0, targets=1):
    seed = replicate if seed is None else seed
    return {"overrides": {"suite": suite, "site.target_x_m": target, "replicate": replicate},
            "replicate": replicate, "seed": seed,
            "config": {"terrain": {"kind": "default", "seed": terrain_seed}},
            "metrics": {"site": {"truly_safe": safe, "safe_landing_rate": float(safe),
                                 "n_targets": targets, "sensorless_safe_rate": 0.5},
                        "fused": {"missed_hazard_rate": missed, "false_alarm_rate": 0.1,
                                  "landable_precision": 0.9, "landable_recall": 0.5}}}


def test_pairs_that_share_a_fused_map_are_one_cluster_and_say_so():
    """Samples that differ only in the target share one fused map (one seed): three
    targets over two replicates are 6 pairs but 2 clusters."""
    a, b = ["camera", "lidar"], ["lidar"]
    records = []
    for rep in (0, 1):
        for t, (sa, sb) in zip((0.0, 5.0, 9.0), ((True, False), (True, True), (False, True)),
                               strict=True):
            records += [_record(a, t, rep, sa, 0.1), _record(b, t, rep, sb, 0.3)]
    c = paired_comparison(records)
    assert (c.n_pairs, c.n_clusters, c.n_worlds) == (6, 2, 1)
    assert c.safe_difference.method == "range" and math.isnan(c.mcnemar_p)
    text = " ".join(c.warnings)
    assert "6 pairs come from 2 clusters" in text and "one terrain" in text
    assert "no 95 % interval is claimed" in text
    assert c.differences["missed_hazard_rate"].mean == pytest.approx(-0.2)


def test_independent_binary_pairs_use_newcombe_and_mcnemar():
    a, b = ["camera", "lidar"], ["lidar"]
    outcomes = [(True, True)] * 8 + [(True, False)] * 5 + [(False, True)] * 4 + \
        [(False, False)] * 9
    records = []
    for i, (sa, sb) in enumerate(outcomes):
        records += [_record(a, 0.0, i, sa, 0.1, terrain_seed=i),
                    _record(b, 0.0, i, sb, 0.1, terrain_seed=i)]
    c = paired_comparison(records)
    assert (c.both_safe, c.a_only_safe, c.b_only_safe, c.neither_safe) == (8, 5, 4, 9)
    assert c.safe_difference.method == "newcombe"
    assert (round(c.safe_difference.ci_low, 3), round(c.safe_difference.ci_high, 3)) == \
        (-0.187, 0.258)
    assert c.mcnemar_p == pytest.approx(mcnemar_exact_p(5, 4)) and not c.warnings


def test_refusals():
    a, b = ["camera", "lidar"], ["lidar"]
    records = [_record(a, 0.0, 0, True, 0.1), _record(b, 0.0, 0, False, 0.3)]
    with pytest.raises(InputError, match="--key"):
        paired_comparison(records, key="sun.elevation_deg")
    with pytest.raises(InputError, match="--a"):
        paired_comparison(records, a="radar")
    with pytest.raises(InputError, match="itself"):
        paired_comparison(records, a="lidar", b="lidar")
    # a key whose samples draw their own random numbers has no pairs
    unpaired = [_record(a, 0.0, 0, True, 0.1, seed=1), _record(b, 0.0, 0, False, 0.3, seed=2)]
    with pytest.raises(InputError, match="not a paired key"):
        paired_comparison(unpaired)


def test_stratified_by_a_swept_key():
    a, b = ["camera", "lidar"], ["lidar"]
    records = []
    for sun in (10.0, 60.0):
        for rep in range(3):
            for s, safe in ((a, sun > 30), (b, True)):
                r = _record(s, 0.0, rep, safe, 0.1, seed=int(sun) * 10 + rep)
                r["overrides"]["sun.elevation_deg"] = sun
                records.append(r)
    low, high = stratified(records, "suite", "sun.elevation_deg")
    assert low.stratum == {"sun.elevation_deg": "10.0"} and low.n_pairs == 3
    assert low.safe_difference.mean == -1.0 and high.safe_difference.mean == 0.0
    with pytest.raises(InputError, match="--by"):
        stratified(records, "suite", "suite")
    with pytest.raises(InputError, match="--by"):
        stratified(records, "suite", "lander.preset")
