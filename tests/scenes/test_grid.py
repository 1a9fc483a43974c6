"""GeoGrid: cell geometry against hand-computed coordinates and rasterio's transform."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid


def test_cell_centres_by_hand():
    g = GeoGrid(origin_x_m=100.0, origin_y_m=50.0, cell_size_m=2.0, rows=3, cols=4)
    # x of column 0 centre: 100 + 1; y of row 0 centre: 50 - 1 (north-up)
    np.testing.assert_allclose(g.x_centers_m, [101, 103, 105, 107])
    np.testing.assert_allclose(g.y_centers_m, [49, 47, 45])
    assert g.bounds == (100.0, 44.0, 108.0, 50.0)
    assert g.center_m == (104.0, 47.0)


def test_affine_matches_rasterio_convention():
    from rasterio.transform import xy

    g = GeoGrid(-3.0, 7.5, 0.5, 6, 9)
    x, y = xy(g.to_affine(), [0, 5], [0, 8], offset="center")
    np.testing.assert_allclose(x, g.xy_of([0, 5], [0, 8])[0])
    np.testing.assert_allclose(y, g.xy_of([0, 5], [0, 8])[1])
    assert GeoGrid.from_affine(g.to_affine(), 6, 9) == g


@given(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.floats(0.01, 100),
       st.integers(1, 500), st.integers(1, 500))
def test_rc_of_inverts_xy_of(ox, oy, cell, rows, cols):
    g = GeoGrid(ox, oy, cell, rows, cols)
    r = np.arange(rows)[:, None] * np.ones((1, 3), int)
    c = np.linspace(0, cols - 1, 3).astype(int)[None, :] * np.ones((rows, 1), int)
    x, y = g.xy_of(r, c)
    rr, cc = g.rc_of(x, y)
    assert np.array_equal(rr, r) and np.array_equal(cc, c)


def test_centered_and_with_cell_size():
    g = GeoGrid.centered(10, 20, 0.5, center_x_m=5.0, center_y_m=-2.0)
    assert g.center_m == (5.0, -2.0)
    coarse = g.with_cell_size(2.0)
    assert coarse.shape == (3, 5)  # 5 m x 10 m rounded up to whole 2 m cells
    assert coarse.origin_x_m == g.origin_x_m and coarse.origin_y_m == g.origin_y_m


@pytest.mark.parametrize("kwargs", [dict(cell_size_m=0.0), dict(cell_size_m=-1.0),
                                    dict(rows=0), dict(cell_size_m=float("nan"))])
def test_bad_grid_raises(kwargs):
    base = dict(origin_x_m=0.0, origin_y_m=0.0, cell_size_m=1.0, rows=2, cols=2)
    base.update(kwargs)
    with pytest.raises(InputError):
        GeoGrid(**base)


def test_sample_nearest_against_brute_force_nearest_centre():
    from landsight.scenes.grid import sample_nearest

    g = GeoGrid(612_000.25, 4_012_000.75, 0.5, 7, 9)
    values = np.arange(63, dtype=np.float64).reshape(7, 9)
    rng = np.random.default_rng(3)
    xmin, ymin, xmax, ymax = g.bounds
    x = rng.uniform(xmin - 1.0, xmax + 1.0, 500)
    y = rng.uniform(ymin - 1.0, ymax + 1.0, 500)
    x[:3] = np.nan  # a missed ray
    got = sample_nearest(g, values, x, y)
    xs, ys = g.meshgrid()
    for i in range(x.size):
        inside = xmin <= x[i] < xmax and ymin < y[i] <= ymax
        if not inside:  # also NaN coordinates
            assert np.isnan(got[i])
            continue
        d = np.maximum(np.abs(xs - x[i]), np.abs(ys - y[i]))  # the cell holding the point
        assert got[i] == values.flat[np.argmin(d)]
    assert np.isnan(got).sum() > 3 and (~np.isnan(got)).sum() > 200
    assert sample_nearest(g, values, [xmin + 0.1], [ymax - 0.1], fill=-1.0)[0] == 0.0
    assert sample_nearest(g, values, [xmax + 0.1], [ymax - 0.1], fill=-1.0)[0] == -1.0
    with pytest.raises(InputError):
        sample_nearest(g, values[:3], x, y)
