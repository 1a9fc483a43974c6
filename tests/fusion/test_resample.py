"""Resampling onto another grid, keeping UNKNOWN honest."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.fusion.resample import resample_array, resample_map
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid


def test_area_downsample_ignores_unknown_sources():
    src = GeoGrid(0.0, 2.0, 1.0, 2, 2)
    dst = GeoGrid(0.0, 2.0, 2.0, 1, 1)
    v = np.array([[10.0, 20.0], [30.0, 99.0]])
    known = np.array([[True, True], [True, False]])
    out, ok = resample_array(v, known, src, dst, "area")
    assert ok[0, 0] and out[0, 0] == pytest.approx(20.0)  # (10 + 20 + 30) / 3, 99 unused
    out, ok = resample_array(v, np.zeros((2, 2), bool), src, dst, "area")
    assert not ok[0, 0]  # all sources UNKNOWN -> UNKNOWN


def test_area_half_cell_shift_by_hand():
    # Source 1 m cells with values 0, 10, 20 along x; target shifted by 0.5 m.
    src = GeoGrid(0.0, 1.0, 1.0, 1, 3)
    dst = GeoGrid(0.5, 1.0, 1.0, 1, 3)
    out, ok = resample_array(np.array([[0.0, 10.0, 20.0]]), np.ones((1, 3), bool), src, dst,
                             "area")
    # cells: [0.5,1.5] -> (0+10)/2 ; [1.5,2.5] -> 15 ; [2.5,3.5] -> only 20 overlaps (half)
    np.testing.assert_allclose(out[0], [5.0, 15.0, 20.0])
    assert ok.all()
    out, ok = resample_array(np.array([[0.0, 10.0, 20.0]]), np.ones((1, 3), bool), src, dst,
                             "area", min_coverage=0.6)
    assert ok.tolist() == [[True, True, False]]  # last cell only half covered


def test_area_matches_brute_force_supersampling():
    rng = np.random.default_rng(3)
    src = GeoGrid(-3.3, 5.1, 0.7, 11, 13)
    dst = GeoGrid(-4.0, 4.4, 1.3, 7, 8)
    v = rng.uniform(0, 255, src.shape)
    known = rng.random(src.shape) > 0.3
    out, ok = resample_array(v, known, src, dst, "area")
    # Brute force: 140 x 140 sub-points per target cell, each in one source cell.
    n = 140
    ref = np.zeros(dst.shape)
    ref_ok = np.zeros(dst.shape, bool)
    for i in range(dst.rows):
        for j in range(dst.cols):
            x0 = dst.origin_x_m + j * dst.cell_size_m
            y0 = dst.origin_y_m - i * dst.cell_size_m
            xs = x0 + (np.arange(n) + 0.5) / n * dst.cell_size_m
            ys = y0 - (np.arange(n) + 0.5) / n * dst.cell_size_m
            X, Y = np.meshgrid(xs, ys)
            r = np.floor((src.origin_y_m - Y) / src.cell_size_m).astype(int)
            c = np.floor((X - src.origin_x_m) / src.cell_size_m).astype(int)
            inside = (r >= 0) & (r < src.rows) & (c >= 0) & (c < src.cols)
            r, c = r[inside], c[inside]
            k = known[r, c]
            if k.any():
                ref[i, j] = v[r, c][k].mean()
                ref_ok[i, j] = True
    assert (ok == ref_ok).all()
    np.testing.assert_allclose(out[ok], ref[ok], atol=1.0)  # sub-point quantisation


def test_nearest_takes_cell_under_target_centre():
    src = GeoGrid(0.0, 3.0, 1.0, 3, 3)
    v = np.arange(9.0).reshape(3, 3)
    known = np.ones((3, 3), bool)
    known[1, 1] = False
    dst = GeoGrid(-0.5, 3.5, 0.5, 8, 8)  # one row/col of cells hangs outside the source
    out, ok = resample_array(v, known, src, dst, "nearest")
    # target centre (row i, col j) is x = -0.25 + 0.5 j, y = 3.25 - 0.5 i
    for i in range(8):
        for j in range(8):
            x, y = -0.25 + 0.5 * j, 3.25 - 0.5 * i
            r, c = int(np.floor(3.0 - y)), int(np.floor(x))
            inside = 0 <= r < 3 and 0 <= c < 3
            expect_ok = inside and known[r, c]
            assert ok[i, j] == expect_ok
            if expect_ok:
                assert out[i, j] == v[r, c]
    assert ok.sum() == 8 * 4  # the 8 known source cells, 2 x 2 target cells each


def test_resample_map_keeps_sensor_and_selected_layers():
    g = GeoGrid(0.0, 2.0, 1.0, 2, 2)
    hm = HazardMap(np.full((2, 2), 200.0), np.zeros((2, 2), bool), g, sensor="lidar",
                   layers={"slope_deg": np.full((2, 2), 3.0), "x": np.zeros((2, 2))})
    out = resample_map(hm, GeoGrid(0.0, 2.0, 2.0, 1, 1), "area", layers=["slope_deg"])
    assert out.sensor == "lidar" and set(out.layers) == {"slope_deg"}
    assert out.value[0, 0] == pytest.approx(200.0) and out.layers["slope_deg"][0, 0] == 3.0
    with pytest.raises(InputError):
        resample_map(hm, g, "bilinear")
