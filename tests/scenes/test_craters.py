"""Craters: size-frequency distribution (KS, Poisson count), profile, labels, input checks."""

import numpy as np
import pytest
from scipy import stats

from landsight.core.errors import InputError
from landsight.scenes.craters import CraterPopulation, add_craters, crater_profile, sample_craters
from landsight.scenes.grid import GeoGrid
from landsight.scenes.terrain import CRATER_DTYPE, CRATER_LABEL_BASE

# A 2 km x 2 km grid (sampling only; never rasterised here).
BIG = GeoGrid.centered(2000, 2000, 1.0)
AREA_KM2 = 4.0


def _truncated_pareto_cdf(d, d_min, d_max, b):
    """CDF of N(>=D) ~ D^-b truncated to [d_min, d_max], written from the definition."""
    return (1.0 - (d / d_min) ** -b) / (1.0 - (d_max / d_min) ** -b)


@pytest.mark.parametrize(("b", "d_min", "d_max", "seed"), [(2.8, 2.0, 50.0, 0),
                                                           (2.0, 1.0, 20.0, 1),
                                                           (3.2, 5.0, 100.0, 2)])
def test_diameters_follow_truncated_power_law(b, d_min, d_max, seed):
    pop = CraterPopulation(density_per_km2=500.0, b=b, d_min_m=d_min, d_max_m=d_max)
    t = sample_craters(BIG, pop, np.random.default_rng(seed))
    d = t["diameter_m"]
    assert d.min() >= d_min and d.max() <= d_max
    p = stats.kstest(d, lambda x: _truncated_pareto_cdf(x, d_min, d_max, b)).pvalue
    assert p > 0.01
    # The test has power: a clearly different slope is rejected on the same sample.
    p_wrong = stats.kstest(d, lambda x: _truncated_pareto_cdf(x, d_min, d_max, b + 0.6)).pvalue
    assert p_wrong < 1e-3


def test_count_matches_density_within_3_sigma():
    pop = CraterPopulation(density_per_km2=500.0, b=2.8, d_min_m=2.0, d_max_m=50.0)
    expected = 500.0 * AREA_KM2 * (1.0 - (50.0 / 2.0) ** -2.8)
    for seed in range(5):
        n = len(sample_craters(BIG, pop, np.random.default_rng(seed)))
        assert abs(n - expected) < 3.0 * np.sqrt(expected)


def test_cumulative_density_at_larger_diameter():
    # N(>=10 m) = density * (10/2)^-b per km^2 (the cumulative SFD itself).
    pop = CraterPopulation(density_per_km2=5000.0, b=2.8, d_min_m=2.0, d_max_m=1000.0)
    t = sample_craters(BIG, pop, np.random.default_rng(7))
    expected = 5000.0 * AREA_KM2 * ((10.0 / 2.0) ** -2.8 - (1000.0 / 2.0) ** -2.8)
    n = int((t["diameter_m"] >= 10.0).sum())
    assert abs(n - expected) < 3.0 * np.sqrt(expected)


def test_centres_uniform_and_depths():
    pop = CraterPopulation(density_per_km2=500.0)
    t = sample_craters(BIG, pop, np.random.default_rng(4))
    assert stats.kstest(t["x_m"], stats.uniform(-1000.0, 2000.0).cdf).pvalue > 0.01
    assert stats.kstest(t["y_m"], stats.uniform(-1000.0, 2000.0).cdf).pvalue > 0.01
    np.testing.assert_allclose(t["depth_m"], 0.2 * t["diameter_m"])
    assert np.all(np.diff(t["diameter_m"]) <= 0)  # largest first


def test_with_min_diameter_carries_density_along_power_law():
    pop = CraterPopulation(density_per_km2=600.0, b=2.8, d_min_m=2.0, d_max_m=50.0)
    sub = pop.with_min_diameter(4.0)
    # N(>=4) = 600 (4/2)^-2.8; same number of craters between 4 and 50 m.
    assert sub.density_per_km2 == pytest.approx(600.0 * 2.0 ** -2.8)
    assert sub.expected_count(1e6) == pytest.approx(600.0 * (2.0 ** -2.8 - 25.0 ** -2.8))
    assert pop.with_min_diameter(1.0) is pop
    assert pop.with_min_diameter(60.0) is None


def _single(d, x=0.0, y=0.0):
    t = np.zeros(1, dtype=CRATER_DTYPE)
    t[0] = (x, y, d, 0.2 * d)
    return t


def test_profile_depth_and_rim_height_on_flat_ground():
    # D = 20 m on 0.1 m cells, centre on a cell centre: rim crest and floor are sampled.
    g = GeoGrid.centered(801, 801, 0.1)
    pop = CraterPopulation(depth_to_diameter=0.2, rim_height_to_diameter=0.036,
                           ejecta_extent_radii=3.0)
    z, lab = add_craters(np.zeros(g.shape), np.zeros(g.shape, np.int32), g, _single(20.0), pop)
    rim = z.max()
    floor = z.min()
    assert rim == pytest.approx(0.036 * 20.0, rel=1e-3)
    assert rim - floor == pytest.approx(0.2 * 20.0, rel=1e-3)  # depth rim-to-floor = 0.2 D
    assert z[400, 400] == pytest.approx(floor)  # floor at the centre
    # Along the east ray: rises inside, falls outside, zero beyond 3 radii (30 m).
    ray = z[400, 400:]
    r = np.arange(ray.size) * 0.1
    assert np.all(np.diff(ray[r <= 10.0]) > 0)
    assert np.all(np.diff(ray[(r >= 10.0) & (r <= 30.0)]) < 0)
    assert np.all(ray[(r > 10.0) & (r < 29.9)] > 0)
    assert np.all(ray[r > 30.0] == 0.0)
    # Ejecta thickness ~ (r/R)^-3 between 1.2 R and 2 R, less the far-field shift.
    e3 = 3.0 ** -3
    for s in (1.2, 1.5, 2.0):
        expected = 0.72 * (s ** -3 - e3) / (1 - e3)
        assert ray[int(round(s * 100))] == pytest.approx(expected, rel=1e-6)
    # Labels: exactly the cells inside the rim crest.
    x, y = g.meshgrid()
    np.testing.assert_array_equal(lab == CRATER_LABEL_BASE, np.hypot(x, y) <= 10.0)


def test_profile_function_is_continuous_at_rim_and_edge():
    d = 10.0
    eps = 1e-9
    inside, outside = crater_profile(np.array([5.0 - eps, 5.0 + eps]), d)
    assert inside == pytest.approx(outside, abs=1e-6)
    assert crater_profile(np.array([15.0 - eps]), d)[0] == pytest.approx(0.0, abs=1e-6)


def test_later_craters_superpose_and_relabel():
    g = GeoGrid.centered(200, 200, 0.25)
    t = np.zeros(2, dtype=CRATER_DTYPE)
    t[0] = (0.0, 0.0, 30.0, 6.0)
    t[1] = (3.0, 0.0, 4.0, 0.8)
    pop = CraterPopulation()
    base = np.full(g.shape, 5.0)
    z, lab = add_craters(base, np.zeros(g.shape, np.int32), g, t, pop)
    x, y = g.meshgrid()
    r0 = np.hypot(x, y)
    r1 = np.hypot(x - 3.0, y)
    expected = 5.0 + crater_profile(r0, 30.0) + crater_profile(r1, 4.0)
    np.testing.assert_allclose(z, expected, atol=1e-12)
    expected_lab = np.where(r1 <= 2.0, CRATER_LABEL_BASE + 1,
                            np.where(r0 <= 15.0, CRATER_LABEL_BASE, 0))
    np.testing.assert_array_equal(lab, expected_lab)
    np.testing.assert_array_equal(base, 5.0)  # input untouched


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"density_per_km2": -1.0}, "craters.density_per_km2"),
    ({"b": 0.0}, "craters.b"),
    ({"d_min_m": 0.0}, "craters.d_min_m"),
    ({"d_min_m": 10.0, "d_max_m": 5.0}, "craters.d_max_m"),
    ({"depth_to_diameter": 0.6}, "craters.depth_to_diameter"),
    ({"rim_height_to_diameter": 0.2}, "craters.rim_height_to_diameter"),
    ({"ejecta_extent_radii": 1.0}, "craters.ejecta_extent_radii"),
])
def test_bad_parameters(kwargs, field):
    with pytest.raises(InputError) as err:
        CraterPopulation(**kwargs)
    assert err.value.field == field


def test_absurd_density_is_refused():
    with pytest.raises(InputError) as err:
        sample_craters(BIG, CraterPopulation(density_per_km2=1e9), np.random.default_rng(0))
    assert err.value.field == "craters.density_per_km2"
