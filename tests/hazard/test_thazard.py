"""T-hazard maps on hand-built terrains and images, values from closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.hazard.lander import LanderSpec
from landsight.hazard.maps import HazardMap
from landsight.hazard.thazard import active_sensor_hazard, camera_hazard
from landsight.scenes.grid import GeoGrid

SAFE_ONLY = 680.0 / 3.0  # centroid of the full SAFE triangle (170, 255, 255)
UNSAFE_ONLY = 85.0 / 3.0  # centroid of the full UNSAFE triangle (0, 0, 85)


def _plane(grid, slope_deg, azimuth=0.7):
    x, y = grid.meshgrid()
    g = np.tan(np.radians(slope_deg))
    return 100.0 + g * (np.cos(azimuth) * x + np.sin(azimuth) * y)


def _two_set_centroid(w_a, set_a, w_b, set_b):
    """Centroid of max(min(w_a, A), min(w_b, B)) on a fine grid (independent of the engine)."""
    y = np.linspace(0, 255, 2_550_001)

    def tri(a, b, c):
        up = np.where(b > a, (y - a) / max(b - a, 1e-300), 1.0)
        dn = np.where(c > b, (c - y) / max(c - b, 1e-300), 1.0)
        return np.clip(np.minimum(up, dn), 0, 1) * ((y >= a) & (y <= c))

    mu = np.maximum(np.minimum(w_a, tri(*set_a)), np.minimum(w_b, tri(*set_b)))
    return np.trapezoid(mu * y, y) / np.trapezoid(mu, y)


def test_flat_plane_is_safe_and_steep_plane_unsafe():
    grid = GeoGrid.centered(48, 40, 0.5)
    flat = active_sensor_hazard(_plane(grid, 2.0), None, grid)
    assert isinstance(flat, HazardMap) and flat.coverage == 1.0
    np.testing.assert_allclose(flat.value, SAFE_ONLY, atol=1e-4)
    np.testing.assert_allclose(flat.layers["slope_deg"], 2.0, atol=1e-4)
    steep = active_sensor_hazard(_plane(grid, 20.0), None, grid)
    np.testing.assert_allclose(steep.value, UNSAFE_ONLY, atol=1e-4)
    assert {"slope_deg", "roughness_m", "rule:flat_smooth", "rule:steep"} <= set(steep.layers)
    np.testing.assert_allclose(steep.layers["rule:steep"], 1.0)


def test_mid_slope_blends_safe_and_risky():
    grid = GeoGrid.centered(30, 30, 0.5)
    m = active_sensor_hazard(_plane(grid, 7.5), None, grid, rule_base="table1-paper")
    # 7.5 deg: FLAT 0.5, SLOPED 0.5 (paper sets 5-10-15 deg); SMOOTH 1 -> SAFE 0.5, RISKY 0.5
    expected = _two_set_centroid(0.5, (170, 255, 255), 0.5, (85, 170, 255))
    np.testing.assert_allclose(m.value, expected, atol=1e-3)


def test_rock_is_unsafe_and_unknown_propagates():
    grid = GeoGrid.centered(40, 40, 0.5)
    z = np.zeros(grid.shape)
    z[20, 20] = 1.0  # a 1 m spike: roughness 1 * (1 - 1/81) > 0.5 m limit -> ROCKY
    unknown = np.zeros(grid.shape, bool)
    unknown[0:3, :] = True
    m = active_sensor_hazard(z, unknown, grid, lander=LanderSpec(footprint_m=4.0))
    assert m.value[20, 20] == pytest.approx(UNSAFE_ONLY, abs=1e-4)
    assert m.layers["roughness_m"][20, 20] == pytest.approx(80 / 81, abs=1e-6)
    assert m.unknown[0:3].all() and not m.unknown[3:].any()
    assert m.value[35, 35] == pytest.approx(SAFE_ONLY, abs=1e-4)


def test_rule_base_with_wrong_inputs_is_rejected():
    grid = GeoGrid.centered(10, 10, 1.0)
    with pytest.raises(InputError, match="inputs must be"):
        active_sensor_hazard(np.zeros(grid.shape), None, grid, rule_base="camera")


def test_camera_hazard_constant_and_checkerboard():
    grid = GeoGrid.centered(20, 20, 1.0)
    calm = camera_hazard(np.full(grid.shape, 0.4), grid, window_px=3, intensity_scale=1.0)
    np.testing.assert_allclose(calm.value, SAFE_ONLY, atol=1e-4)
    board = (np.indices(grid.shape).sum(axis=0) % 2).astype(float)
    rough = camera_hazard(board, grid, window_px=3, intensity_scale=1.0)
    # V = sqrt(20)/9 = 0.50 of the intensity scale: ROCKY -> UNSAFE
    np.testing.assert_allclose(rough.value[1:-1, 1:-1], UNSAFE_ONLY, atol=1e-4)
    np.testing.assert_allclose(rough.layers["intensity_std"][1:-1, 1:-1], np.sqrt(20) / 9,
                               atol=1e-6)
    # V at 10 % of the scale: SMOOTH 0.5, ROUGH 0.5 (the hand-set camera-paper sets 8-12 %,
    # 8-12-17 %)
    v = 0.06 * np.sqrt(20) / 9
    half = camera_hazard(0.06 * board, grid, window_px=3, intensity_scale=v / 0.10,
                         rule_base="camera-paper")
    expected = _two_set_centroid(0.5, (170, 255, 255), 0.5, (85, 170, 255))
    np.testing.assert_allclose(half.value[1:-1, 1:-1], expected, atol=1e-3)


def test_slope_only_rule_base_ignores_roughness():
    # a 5 deg plane (FLAT is full up to 5 deg for a 15 deg limit) with a 2 m spike: Table I
    # calls the spike ROCKY -> UNSAFE, the slope-only (radar) rules see only the slope
    grid = GeoGrid.centered(21, 21, 1.0)
    xs, _ = grid.meshgrid()
    z = np.tan(np.radians(4.0)) * xs
    z[10, 10] += 2.0
    table1 = active_sensor_hazard(z, None, grid, window_m=5.0)
    slope_only = active_sensor_hazard(z, None, grid, window_m=5.0, rule_base="slope",
                                      sensor="radar")
    assert table1.value[10, 10] == pytest.approx(UNSAFE_ONLY, abs=1e-3)
    far = slope_only.known & (table1.layers["slope_deg"] < 5.0)
    assert far.sum() > 300
    np.testing.assert_allclose(slope_only.value[far], SAFE_ONLY, atol=1e-3)
