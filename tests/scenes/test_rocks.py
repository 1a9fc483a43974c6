"""Rocks: Golombek-Rapp fractional area and number density against numerical integration."""

import numpy as np
import pytest
from scipy import integrate, stats

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.rocks import RockPopulation, add_rocks, golombek_q, sample_rocks
from landsight.scenes.terrain import ROCK_DTYPE, ROCK_LABEL_BASE

# 1 km x 1 km, sampling only (never rasterised here).
BIG = GeoGrid.centered(1000, 1000, 1.0)
AREA_M2 = 1e6


def _n_of_d(d, k):
    """Rocks per m^2 per metre of diameter, from -dF/dD / (pi D^2 / 4), F = k exp(-q D)."""
    q = 1.79 + 0.152 / k
    return (k * q * np.exp(-q * d)) / (np.pi * d * d / 4.0)


def _cdf_table(k, a, b):
    """Numerical CDF of the diameters on [a, b] (cumulative trapezoid on a fine grid)."""
    d = np.linspace(a, b, 200_001)
    c = integrate.cumulative_trapezoid(_n_of_d(d, k), d, initial=0.0)
    return d, c / c[-1]


def test_q_of_k():
    assert golombek_q(0.05) == pytest.approx(1.79 + 3.04)
    assert RockPopulation(k=0.2).q == pytest.approx(2.55)


@pytest.mark.parametrize(("k", "d_min", "seed"), [(0.05, 0.5, 0), (0.15, 1.0, 1),
                                                  (0.30, 0.4, 2)])
def test_count_and_diameters_match_model(k, d_min, seed):
    pop = RockPopulation(k=k, d_min_m=d_min)
    t = sample_rocks(BIG, pop, np.random.default_rng(seed))
    expected = AREA_M2 * integrate.quad(_n_of_d, d_min, np.inf, args=(k,))[0]
    assert abs(len(t) - expected) < 3.0 * np.sqrt(expected)
    assert pop.number_density_per_m2(1.0) * AREA_M2 == pytest.approx(expected, rel=1e-6)
    d_max = d_min + 40.0 / golombek_q(k)  # tail beyond holds < e^-40 of the mass
    grid_d, cdf = _cdf_table(k, d_min, d_max)
    p = stats.kstest(t["diameter_m"], lambda x: np.interp(x, grid_d, cdf)).pvalue
    assert p > 0.01
    np.testing.assert_allclose(t["height_m"], 0.5 * t["diameter_m"])


def test_ks_has_power_against_another_k():
    t = sample_rocks(BIG, RockPopulation(k=0.05, d_min_m=0.5), np.random.default_rng(0))
    grid_d, cdf = _cdf_table(0.10, 0.5, 0.5 + 40.0 / golombek_q(0.10))
    assert stats.kstest(t["diameter_m"], lambda x: np.interp(x, grid_d, cdf)).pvalue < 1e-3


@pytest.mark.parametrize("k", [0.05, 0.2])
def test_cumulative_fractional_area_matches_fk(k):
    # Observed sum(pi D^2/4 for D >= D0) / A against F_k(D0) = k exp(-q D0), with the
    # compound-Poisson standard deviation sqrt(A * int n(D) (pi D^2/4)^2 dD) / A.
    t = sample_rocks(BIG, RockPopulation(k=k, d_min_m=0.3), np.random.default_rng(5))
    q = 1.79 + 0.152 / k
    area = np.pi * t["diameter_m"] ** 2 / 4.0
    for d0 in (0.3, 0.5, 1.0, 1.5):
        observed = area[t["diameter_m"] >= d0].sum() / AREA_M2
        model = k * np.exp(-q * d0)
        var = integrate.quad(lambda d: _n_of_d(d, k) * (np.pi * d * d / 4.0) ** 2,
                             d0, np.inf)[0] / AREA_M2
        assert abs(observed - model) < 4.0 * np.sqrt(var), (d0, observed, model)


def test_default_minimum_diameter_is_two_cells():
    g = GeoGrid.centered(400, 400, 0.5)
    t = sample_rocks(g, RockPopulation(k=0.2), np.random.default_rng(0))
    assert t["diameter_m"].min() >= 1.0
    assert t["diameter_m"].min() < 1.05  # the steep law piles rocks near the cut
    coarse = GeoGrid.centered(100, 100, 5.0)
    assert len(sample_rocks(coarse, RockPopulation(k=0.05), np.random.default_rng(0))) == 0


def test_finite_upper_diameter():
    t = sample_rocks(BIG, RockPopulation(k=0.2, d_min_m=0.5, d_max_m=0.8),
                     np.random.default_rng(1))
    assert t["diameter_m"].max() <= 0.8
    expected = AREA_M2 * integrate.quad(_n_of_d, 0.5, 0.8, args=(0.2,))[0]
    assert abs(len(t) - expected) < 3.0 * np.sqrt(expected)


def test_single_rock_shape_and_label():
    g = GeoGrid.centered(41, 41, 0.1)
    t = np.zeros(1, dtype=ROCK_DTYPE)
    t[0] = (0.0, 0.0, 2.0, 1.0)
    ground = np.full(g.shape, 3.0)
    z, lab = add_rocks(ground, np.zeros(g.shape, np.int32), g, t)
    x, y = g.meshgrid()
    r = np.hypot(x, y)
    inside = r < 1.0
    expected = 3.0 + np.where(inside, np.sqrt(np.clip(1 - r**2, 0, None)), 0.0)
    np.testing.assert_allclose(z, expected, atol=1e-12)
    assert z[20, 20] == pytest.approx(4.0)  # ground + height at the centre
    np.testing.assert_array_equal(lab == ROCK_LABEL_BASE, inside)


def test_overlapping_rocks_against_brute_force():
    g = GeoGrid.centered(48, 48, 0.5)
    rng = np.random.default_rng(9)
    n = 40
    t = np.zeros(n, dtype=ROCK_DTYPE)
    t["x_m"] = rng.uniform(-13, 13, n)
    t["y_m"] = rng.uniform(-13, 13, n)
    t["diameter_m"] = rng.uniform(1.0, 4.0, n)
    t["height_m"] = 0.5 * t["diameter_m"]
    ground = rng.normal(0.0, 0.1, g.shape)
    crater_labels = np.where(rng.random(g.shape) < 0.3, 1, 0).astype(np.int32)
    z, lab = add_rocks(ground, crater_labels, g, t)
    # Brute force: height of every rock's ellipsoid at every cell centre.
    x, y = g.meshgrid()
    heights = np.full((n, *g.shape), -np.inf)
    for i, rock in enumerate(t):
        s2 = ((x - rock["x_m"]) ** 2 + (y - rock["y_m"]) ** 2) / (rock["diameter_m"] / 2) ** 2
        heights[i][s2 < 1] = rock["height_m"] * np.sqrt(1 - s2[s2 < 1])
    best = heights.max(axis=0)
    covered = np.isfinite(best)
    np.testing.assert_allclose(z, ground + np.where(covered, best, 0.0), atol=1e-12)
    expected = np.where(covered, ROCK_LABEL_BASE + np.argmax(heights, axis=0), crater_labels)
    np.testing.assert_array_equal(lab, expected)
    assert covered.sum() > 100


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"k": 0.005}, "rocks.k"), ({"k": 0.41}, "rocks.k"), ({"k": float("nan")}, "rocks.k"),
    ({"d_min_m": -1.0}, "rocks.d_min_m"), ({"d_min_m": 1.0, "d_max_m": 0.5}, "rocks.d_max_m"),
    ({"height_to_diameter": 0.0}, "rocks.height_to_diameter"),
])
def test_bad_parameters(kwargs, field):
    with pytest.raises(InputError) as err:
        RockPopulation(**kwargs)
    assert err.value.field == field
    assert "rocks" in str(err.value)
