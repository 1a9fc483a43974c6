"""Fractal relief: RMS slope by an independent finite difference, spectral exponent, checks."""

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.relief import FractalRelief, fractal_relief, rms_slope_deg


def _interior_rms_slope_deg(z: np.ndarray, h: float) -> float:
    """Central differences on interior cells only, written out by hand."""
    gx = (z[1:-1, 2:] - z[1:-1, :-2]) / (2 * h)
    gy = (z[2:, 1:-1] - z[:-2, 1:-1]) / (2 * h)
    return float(np.degrees(np.arctan(np.sqrt(np.mean(gx**2 + gy**2)))))


@pytest.mark.parametrize(("rms", "hurst", "h"), [(2.0, 0.8, 0.5), (5.0, 0.5, 1.0),
                                                 (12.0, 0.9, 0.25), (4.0, 1.0, 2.0)])
def test_rms_slope_matches_request(rms, hurst, h):
    z = fractal_relief((200, 256), h, FractalRelief(rms_slope_deg=rms, hurst=hurst),
                       np.random.default_rng(3))
    assert z.shape == (200, 256)
    assert abs(_interior_rms_slope_deg(z, h) - rms) / rms < 0.03
    assert abs(rms_slope_deg(z, h) - rms) < 1e-9  # the plain-gradient definition, exactly
    assert abs(z.mean()) < 1e-9


@pytest.mark.parametrize("hurst", [0.5, 0.8])
def test_power_spectrum_exponent(hurst):
    # Radially averaged periodogram of fBm ~ k^-(2H+2) (Voss 1988); fit in log-log.
    n = 512
    z = fractal_relief((n, n), 1.0, FractalRelief(rms_slope_deg=5.0, hurst=hurst),
                       np.random.default_rng(11))
    p = np.abs(np.fft.fft2(z)) ** 2
    k = np.hypot(*np.meshgrid(np.fft.fftfreq(n), np.fft.fftfreq(n)))
    edges = np.geomspace(4.0 / n, 0.4, 25)
    idx = np.digitize(k.ravel(), edges)
    kk, pp = [], []
    for i in range(1, len(edges)):
        sel = idx == i
        kk.append(k.ravel()[sel].mean())
        pp.append(p.ravel()[sel].mean())
    slope = np.polyfit(np.log(kk), np.log(pp), 1)[0]
    assert slope == pytest.approx(-(2 * hurst + 2), abs=0.15)


def test_corner_wavelength_flattens_long_wavelengths():
    n = 256
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    plain = fractal_relief((n, n), 1.0, FractalRelief(5.0, 0.8), rng_a)
    corner = fractal_relief((n, n), 1.0, FractalRelief(5.0, 0.8, corner_wavelength_m=8.0), rng_b)
    # Same slope; with the roll-off the long-wavelength (elevation) variance is smaller.
    assert corner.std() < 0.5 * plain.std()
    assert _interior_rms_slope_deg(corner, 1.0) == pytest.approx(5.0, rel=0.03)


def test_deterministic_and_zero_request():
    a = fractal_relief((64, 64), 0.5, FractalRelief(), np.random.default_rng(1))
    b = fractal_relief((64, 64), 0.5, FractalRelief(), np.random.default_rng(1))
    c = fractal_relief((64, 64), 0.5, FractalRelief(), np.random.default_rng(2))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    flat = fractal_relief((8, 8), 0.5, FractalRelief(rms_slope_deg=0.0), np.random.default_rng(1))
    np.testing.assert_array_equal(flat, 0.0)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"rms_slope_deg": -1.0}, "relief.rms_slope_deg"),
    ({"rms_slope_deg": 60.0}, "relief.rms_slope_deg"),
    ({"hurst": 0.0}, "relief.hurst"),
    ({"hurst": 1.5}, "relief.hurst"),
    ({"corner_wavelength_m": 0.0}, "relief.corner_wavelength_m"),
])
def test_bad_parameters(kwargs, field):
    with pytest.raises(InputError) as err:
        FractalRelief(**kwargs)
    assert err.value.field == field


def test_bad_shape_and_cell_size():
    with pytest.raises(InputError):
        fractal_relief((1, 5), 0.5, FractalRelief(), np.random.default_rng(0))
    with pytest.raises(InputError):
        fractal_relief((8, 8), 0.0, FractalRelief(), np.random.default_rng(0))
