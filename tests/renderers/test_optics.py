"""PSF and jitter blur: mean preserved, kernel moments, encircled energy, blur length."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import j0, j1

from landsight.core.errors import InputError
from landsight.renderers.optics import (
    J1_ZERO,
    JitterModel,
    Optics,
    airy_first_zero_px,
    airy_psf,
    apply_jitter,
    apply_psf,
    gaussian_psf,
    jitter_kernel,
    line_of_sight_path,
)


def centred_moments(k):
    n = k.shape[0]
    c = np.arange(n) - n // 2
    rows, cols = np.meshgrid(c, c, indexing="ij")
    mr, mc = (k * rows).sum(), (k * cols).sum()
    return mr, mc, (k * (rows - mr) ** 2).sum(), (k * (cols - mc) ** 2).sum()


@pytest.mark.parametrize("optics", [Optics("gaussian", psf_sigma_px=1.3),
                                    Optics("airy", airy_first_zero_px=2.0)])
def test_psf_preserves_the_mean(optics):
    img = np.random.default_rng(4).gamma(2.0, 10.0, (96, 80))
    out = apply_psf(img, optics)
    assert out.mean() == pytest.approx(img.mean(), rel=1e-12)
    assert out.std() < img.std()  # it does blur


def test_gaussian_kernel_variance():
    # a pixel-integrated Gaussian: variance sigma^2 + 1/12 (box of one pixel)
    for sigma in (0.7, 2.0):
        k = gaussian_psf(sigma)
        assert k.sum() == pytest.approx(1.0)
        _, _, vr, vc = centred_moments(k)
        assert vr == pytest.approx(sigma**2 + 1 / 12, rel=1e-3)
        assert vc == pytest.approx(vr)


def test_airy_encircled_energy_at_first_dark_ring():
    # closed form (Rayleigh): EE(r) = 1 - J0(x)^2 - J1(x)^2 at x = 3.8317 is 0.838,
    # renormalised to the kernel's truncation at 4 dark rings (EE = 0.95 there, x = 13.32)
    r0 = 8.0
    k = airy_psf(r0)
    n = k.shape[0]
    c = np.arange(n) - n // 2
    rr = np.hypot(*np.meshgrid(c, c, indexing="ij"))
    x_trunc = 13.3237  # 4th zero of J1
    want = (1 - j0(J1_ZERO) ** 2 - j1(J1_ZERO) ** 2) / (1 - j0(x_trunc) ** 2 - j1(x_trunc) ** 2)
    assert k[rr <= r0].sum() == pytest.approx(want, rel=0.02)
    assert airy_first_zero_px(600e-9, 8.0, 6e-6) == pytest.approx(0.976)


@pytest.mark.parametrize("rate, exposure", [(2.0, 0.04), (5.0, 0.02), (1.0, 0.3)])
def test_jitter_blur_length_is_rate_times_exposure(rate, exposure):
    ifov = 0.01  # mrad per pixel: streaks of 8 to 30 pixels
    jit = JitterModel(rate_mrad_s=rate, direction_deg=0.0)
    k = jitter_kernel(line_of_sight_path(jit, exposure, steps=4096) / ifov)
    length = rate * exposure / ifov  # pixels
    _, mc, vr, vc = centred_moments(k)
    # a uniform streak of length l splatted bilinearly: variance l^2/12 + 1/6
    assert np.sqrt(12 * (vc - 1 / 6)) == pytest.approx(length, rel=0.02)
    assert vr == pytest.approx(0.0, abs=1e-9) and abs(mc) < 1e-9


def test_jitter_direction_and_image_effect():
    jit = JitterModel(rate_mrad_s=3.0, direction_deg=90.0)  # toward image up
    path = line_of_sight_path(jit, 0.05)
    assert np.allclose(path[:, 0], 0.0) and path[-1, 1] > 0
    img = np.zeros((41, 41))
    img[20, 20] = 1.0
    out = apply_jitter(img, Optics(jitter=jit), 0.05, ifov_mrad=0.01)  # 15 px streak
    cols = np.flatnonzero(out.sum(axis=0) > 1e-9)
    rows = np.flatnonzero(out.sum(axis=1) > 1e-9)
    assert cols.tolist() == [20] and rows.size >= 15
    assert out.sum() == pytest.approx(1.0)


def test_random_jitter_has_the_requested_rms_rate():
    jit = JitterModel(rms_rate_mrad_s=0.8, corner_hz=20.0, seed=3)
    t_exp = 60.0  # long enough for all tones to average
    path = line_of_sight_path(jit, t_exp, steps=200_000)
    rate = np.diff(path, axis=0) / (t_exp / path.shape[0])
    assert rate.std(axis=0) == pytest.approx([0.8, 0.8], rel=0.05)
    np.testing.assert_array_equal(path, line_of_sight_path(jit, t_exp, steps=200_000))


def test_input_checks():
    with pytest.raises(InputError) as exc:
        Optics("bokeh")
    assert exc.value.field == "psf"
    with pytest.raises(InputError):
        JitterModel(rate_mrad_s=-1.0)
    with pytest.raises(InputError):
        apply_psf(np.zeros(4), Optics("gaussian"))
