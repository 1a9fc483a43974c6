"""Paired comparisons: McNemar's exact test and bootstrap intervals against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.studies.paired import bootstrap_mean, mcnemar_exact_p, paired_comparison


@pytest.mark.parametrize("b, c", [(0, 5), (1, 9), (3, 3), (0, 0), (7, 2)])
def test_mcnemar_is_the_two_sided_binomial_tail(b, c):
    n = b + c
    if n == 0:
        assert mcnemar_exact_p(b, c) == 1.0
        return
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    assert mcnemar_exact_p(b, c) == pytest.approx(min(1.0, 2 * tail), rel=1e-12)


def test_bootstrap_interval_of_a_constant_is_the_constant_and_covers_the_mean():
    d = bootstrap_mean(np.full(20, 0.25))
    assert (d.mean, d.ci_low, d.ci_high, d.n) == (0.25, 0.25, 0.25, 20)
    x = np.random.default_rng(1).normal(0.1, 1.0, 400)
    d = bootstrap_mean(x)
    half = 1.96 * x.std(ddof=1) / np.sqrt(x.size)  # the normal interval, for scale
    assert d.ci_low < x.mean() < d.ci_high
    assert d.ci_high - d.ci_low == pytest.approx(2 * half, rel=0.1)
    assert math.isnan(bootstrap_mean(np.array([np.nan])).mean)


def _record(suite, target, replicate, safe, missed):
    return {"overrides": {"suite": suite, "site.target_x_m": target, "replicate": replicate},
            "replicate": replicate,
            "metrics": {"site": {"truly_safe": safe},
                        "fused": {"missed_hazard_rate": missed, "false_alarm_rate": 0.1}}}


def test_pairs_share_every_other_value_and_the_replicate():
    a, b = ["camera", "lidar"], ["lidar"]
    records = [_record(a, 0.0, 0, True, 0.1), _record(b, 0.0, 0, False, 0.3),
               _record(a, 0.0, 1, True, 0.2), _record(b, 0.0, 1, True, 0.2),
               _record(a, 5.0, 0, False, 0.0), _record(b, 5.0, 0, True, 0.4),
               _record(a, 9.0, 0, True, 0.0)]  # no partner: left out
    c = paired_comparison(records)
    assert (c.a, c.b, c.n_pairs) == ("camera+lidar", "lidar", 3)
    assert (c.both_safe, c.a_only_safe, c.b_only_safe, c.neither_safe) == (1, 1, 1, 0)
    assert c.mcnemar_p == 1.0 and c.safe_difference.mean == 0.0
    assert c.rate_differences["missed_hazard_rate"].mean == pytest.approx((-0.2 + 0 - 0.4) / 3)
    assert c.rate_differences["false_alarm_rate"].mean == 0.0
    with pytest.raises(InputError, match="--key"):
        paired_comparison(records, key="sun.elevation_deg")
    with pytest.raises(InputError, match="--a"):
        paired_comparison(records, a="radar")


def test_newcombe_interval_for_paired_proportions():
    from landsight.studies.metrics import wilson_interval
    from landsight.studies.paired import newcombe_paired_interval

    # no discordant pair: the difference is 0 and the interval is the Wilson half-width
    # of the shared proportion on either side, not a zero-width interval
    d = newcombe_paired_interval(100, 0, 0, 0)
    low, _ = wilson_interval(100, 100)
    assert d.mean == 0.0 and d.ci_low == pytest.approx(-(1 - low)) and \
        d.ci_high == pytest.approx(1 - low)
    # swapping the two values mirrors the interval
    e, f = newcombe_paired_interval(30, 12, 3, 55), newcombe_paired_interval(30, 3, 12, 55)
    assert e.mean == pytest.approx(9 / 100) and f.mean == pytest.approx(-e.mean)
    assert (e.ci_low, e.ci_high) == pytest.approx((-f.ci_high, -f.ci_low))
    assert e.ci_low < e.mean < e.ci_high and 0 < e.ci_low  # 12 vs 3: clearly positive
    # with independent margins (phi = 0) it is Newcombe's unpaired hybrid interval
    g = newcombe_paired_interval(25, 25, 25, 25)
    la, ua = wilson_interval(50, 100)
    assert g.ci_high == pytest.approx(np.hypot(ua - 0.5, 0.5 - la))
