"""Exposure control: the metered percentile lands on target; a 5 deg sun is never black."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.renderers.exposure import ExposureControl, auto_exposure_s, exposed_sensor
from landsight.renderers.sensor_model import SensorModel


def test_auto_exposure_puts_the_percentile_on_target():
    band = np.random.default_rng(0).uniform(0.0, 2.0, (100, 100))
    sensor = SensorModel(gain_dn=6000.0, offset_dn=10.0)
    ctl = ExposureControl("auto", percentile=90.0, target_fraction=0.5)
    t = auto_exposure_s(band, sensor, ctl)
    lp = np.percentile(band, 90.0)
    assert t == pytest.approx(0.5 * (4095 - 10) / (6000.0 * lp), rel=1e-12)
    # the full well, when lower than the ADC range, is the usable range
    t_w = auto_exposure_s(band, sensor, ctl, full_well_dn=2000.0)
    assert t_w == pytest.approx(0.5 * 2000.0 / (6000.0 * lp), rel=1e-12)
    # only valid pixels are metered
    valid = band < 1.0
    assert auto_exposure_s(band, sensor, ctl, valid) == pytest.approx(
        0.5 * 4085 / (6000.0 * np.percentile(band[valid], 90.0)), rel=1e-12)


def test_limits_black_frames_and_fixed_mode():
    sensor = SensorModel()
    ctl = ExposureControl("auto", max_exposure_s=0.5, min_exposure_s=1e-3)
    assert auto_exposure_s(np.zeros((8, 8)), sensor, ctl) == 0.5
    assert auto_exposure_s(np.full((8, 8), 1e9), sensor, ctl) == 1e-3
    assert exposed_sensor(np.ones((4, 4)), sensor, ExposureControl()) is sensor
    assert exposed_sensor(np.ones((4, 4)), sensor, None) is sensor
    with pytest.raises(InputError) as exc:
        ExposureControl("sometimes")
    assert exc.value.field == "exposure"
    with pytest.raises(InputError):
        ExposureControl("auto", min_exposure_s=1.0, max_exposure_s=0.1)


def test_low_sun_frame_is_usable_with_auto_exposure(variant):
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.detector_noise import NoiseModel
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose
    from landsight.scenes.procedural import generate
    from landsight.scenes.sun import Sun

    terrain = generate("default", seed=3, size_cells=64, cell_size_m=0.5)
    tscene = build_scene(terrain, Sun(5.0, 120.0))
    cam = CameraModel.from_fov(35.0, 48, 48)
    pose = Pose(0, 0, 40.0)
    rs = RenderSettings(spp=4, seed=1)
    fixed = render_frame(tscene, cam, pose, settings=rs)
    ctl = ExposureControl("auto", percentile=99.0, target_fraction=0.8)
    auto = render_frame(tscene, cam, pose, settings=rs, exposure=ctl)
    noisy = render_frame(tscene, cam, pose, settings=rs, exposure=ctl, noise=NoiseModel())
    p99 = np.percentile(auto.dn[auto.valid], 99.0)
    # no noise, no blur: the 99th percentile sits at 80 % of 4095 up to rounding
    assert p99 == pytest.approx(0.8 * 4095, rel=0.01)
    assert auto.metadata["exposure_s"] > 3 * fixed.metadata["exposure_s"]
    assert auto.metadata["sensor"]["exposure_s"] == auto.metadata["exposure_s"]
    assert auto.metadata["exposure"]["mode"] == "auto"
    lit = auto.valid & ~auto.shadow
    assert np.median(auto.dn[lit]) > 0.1 * 4095
    # the expected DN of the lit pixels scales with the metered exposure
    ratio = auto.metadata["exposure_s"] / fixed.metadata["exposure_s"]
    assert auto.dn[lit].mean() == pytest.approx(fixed.dn[lit].mean() * ratio, rel=0.01)
    # with detector noise the full well (16 000 e- = 4000 DN) is the range; never black
    assert np.percentile(noisy.dn[noisy.valid], 99.0) == pytest.approx(0.8 * 4000, rel=0.03)
    assert noisy.metadata["noise"]["full_well_e"] == 16000.0
