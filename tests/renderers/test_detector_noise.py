"""Detector noise: photon-transfer curve, fixed pattern, dark current, full well, seeds."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.renderers.detector_noise import NoiseModel, fixed_pattern, noisy_dn
from landsight.renderers.sensor_model import SensorModel

SHAPE = (256, 256)


def flat_signal(level_dn, offset=100.0):
    return np.full(SHAPE, level_dn + offset)


@pytest.mark.parametrize("level", [20.0, 200.0, 1000.0, 3000.0])
def test_flat_frame_variance_follows_photon_transfer_curve(level):
    k, read_e = 4.0, 10.0
    sensor = SensorModel(offset_dn=100.0, exposure_s=0.01)
    noise = NoiseModel(conversion_gain_e_per_dn=k, read_noise_e=read_e, dark_current_e_s=0.0,
                       prnu=0.0, dsnu_e_s=0.0)
    dn = noisy_dn(flat_signal(level), sensor, noise, seed=7).astype(np.float64)
    # Poisson: var(electrons) = mean; in DN: S K / K^2 = S / K; plus read noise and the
    # uniform rounding error of the ADC (1/12 DN^2)
    want = level / k + (read_e / k) ** 2 + 1.0 / 12.0
    assert dn.var() == pytest.approx(want, rel=0.05)
    assert dn.mean() == pytest.approx(level + 100.0, abs=0.05)


def test_fixed_pattern_cancels_in_frame_differences():
    """The classic photon-transfer measurement: var((A - B) / sqrt 2) with two frames."""
    k, read_e, level = 2.5, 6.0, 1500.0
    sensor = SensorModel(offset_dn=50.0)
    noise = NoiseModel(conversion_gain_e_per_dn=k, read_noise_e=read_e, dark_current_e_s=0.0,
                       prnu=0.02, dsnu_e_s=0.0)
    a = noisy_dn(flat_signal(level, 50.0), sensor, noise, seed=1).astype(np.float64)
    b = noisy_dn(flat_signal(level, 50.0), sensor, noise, seed=2).astype(np.float64)
    # per-pixel mean differs by PRNU: S (1 + p); temporal variance S (1 + p) / K on average
    temporal = ((a - b) ** 2 / 2).mean()
    assert temporal == pytest.approx(level / k + (read_e / k) ** 2 + 1 / 12, rel=0.05)
    # the single frame has the fixed pattern on top: (0.02 * 1500)^2 = 900 DN^2
    assert a.var() == pytest.approx(temporal + (0.02 * level) ** 2, rel=0.05)


def test_prnu_map_is_seeded_and_sized():
    n = NoiseModel(prnu=0.03, dsnu_e_s=4.0, fpn_seed=11)
    p1, d1 = fixed_pattern(SHAPE, n)
    p2, d2 = fixed_pattern(SHAPE, n)
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(d1, d2)
    assert p1.std() == pytest.approx(0.03, rel=0.03) and d1.std() == pytest.approx(4.0, rel=0.03)
    p3, _ = fixed_pattern(SHAPE, NoiseModel(prnu=0.03, fpn_seed=12))
    assert not np.array_equal(p1, p3)
    # without temporal noise the relative spread of a flat frame is the PRNU
    quiet = NoiseModel(prnu=0.03, shot_noise=False, read_noise_e=0.0, dark_current_e_s=0.0,
                       dsnu_e_s=0.0, fpn_seed=11)
    dn = noisy_dn(flat_signal(2000.0, 0.0), SensorModel(), quiet).astype(np.float64)
    assert dn.std() / dn.mean() == pytest.approx(0.03, rel=0.03)


def test_dark_current_grows_with_exposure():
    noise = NoiseModel(conversion_gain_e_per_dn=2.0, dark_current_e_s=400.0, read_noise_e=0.0,
                       prnu=0.0, dsnu_e_s=0.0)
    for t in (0.05, 0.2):
        sensor = SensorModel(exposure_s=t, offset_dn=10.0)
        dn = noisy_dn(np.full(SHAPE, 10.0), sensor, noise, seed=3).astype(np.float64)
        assert dn.mean() == pytest.approx(10.0 + 400.0 * t / 2.0, rel=0.01)
        # dark shot noise: var = D t / K
        assert dn.var() == pytest.approx(400.0 * t / 2.0 / 2.0 + 1 / 12, rel=0.06)


def test_full_well_clips_without_blooming():
    k, well = 4.0, 12000.0
    noise = NoiseModel(conversion_gain_e_per_dn=k, full_well_e=well, read_noise_e=0.0,
                       dark_current_e_s=0.0, prnu=0.0, dsnu_e_s=0.0)
    sensor = SensorModel(offset_dn=20.0)
    s = np.full((64, 64), 20.0 + 100.0)
    s[32, 32] = 20.0 + 50_000.0  # 200 000 electrons, 16x the well
    dn = noisy_dn(s, sensor, noise, seed=5).astype(np.float64)
    assert dn[32, 32] == well / k + 20.0
    ring = dn[31:34, 31:34].copy()
    ring[1, 1] = np.nan
    # neighbours of the saturated pixel stay at the local level (no charge spill)
    assert np.nanmax(ring) < 120.0 + 5 * np.sqrt(100.0 / k) + 1


def test_adc_clips_and_noise_is_deterministic_from_seed():
    sensor = SensorModel(adc_bits=10)
    noise = NoiseModel(full_well_e=1e6)
    s = np.full((32, 32), 5000.0)
    assert (noisy_dn(s, sensor, noise) == 1023).all()
    s = np.random.default_rng(0).uniform(0, 900, (32, 32))
    a = noisy_dn(s, sensor, noise, seed=9)
    np.testing.assert_array_equal(a, noisy_dn(s, sensor, noise, seed=9))
    assert not np.array_equal(a, noisy_dn(s, sensor, noise, seed=10))
    # no noise model: the noise-free digitiser
    np.testing.assert_array_equal(noisy_dn(s, sensor, None), np.rint(s).astype(np.uint16))


def test_input_checks():
    with pytest.raises(InputError) as exc:
        NoiseModel(read_noise_e=-1.0)
    assert exc.value.field == "read_noise_e"
    with pytest.raises(InputError):
        NoiseModel(prnu=0.9)
    with pytest.raises(InputError):
        noisy_dn(np.zeros(5), SensorModel(), NoiseModel())
