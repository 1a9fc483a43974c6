"""Sensor model: DN from radiance, checked against hand-computed counts."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.renderers.sensor_model import SensorModel, radiance_to_dn


def test_dn_is_rounded_gain_exposure_radiance():
    s = SensorModel(exposure_s=0.5, gain_dn=10.0, band_weights=(0.5, 0.25, 0.25))
    rad = np.array([[[1.0, 2.0, 6.0], [0.0, 0.0, 0.0]]], np.float32)
    # band = 0.5 + 0.5 + 1.5 = 2.5 -> 5 * 2.5 = 12.5 -> 12 (half to even); 0 -> 0
    assert radiance_to_dn(rad, s).tolist() == [[12, 0]]
    assert radiance_to_dn(rad, s).dtype == np.uint16


def test_saturation_and_adc_bits():
    rad = np.full((2, 2, 3), 1e6, np.float32)
    assert (radiance_to_dn(rad, SensorModel()) == 4095).all()
    assert (radiance_to_dn(rad, SensorModel(adc_bits=8)) == 255).all()
    assert (radiance_to_dn(rad, SensorModel(saturation_dn=3000)) == 3000).all()
    assert radiance_to_dn(rad, SensorModel(adc_bits=20)).dtype == np.uint32
    assert (radiance_to_dn(rad, SensorModel(adc_bits=20)) == 2**20 - 1).all()


def test_offset_and_nan_safe():
    s = SensorModel(exposure_s=1.0, gain_dn=1.0, offset_dn=64.0)
    rad = np.array([[[np.nan] * 3, [10.0] * 3]], np.float32)
    assert radiance_to_dn(rad, s).tolist() == [[0, 74]]


@pytest.mark.parametrize("kwargs", [{"exposure_s": 0}, {"gain_dn": -1}, {"adc_bits": 0},
                                    {"adc_bits": 12.5}, {"saturation_dn": 5000},
                                    {"band_weights": (0, 0, 0)}])
def test_bad_settings_raise(kwargs):
    with pytest.raises(InputError):
        SensorModel(**kwargs)


def test_dict_round_trip():
    s = SensorModel(exposure_s=0.003, adc_bits=14, saturation_dn=16000)
    assert SensorModel.from_dict(s.to_dict()) == s
