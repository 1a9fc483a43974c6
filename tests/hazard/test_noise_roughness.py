"""Roughness beyond the sensor's noise: pure noise reads smooth, real relief keeps its size."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from landsight.core.errors import InputError
from landsight.hazard.noise_roughness import (
    cell_noise_m,
    noise_level_k,
    roughness_beyond_noise,
)
from landsight.hazard.terrain_features import terrain_features


def test_level_is_the_normal_quantile_of_the_window():
    # two-sided: P(|N| > k) = alpha / W for each of the W cells of the 9-cell window's
    # inscribed disc: the centres within 4 cells, counted here by brute force (49)
    w = sum(1 for i in range(-4, 5) for j in range(-4, 5) if i * i + j * j <= 16)
    assert w == 49
    k = noise_level_k(9, 0.01)
    assert 2 * norm.sf(k) * w == pytest.approx(0.01, rel=1e-9)
    assert noise_level_k(1, 0.05) == pytest.approx(norm.ppf(1 - 0.025))


def test_closed_form_and_cell_noise():
    r = np.array([[0.0, 0.3, 1.0]])
    out = roughness_beyond_noise(r, 0.1, 1, exceedance=0.05)
    k = norm.ppf(1 - 0.025)
    np.testing.assert_allclose(out, np.sqrt(np.maximum(r ** 2 - (0.1 * k) ** 2, 0)))
    np.testing.assert_allclose(cell_noise_m(0.1, np.array([[4, 1, 0]])), [[0.05, 0.1, np.inf]])
    with pytest.raises(InputError, match="noise_m"):
        cell_noise_m(-1.0, np.ones((1, 1)))


@pytest.mark.parametrize("sigma", [0.03, 0.10])
def test_noise_on_a_plane_reads_smooth_and_a_rock_stays(sigma):
    rng = np.random.default_rng(3)
    n, s, w = 160, 0.5, 9
    j, i = np.meshgrid(np.arange(n), np.arange(n))
    plane = 0.05 * j * s - 0.02 * i * s
    z = plane + rng.normal(0.0, sigma, (n, n))
    f = terrain_features(z, s, window=w)
    k = ~f.unknown
    # the raw residual takes noise for rocks: the largest |residual| of the 49 cells of the
    # 9-cell window's inscribed disc, median about 2.4 sigma (2.46 for 49 normals)
    assert np.median(f.roughness_m[k]) > 2.3 * sigma
    beyond = roughness_beyond_noise(f.roughness_m, sigma, w)
    assert (beyond[k] > 0).mean() < 0.05  # about the exceedance, and never much more
    rock = z.copy()
    rock[80, 80] += 1.0
    f2 = terrain_features(rock, s, window=w)
    b2 = roughness_beyond_noise(f2.roughness_m, sigma, w)
    allowance = noise_level_k(w) * sigma
    assert b2[80, 80] == pytest.approx(np.sqrt(f2.roughness_m[80, 80] ** 2 - allowance ** 2))
    assert b2[80, 80] > 0.6  # a 1 m rock stays well above what the noise explains


def test_a_stated_allowance_replaces_the_exceedance_level():
    from landsight.hazard.noise_roughness import noise_allowance_k, stated_k_sigma

    r = np.array([[0.1, 0.25, 1.0]])
    out = roughness_beyond_noise(r, 0.1, 9, k_sigma=2.0)
    np.testing.assert_allclose(out, np.sqrt(np.maximum(r ** 2 - 0.2 ** 2, 0)))
    assert stated_k_sigma({"noise_allowance": {"k_sigma": 1.5}}) == 1.5
    assert stated_k_sigma({}) is None
    assert noise_allowance_k({}, 9) == noise_level_k(9)
    assert noise_allowance_k({"noise_allowance": {"k_sigma": 0}}, 9) == 0.0
    for bad in ({"k_sigma": -1}, {"k_sigma": "2"}, {"k_sigma": True}, {"k": 2}, 3):
        with pytest.raises(InputError, match="noise_allowance"):
            stated_k_sigma({"noise_allowance": bad})
    with pytest.raises(InputError, match="k_sigma"):
        roughness_beyond_noise(r, 0.1, 9, k_sigma=11.0)


def test_the_lidar_map_uses_its_rule_files_allowance(tmp_path):
    import tomllib

    from landsight.hazard.rulebases import rule_base_path
    from landsight.hazard.thazard import active_sensor_hazard
    from landsight.scenes.grid import GeoGrid
    from landsight.studies.calibration.rulebase_toml import rule_base_toml

    rng = np.random.default_rng(5)
    n, s = 40, 0.5
    z = rng.normal(0.0, 0.05, (n, n))
    grid = GeoGrid(0.0, 0.0, s, n, n)
    doc = tomllib.loads(rule_base_path("table1").read_text())
    path = tmp_path / "mine.toml"
    for k in (0.0, 2.5):
        doc["noise_allowance"] = {"k_sigma": k}
        path.write_text(rule_base_toml(doc, []))
        hz = active_sensor_hazard(z, None, grid, rule_base=path, noise_m=0.05,
                                  keep_strengths=False)
        f = terrain_features(z, s, window=hz.metadata["window_cells"])
        want = np.where(f.unknown, 0.0, roughness_beyond_noise(f.roughness_m, 0.05,
                                                               f.window_cells, k_sigma=k))
        assert hz.metadata["noise_allowance_k_sigma"] == k
        np.testing.assert_allclose(hz.layers["roughness_m"], want, atol=1e-6)
    del doc["noise_allowance"]  # a file without one: the exceedance level
    path.write_text(rule_base_toml(doc, []))
    hz = active_sensor_hazard(z, None, grid, rule_base=path, noise_m=0.05)
    assert hz.metadata["noise_allowance_k_sigma"] == pytest.approx(noise_level_k(9))
