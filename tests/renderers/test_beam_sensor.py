"""The beam-sensor model shared by lidar and radar: one table of ranges, one spelling of
the range modes, the same checks on both sensors."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.renderers.beam_sensor import FIELD_RANGES, BeamSensorModel
from landsight.renderers.lidar import LidarModel
from landsight.renderers.radar import RadarModel
from landsight.renderers.range_measurement import RANGE_MODES, reduce_subrays

MODELS = (LidarModel, RadarModel)
#: An explicit field of view keeps the default one (beams x beam width) out of the way
#: while the beam counts go to their limits.
FOV = {"fov_x_deg": 10.0, "fov_y_deg": 10.0}


def _outside(b) -> list:
    """Values just outside the bounds ``b`` (integers step by 1)."""
    step = 1 if isinstance(b.low, int) else 1e-3
    return [b.low - step if b.low_inclusive else b.low,
            b.high + step if b.high_inclusive else b.high]


@pytest.mark.parametrize("cls", MODELS)
@pytest.mark.parametrize("name", sorted(FIELD_RANGES))
def test_every_shared_bound_is_enforced_on_both_sensors(cls, name):
    b = FIELD_RANGES[name]
    if name == "max_range_m":  # its low bound is the model's min_range_m
        with pytest.raises(InputError) as err:
            cls(min_range_m=5.0, max_range_m=5.0)
        assert err.value.field == name
    else:
        for v in _outside(b):
            with pytest.raises(InputError) as err:
                cls(**{**FOV, name: v})
            assert err.value.field == name, v
    # the closed ends are allowed (a window needs max_range_m above min_range_m)
    ends = [v for v, closed in ((b.low, b.low_inclusive), (b.high, b.high_inclusive)) if closed]
    for v in ends if name != "min_range_m" else [b.low]:
        assert getattr(cls(**{**FOV, name: v}), name) == v


@pytest.mark.parametrize("cls", MODELS)
def test_models_are_beam_sensors_with_their_own_modes(cls):
    m = cls()
    assert isinstance(m, BeamSensorModel)
    assert m.range_mode == cls.RANGE_MODES[0]
    assert set(cls.RANGE_MODES) <= set(RANGE_MODES)
    d = m.to_dict()
    assert d["range_mode"] == m.range_mode and "return_mode" not in d
    assert (d["fov_x_deg"], d["fov_y_deg"]) == m.field_of_view_deg
    with pytest.raises(TypeError):
        cls(8)  # keyword-only: 16 fields are never given by position


@pytest.mark.parametrize(("cls", "mode"), [(RadarModel, "leading_edge"), (LidarModel, "centroid"),
                                           (RadarModel, "first")])
def test_a_range_mode_of_another_spelling_or_sensor_is_refused_in_one_line(cls, mode):
    with pytest.raises(InputError) as err:
        cls(range_mode=mode)
    assert err.value.field == "range_mode"
    assert ", ".join(cls.RANGE_MODES) in err.value.message
    assert "\n" not in str(err.value)


def test_range_modes_reduce_sub_rays_as_documented():
    inf = np.inf
    # beam 0: three returns; beam 1: nothing returns
    t = np.array([[10.0, 12.0, 11.0], [inf, inf, inf]])
    p = np.array([[1.0, 2.0, 4.0], [0.0, 0.0, 0.0]])
    want = {"first": 10.0, "last": 12.0, "strongest": 11.0,
            "mean": (10.0 + 24.0 + 44.0) / 7.0, "centroid": (10.0 + 24.0 + 44.0) / 7.0,
            "leading-edge": 10.0}  # the nearest at >= 0.25 of the peak power 4
    for mode in RANGE_MODES:
        r, power = reduce_subrays(t, p, mode, threshold_rel=0.25)
        assert r[0] == pytest.approx(want[mode]), mode
        assert r[1] == inf, mode
        np.testing.assert_array_equal(power, [7.0, 0.0])
