"""Membership functions vs scikit-fuzzy and numerical integration."""

from __future__ import annotations

import numpy as np
import pytest
import skfuzzy as fuzz
from scipy.integrate import quad

from landsight.core.errors import InputError
from landsight.hazard.fuzzy.membership import (
    Gaussian,
    LeftShoulder,
    RightShoulder,
    Shoulder,
    Trapezoid,
    Triangle,
    membership_from_dict,
)
from landsight.hazard.fuzzy.variables import FuzzyVariable

X = np.linspace(-20.0, 280.0, 30001)


@pytest.mark.parametrize("abc", [(0, 0, 85), (0, 85, 170), (85, 170, 255), (170, 255, 255),
                                 (3.5, 7.25, 40.0)])
def test_triangle_matches_skfuzzy_trimf(abc):
    np.testing.assert_allclose(Triangle(*abc)(X), fuzz.trimf(X, list(abc)), atol=1e-12)


@pytest.mark.parametrize("abcd", [(0, 10, 20, 30), (0, 0, 20, 30), (5, 10, 40, 40),
                                  (1, 2, 2, 9)])
def test_trapezoid_matches_skfuzzy_trapmf(abcd):
    np.testing.assert_allclose(Trapezoid(*abcd)(X), fuzz.trapmf(X, list(abcd)), atol=1e-12)


def test_gaussian_matches_skfuzzy_gaussmf():
    np.testing.assert_allclose(Gaussian(100.0, 17.0)(X), fuzz.gaussmf(X, 100.0, 17.0),
                               atol=1e-12)


def test_shoulders_values():
    left, right = LeftShoulder(5.0, 10.0), RightShoulder(5.0, 10.0)
    x = np.array([-100.0, 5.0, 7.5, 10.0, 1e6, np.nan])
    np.testing.assert_allclose(left(x), [1, 1, 0.5, 0, 0, 0])
    np.testing.assert_allclose(right(x), [0, 0, 0.5, 1, 1, 0])
    assert isinstance(left, Shoulder) and left.side == "left" and right.side == "right"


@pytest.mark.parametrize("m", [Triangle(0, 0, 85), Triangle(2, 30, 41), Trapezoid(0, 10, 25, 60),
                               Trapezoid(5, 5, 7, 7.5), Gaussian(40.0, 9.0),
                               LeftShoulder(20, 50), RightShoulder(20, 50)])
@pytest.mark.parametrize("lo,hi", [(0.0, 100.0), (12.0, 33.0)])
def test_area_within_equals_quadrature(m, lo, hi):
    pts = [p for p in (0, 2, 5, 7, 7.5, 10, 20, 25, 30, 41, 50, 60, 85) if lo < p < hi]
    ref, _ = quad(lambda t: float(m(np.array([t]))[0]), lo, hi, points=pts or None, limit=200)
    assert m.area_within(lo, hi) == pytest.approx(ref, abs=1e-7)


def test_closed_form_areas_and_peaks():
    assert Triangle(0, 85, 170).area == 85.0 and Triangle(0, 85, 170).peak == 85.0
    assert Triangle(0, 0, 85).peak == 0.0 and Triangle(170, 255, 255).peak == 255.0
    assert Trapezoid(0, 10, 30, 60).area == pytest.approx(0.5 * (60 + 20))
    assert Trapezoid(0, 10, 30, 60).peak == 20.0
    g = Gaussian(3.0, 2.0)
    assert g.area == pytest.approx(2.0 * np.sqrt(2 * np.pi)) and g.peak == 3.0
    # open shoulder on [0, 90]: plateau [0, 5] -> peak 2.5, area 5 + 2.5
    ls = LeftShoulder(5.0, 10.0, range=(0.0, 90.0))
    assert ls.peak == 2.5 and ls.area == pytest.approx(7.5)
    rs = RightShoulder(10.0, 15.0, range=(0.0, 90.0))
    assert rs.peak == 52.5 and rs.area == pytest.approx(75.0 + 2.5)
    with pytest.raises(InputError):
        _ = LeftShoulder(5.0, 10.0).area


def test_breakpoints():
    assert Triangle(0, 0, 85).breakpoints == (0.0, 85.0)
    assert Trapezoid(1, 2, 3, 4).breakpoints == (1.0, 2.0, 3.0, 4.0)
    assert RightShoulder(2, 6).breakpoints == (2.0, 6.0)
    assert Triangle(0, 0, 85).limits(0.0) == (0.0, 1.0)


def test_from_dict_and_round_trip():
    for d in ({"type": "triangle", "points": [0, 0, 85]},
              {"type": "trapezoid", "points": [0, 1, 2, 3]},
              {"type": "left_shoulder", "points": [1, 2]},
              {"type": "right-shoulder", "points": [1, 2]},
              {"type": "shoulder", "side": "right", "points": [1, 2]},
              {"type": "gaussian", "mean": 1.0, "sigma": 2.0}):
        m = membership_from_dict(d)
        m2 = membership_from_dict(m.to_dict())
        np.testing.assert_array_equal(m(X), m2(X))
    assert membership_from_dict({"type": "triangle", "points": [0, 0, 85]}) == Triangle(0, 0, 85)


@pytest.mark.parametrize("bad", [{"type": "triangle", "points": [0, 1]},
                                 {"type": "triangle", "points": [3, 2, 1]},
                                 {"type": "blob", "points": [1]},
                                 {"points": [1, 2, 3]},
                                 {"type": "gaussian", "mean": 0, "sigma": 0},
                                 {"type": "shoulder", "side": "up", "points": [0, 1]},
                                 {"type": "trapezoid", "points": [0, 1, "x", 3]}])
def test_bad_membership_raises_input_error(bad):
    with pytest.raises(InputError):
        membership_from_dict(bad)


def test_variable_fuzzify_and_coverage():
    v = FuzzyVariable("slope_deg", {"FLAT": LeftShoulder(5, 10), "SLOPED": Triangle(5, 10, 15),
                                    "STEEP": RightShoulder(10, 15)}, (0, 90))
    d = v.fuzzify(np.array([0.0, 7.5, 12.5, 40.0]))
    np.testing.assert_allclose(d["FLAT"], [1, 0.5, 0, 0])
    np.testing.assert_allclose(d["SLOPED"], [0, 0.5, 0.5, 0])
    np.testing.assert_allclose(d["STEEP"], [0, 0, 0.5, 1])
    assert v.uncovered_points().size == 0
    assert v.peak("STEEP") == pytest.approx(52.5) and v.area("FLAT") == pytest.approx(7.5)
    gap = FuzzyVariable("x", {"A": Triangle(0, 0, 10), "B": Triangle(20, 30, 40),
                              "C": RightShoulder(40, 50)}, (0, 100))
    pts = gap.uncovered_points()
    assert pts.min() == 10.0 and pts.max() == 40.0  # (10, 20] uncovered and the point 40
    with pytest.raises(InputError, match="do not cover"):
        gap.check_covers_range()
