"""Cliff wall: total rise, steepest gradient, orientation and position of the scarp."""

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.cliff import CliffWall, cliff_elevation
from landsight.scenes.procedural import generate


def test_height_and_steepest_gradient_along_the_normal():
    c = CliffWall(height_m=8.0, azimuth_deg=90.0, offset_m=0.0, width_m=3.0)
    x = np.linspace(-60.0, 60.0, 240_001)
    z = cliff_elevation(x, np.zeros_like(x), c)
    assert z[-1] - z[0] == pytest.approx(8.0, rel=1e-9)
    g = np.diff(z) / np.diff(x)
    assert g.max() == pytest.approx(8.0 / 3.0, rel=1e-6)
    assert c.max_slope_deg == pytest.approx(np.degrees(np.arctan(8.0 / 3.0)))
    # 10 %-90 % of the rise spans width * atanh(0.8) = 3.296 m (tanh(2s/w) = +-0.8).
    lo, hi = np.interp([-0.8 * 4.0, 0.8 * 4.0], z, x)
    assert hi - lo == pytest.approx(3.0 * np.arctanh(0.8), rel=1e-4)


@pytest.mark.parametrize(("azimuth", "uphill"), [(0.0, (0.0, 1.0)), (90.0, (1.0, 0.0)),
                                                 (180.0, (0.0, -1.0)),
                                                 (135.0, (np.sqrt(0.5), -np.sqrt(0.5)))])
def test_rises_toward_azimuth_clockwise_from_north(azimuth, uphill):
    c = CliffWall(height_m=4.0, azimuth_deg=azimuth, width_m=1.0)
    ux, uy = uphill
    hi = cliff_elevation(np.array(50 * ux), np.array(50 * uy), c)
    lo = cliff_elevation(np.array(-50 * ux), np.array(-50 * uy), c)
    assert hi == pytest.approx(2.0) and lo == pytest.approx(-2.0)
    # Along the scarp line (perpendicular to the azimuth) the height does not change.
    along = cliff_elevation(np.array([-30 * uy, 30 * uy]), np.array([30 * ux, -30 * ux]), c)
    np.testing.assert_allclose(along, 0.0, atol=1e-12)


def test_offset_moves_the_midline():
    c = CliffWall(height_m=6.0, azimuth_deg=90.0, offset_m=5.0, width_m=2.0)
    assert cliff_elevation(np.array(15.0), np.array(0.0), c, center_m=(10.0, 0.0)) == 0.0
    assert cliff_elevation(np.array(5.0), np.array(0.0), c) == 0.0


def test_cliff_terrain_rise():
    t = generate("cliff", seed=0, size_cells=128, cell_size_m=0.5, relief=None)
    z = t.elevation_m.astype(float)
    # 8 m scarp rising to the east through the centre; far edges are 10 widths away.
    np.testing.assert_allclose(z[:, -1] - z[:, 0], 8.0, rtol=1e-6)
    # 10 %-90 % rise over 3 * atanh(0.8) m, read off one row by linear interpolation.
    x = t.grid.x_centers_m
    lo, hi = np.interp([-3.2, 3.2], z[10], x)
    assert hi - lo == pytest.approx(3.0 * np.arctanh(0.8), rel=0.02)
    assert 0.5 * (lo + hi) == pytest.approx(0.0, abs=0.01)
    np.testing.assert_array_equal(t.labels, 0)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"height_m": 0.0}, "cliff.height_m"), ({"width_m": 0.0}, "cliff.width_m"),
    ({"azimuth_deg": float("inf")}, "cliff.azimuth_deg"),
    ({"offset_m": float("nan")}, "cliff.offset_m"),
])
def test_bad_parameters(kwargs, field):
    with pytest.raises(InputError) as err:
        CliffWall(**kwargs)
    assert err.value.field == field
