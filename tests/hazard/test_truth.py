"""Plane-fit ground truth on hand-built terrains: a tilted plane, single rocks."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.hazard.lander import LanderSpec
from landsight.hazard.truth import ground_truth, max_rock_height_under_footprint
from landsight.scenes.grid import GeoGrid
from landsight.scenes.terrain import ROCK_DTYPE, Terrain


def _plane(grid, slope_deg):
    x, y = grid.meshgrid()
    return 50.0 + np.tan(np.radians(slope_deg)) * (0.6 * x + 0.8 * y)


@pytest.mark.parametrize("slope,safe", [(12.0, True), (18.0, False)])
def test_tilted_plane_slope_and_binary(slope, safe):
    grid = GeoGrid.centered(40, 40, 0.25)
    t = ground_truth(Terrain(_plane(grid, slope), grid), LanderSpec(), model="plane-fit")
    k = ~t.unknown
    np.testing.assert_allclose(t.layers["slope_deg"][k], slope, atol=1e-3)  # float32 DEM
    assert t.layers["obstacle_m"][k].max() < 1e-3
    assert np.all(t.binary.value[k] == (255.0 if safe else 0.0))
    assert t.binary.sensor == "truth" and t.graded.grid == grid


def test_single_rock_footprint_intersection():
    grid = GeoGrid.centered(60, 60, 0.2)
    rocks = np.array([(0.3, -0.5, 0.8, 0.7)], dtype=ROCK_DTYPE)
    t = ground_truth(Terrain(np.zeros(grid.shape), grid, rocks=rocks), LanderSpec(),
                     model="plane-fit")
    x, y = grid.meshgrid()
    # independent geometry: distance from the rock centre to the 4 m square around each cell
    dx = np.maximum(np.abs(x - 0.3) - 2.0, 0)
    dy = np.maximum(np.abs(y + 0.5) - 2.0, 0)
    under = np.hypot(dx, dy) <= 0.4
    np.testing.assert_array_equal(t.layers["rock_height_m"] > 0, under)
    np.testing.assert_allclose(t.layers["obstacle_m"][under], 0.7)
    assert np.all(t.binary.value[under] == 0) and np.all(t.binary.value[~under] == 255)
    # graded: flat & smooth -> SAFE centroid 680/3; obstacle 0.7 m > 0.5 m -> ROCKY -> 85/3
    np.testing.assert_allclose(t.graded.value[~under], 680 / 3, atol=1e-4)
    np.testing.assert_allclose(t.graded.value[under], 85 / 3, atol=1e-4)
    assert t.safe.sum() == (~under).sum()


def test_small_rock_is_safe_and_dem_relief_counts():
    grid = GeoGrid.centered(40, 40, 0.25)
    rocks = np.array([(0.0, 0.0, 0.4, 0.3)], dtype=ROCK_DTYPE)
    z = np.zeros(grid.shape)
    z[30, 30] = 2.0  # relief without a rock-table entry
    t = ground_truth(Terrain(z, grid, rocks=rocks), model="plane-fit")
    assert t.binary.value[20, 20] == 255.0 and t.layers["obstacle_m"][20, 20] == pytest.approx(0.3)
    n = 17  # 4 m / 0.25 m = 16 cells -> 17
    assert t.layers["relief_m"][30, 30] == pytest.approx(2.0 * (1 - 1 / n**2), rel=1e-6)
    assert t.binary.value[30, 30] == 0.0


def test_rock_rasteriser_edges():
    grid = GeoGrid(0.0, 10.0, 1.0, 10, 10)
    rocks = np.array([(-5.0, 5.0, 1.0, 9.0), (5.5, 5.5, 0.0, 1.0)], dtype=ROCK_DTYPE)
    h = max_rock_height_under_footprint(rocks, grid, 2.0)
    # first rock lies 5 m west of the map, out of reach of every footprint
    # second: a point rock at (5.5, 5.5) is under footprints whose centre is within 1 m
    x, y = grid.meshgrid()
    expected = (np.abs(x - 5.5) <= 1.0) & (np.abs(y - 5.5) <= 1.0)
    np.testing.assert_array_equal(h > 0, expected)
