"""No ties: the class edges and the landing thresholds keep off every value that whole
classes of cells take (plateau T values fused with plateau certainties, eq. 5).

The plateau values are enumerated here by a brute-force eq. 5 written out from the
paper's formula (peaks and areas of the default triangles), independent of
``landsight.fusion.fuse``, and compared with :mod:`landsight.fusion.plateaus`."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from landsight.fusion.decision import fused_decision
from landsight.fusion.plateaus import MAX_SENSORS, beta_plateaus, fused_plateaus, t_plateaus
from landsight.hazard.classes import CLASS_EDGES, crossovers
from landsight.hazard.landing import decision_from_document
from landsight.hazard.rulebases import rule_base_file
from landsight.hazard.scale import HAZARD_SETS
from landsight.studies.calibration.decision import ATOM_CLEARANCE

#: (peak, half-base area) of UNSAFE, VERY-RISKY, RISKY, SAFE on 0..255 (paper Fig. 2).
SETS = ((0.0, 42.5), (85.0, 85.0), (170.0, 85.0), (255.0, 42.5))
TRIANGLES = ((0, 0, 85), (0, 85, 170), (85, 170, 255), (170, 255, 255))
#: How far every plateau value keeps from an edge (the issue asks 1e-3) and from a
#: calibrated threshold (the calibrations' own clearance, 0.05).
EDGE_CLEARANCE = 0.2
THRESHOLD_CLEARANCE = ATOM_CLEARANCE


def _degree(tri, x):
    a, b, c = tri
    if x < a or x > c:
        return 0.0
    if x <= b:
        return 1.0 if b == a else (x - a) / (b - a)
    return 1.0 if c == b else (c - x) / (c - b)


def _eq5(states, form):
    """Eq. 5 by hand: ``states`` are (T, beta) per sensor."""
    num = den = 0.0
    for t, beta in states:
        degs = [_degree(tri, t) for tri in TRIANGLES]
        if form == "literal":  # the set of largest degree, ties to the less safe
            k = max(range(4), key=lambda i: (degs[i], -i))
            weights = [beta if i == k else 0.0 for i in range(4)]
        else:
            weights = [beta * d for d in degs]
        num += sum(w * p * a for w, (p, a) in zip(weights, SETS, strict=True))
        den += sum(w * a for w, (_, a) in zip(weights, SETS, strict=True))
    return num / den


def _brute_plateaus(form, n):
    t_values = [(a + b + c) / 3.0 for a, b, c in TRIANGLES]
    states = list(itertools.product(t_values, (0.1, 0.5, 1.0)))
    return np.unique(np.round([_eq5(c, form) for c in itertools.product(states, repeat=n)], 4))


def test_plateau_inputs_are_the_set_centroids_and_rule_peaks():
    assert t_plateaus() == pytest.approx((85 / 3, 85.0, 170.0, 680 / 3))
    assert beta_plateaus() == (0.1, 0.5, 1.0)
    assert crossovers(HAZARD_SETS) == (42.5, 127.5, 212.5)


@pytest.mark.parametrize("form", ["literal", "general"])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_enumeration_matches_a_hand_written_eq5(form, n):
    got = fused_plateaus(form, n).astype(np.float64)  # float32: rounding splits some
    want = _brute_plateaus(form, n)
    assert np.abs(got[:, None] - want[None, :]).min(axis=1).max() < 2e-3
    assert np.abs(want[:, None] - got[None, :]).min(axis=1).max() < 2e-3


def test_values_at_the_crossovers_are_reachable():
    """Why the edges moved: plateau combinations land exactly on the crossovers."""
    assert _eq5([(680 / 3, 0.5), (85 / 3, 0.1)], "literal") == pytest.approx(212.5)
    assert _eq5([(680 / 3, 1.0), (85 / 3, 1.0)], "literal") == pytest.approx(127.5)
    assert _eq5([(680 / 3, 1.0)], "general") == pytest.approx(212.5)


@pytest.mark.parametrize("form", ["literal", "general"])
def test_no_fused_plateau_value_near_an_edge_or_the_fused_threshold(form):
    threshold = fused_decision(form).landing_threshold
    for n in range(1, MAX_SENSORS + 1):
        v = fused_plateaus(form, n).astype(np.float64)
        edge_gap = np.abs(v[:, None] - np.asarray(CLASS_EDGES)[None, :]).min()
        assert edge_gap >= EDGE_CLEARANCE, (form, n, edge_gap)
        assert np.abs(v - threshold).min() >= THRESHOLD_CLEARANCE - 1e-6, (form, n)


@pytest.mark.parametrize("name", ["table1", "radar", "camera"])
def test_no_t_plateau_near_a_sensor_threshold(name):
    f = rule_base_file(name)
    d = decision_from_document(f.data, f.path.name)
    assert d.source == f"{name}.toml"  # the shipped files carry a calibrated decision
    gap = min(abs(t - d.landing_threshold) for t in t_plateaus())
    assert gap >= THRESHOLD_CLEARANCE and all(abs(t - e) >= EDGE_CLEARANCE
                                              for t in t_plateaus() for e in CLASS_EDGES)
