"""The eq. 5 contribution tables against fuzzifying every value with the hazard engine."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.fusion.contributions import ContributionTable
from landsight.fusion.fuse import fuse_hazard
from landsight.hazard.fuzzy.membership import (
    Gaussian,
    LeftShoulder,
    RightShoulder,
    Trapezoid,
    Triangle,
)
from landsight.hazard.fuzzy.variables import FuzzyVariable
from landsight.hazard.scale import hazard_output_variable


def direct(variable, h, form):
    """Fuzzify each value with the engine's memberships, then eq. 5's terms."""
    names = list(variable.sets)
    deg = np.stack([variable.sets[n](h) for n in names])
    p = np.array([variable.peak(n) for n in names])
    a = np.array([variable.area(n) for n in names])
    if form == "literal":
        j = np.argmax(deg, axis=0)
        return p[j] * a[j], a[j]
    return (deg * (p * a)[:, None]).sum(0), (deg * a[:, None]).sum(0)


ODD = FuzzyVariable("odd", {
    "LOW": LeftShoulder(20.0, 60.0),
    "STEP": Trapezoid(50.0, 50.0, 90.0, 140.0),  # vertical edge at 50
    "MID": Triangle(80.0, 120.0, 200.0),
    "HIGH": RightShoulder(150.0, 150.0),  # vertical edge at 150
}, (0.0, 255.0))


@pytest.mark.parametrize("variable", [hazard_output_variable(), ODD], ids=["paper", "odd"])
@pytest.mark.parametrize("form", ["literal", "general"])
def test_table_equals_direct_fuzzification(variable, form):
    rng = np.random.default_rng(1)
    table = ContributionTable.of(variable, form)
    h = np.concatenate([rng.uniform(0, 255, 20000), table.points,
                        [0.0, 20.0, 42.5, 50.0, 60.0, 85.0, 127.5, 150.0, 212.5, 255.0]])
    h = h.astype(np.float32)
    num, den = table(h)
    ref_num, ref_den = direct(variable, h.astype(np.float64), form)
    np.testing.assert_allclose(num, ref_num, rtol=2e-5, atol=1e-3)
    np.testing.assert_allclose(den, ref_den, rtol=2e-5, atol=1e-4)


def test_non_piecewise_sets_use_the_engine_path():
    gauss = FuzzyVariable("g", {"LO": Gaussian(50.0, 30.0), "HI": Gaussian(200.0, 30.0)},
                          (0.0, 255.0))
    assert not ContributionTable.supports(gauss)
    h, _ = fuse_hazard([np.array([50.0])], [np.array([False])], [1.0], gauss, "literal")
    assert h[0] == pytest.approx(50.0, abs=1e-4)  # LO dominates: its peak
