"""Gridding points into elevation maps, against brute force and closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.hazard.elevation_map import ElevationMap, grid_covering, grid_points
from landsight.scenes.grid import GeoGrid


def _brute(x, y, z, grid, reducer):
    """Per-cell reduction by looping over cells with explicit edge tests."""
    out = np.zeros(grid.shape)
    count = np.zeros(grid.shape, int)
    for r in range(grid.rows):
        top = grid.origin_y_m - r * grid.cell_size_m
        for c in range(grid.cols):
            left = grid.origin_x_m + c * grid.cell_size_m
            sel = ((x >= left) & (x < left + grid.cell_size_m)
                   & (y <= top) & (y > top - grid.cell_size_m))
            count[r, c] = sel.sum()
            if sel.any():
                out[r, c] = {"mean": np.mean, "min": np.min, "max": np.max}[reducer](z[sel])
    return out, count


@pytest.mark.parametrize("reducer", ["mean", "min", "max"])
def test_reducers_match_brute_force(reducer):
    rng = np.random.default_rng(3)
    grid = GeoGrid(10.0, 20.0, 0.5, 12, 9)
    x = rng.uniform(9.0, 15.5, 400)  # some points fall off the grid on purpose
    y = rng.uniform(13.0, 21.0, 400)
    z = rng.normal(0, 2, 400)
    emap = grid_points(x, y, z, grid, reducer=reducer)
    want, count = _brute(x, y, z, grid, reducer)
    np.testing.assert_array_equal(emap.count, count)
    np.testing.assert_array_equal(emap.unknown, count == 0)
    assert emap.unknown.any() and not emap.unknown.all()
    np.testing.assert_allclose(emap.elevation_m[count > 0], want[count > 0], rtol=1e-6,
                               atol=1e-6)
    assert not emap.filled.any()


def test_no_point_gives_all_unknown_map():
    grid = GeoGrid.centered(4, 5, 1.0)
    emap = grid_points([], [], [], grid)
    assert emap.unknown.all() and emap.count.sum() == 0 and emap.coverage == 0.0
    far = grid_points([100.0], [100.0], [1.0], grid, fill_holes=True)
    assert far.unknown.all() and not far.filled.any()


def test_hole_filling_is_exact_on_a_plane_and_marked():
    grid = GeoGrid.centered(20, 20, 1.0)
    xc, yc = grid.meshgrid()
    plane = 0.3 * xc - 0.2 * yc + 5.0
    keep = np.ones(grid.shape, bool)
    keep[7:11, 8:12] = False     # an enclosed hole of 16 cells
    keep[:, :3] = False          # unobserved strip at the border: not a hole
    emap_off = grid_points(xc[keep], yc[keep], plane[keep], grid)
    np.testing.assert_array_equal(emap_off.unknown, ~keep)
    emap = grid_points(xc[keep], yc[keep], plane[keep], grid, fill_holes=True)
    hole = np.zeros(grid.shape, bool)
    hole[7:11, 8:12] = True
    np.testing.assert_array_equal(emap.filled, hole)
    np.testing.assert_array_equal(emap.unknown, ~keep & ~hole)
    # linear interpolation of a plane is the plane
    np.testing.assert_allclose(emap.elevation_m[hole], plane[hole], atol=1e-4)
    np.testing.assert_array_equal(emap.count[hole], 0)
    small = grid_points(xc[keep], yc[keep], plane[keep], grid, fill_holes=True,
                        max_hole_cells=15)
    assert not small.filled.any()


def test_grid_covering_is_snapped_and_minimal():
    rng = np.random.default_rng(5)
    x = rng.uniform(-7.3, 12.1, 200)
    y = rng.uniform(3.3, 9.9, 200)
    x[0], y[0] = 2.0, 4.0  # points exactly on cell edges
    x[1], y[1] = 12.5, 9.5
    cell = 0.5
    g = grid_covering(x, y, cell)
    assert g.contains(x, y).all()
    for v in (g.origin_x_m, g.origin_y_m):
        assert v / cell == pytest.approx(round(v / cell), abs=1e-9)
    xmin, ymin, xmax, ymax = g.bounds
    # one cell less on any side would lose a point
    assert (x < xmin + cell).any() and (x >= xmax - cell).any()
    assert (y <= ymin + cell).any() and (y > ymax - cell).any()
    emap = grid_points(x, y, np.zeros_like(x), g)
    assert emap.count.sum() == x.size
    with pytest.raises(InputError):
        grid_covering([], [], cell)
    with pytest.raises(InputError):
        grid_covering(x, y, 0.0)


def test_bad_input():
    grid = GeoGrid.centered(3, 3, 1.0)
    with pytest.raises(InputError, match="reducer"):
        grid_points([0.0], [0.0], [0.0], grid, reducer="median")
    with pytest.raises(InputError):
        grid_points([0.0, 1.0], [0.0], [0.0], grid)
    with pytest.raises(InputError, match="max_hole_cells"):
        grid_points([0.0], [0.0], [0.0], grid, fill_holes=True, max_hole_cells=0)



def test_elevation_map_casts_and_checks_its_arrays():
    grid = GeoGrid(0.0, 2.0, 1.0, 2, 3)
    elev = np.arange(6.0).reshape(2, 3) + 1.0
    unknown = np.array([[0, 1, 0], [0, 0, 0]])
    emap = ElevationMap(elevation_m=elev, unknown=unknown, filled=np.zeros((2, 3), int),
                        count=np.ones((2, 3)), grid=grid)
    assert [a.dtype for a in (emap.elevation_m, emap.unknown, emap.filled, emap.count)] == [
        np.float32, bool, bool, np.int32]
    assert emap.elevation_m.tolist() == [[1.0, 0.0, 3.0], [4.0, 5.0, 6.0]]  # 0 under UNKNOWN
    with pytest.raises(InputError, match="count: shape \\(3, 2\\) does not match grid"):
        ElevationMap(elevation_m=elev, unknown=unknown, filled=np.zeros((2, 3), bool),
                     count=np.ones((3, 2)), grid=grid)
