"""The solar disc: penumbra width behind a step, shadow-fraction channel, radiometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landsight.scenes.grid import GeoGrid
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain


def step_terrain(height_m: float, cell_m: float = 0.25, n: int = 256) -> Terrain:
    """Flat ground with a vertical step of ``height_m`` along y = 0 (high side north)."""
    g = GeoGrid.centered(n, n, cell_m)
    z = np.zeros((n, n), np.float32)
    z[: n // 2, :] = height_m  # rows run south, so the first half is north (y > 0)
    return Terrain(z, g, name="step")


def test_disc_directions_cover_the_disc():
    from landsight.renderers.sun_disc import disc_directions, probe_directions

    sun = Sun(40.0, 30.0, distance_au=1.0)
    d = disc_directions(sun, 64)
    ang = np.degrees(np.arccos(np.clip(d @ sun.direction, -1, 1)))
    r = sun.angular_diameter_deg / 2
    # equal solid-angle cells: the outermost centre at cos = 1 - (1 - cos R) (N - 0.5) / N
    r_last = np.degrees(np.arccos(1 - (1 - np.cos(np.radians(r))) * 63.5 / 64))
    assert ang.max() == pytest.approx(r_last, rel=1e-6) and ang.max() < r
    mean = d.mean(axis=0)
    assert np.degrees(np.arccos(mean @ sun.direction / np.linalg.norm(mean))) < 0.02 * r
    p = probe_directions(sun)
    pa = np.degrees(np.arccos(np.clip(p @ sun.direction, -1, 1)))
    assert pa.max() == pytest.approx(r / np.cos(np.pi / 8), rel=1e-5)  # circumscribed octagon


@pytest.mark.parametrize("el_deg, distance_au", [(15.0, 1.0), (30.0, 1.524)])
def test_penumbra_width_behind_a_vertical_step(variant, el_deg, distance_au):
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import visible_fraction

    h = 10.0
    sun = Sun(el_deg, 0.0, distance_au=distance_au, disc=True)  # sun in the north
    tscene = build_scene(step_terrain(h), sun)
    d = math.radians(sun.angular_diameter_deg)
    el = math.radians(el_deg)
    # the step's top edge is the centre of the last high cell row (y = +cell / 2)
    edge_y = 0.125
    far = h / math.tan(el - d / 2)
    near = h / math.tan(el + d / 2)
    want = far - near
    ys = edge_y - np.arange(near - 0.3 * want, far + 0.3 * want, want / 1000.0)
    pts = np.stack([np.zeros_like(ys), ys, np.zeros_like(ys)], -1)
    nrm = np.broadcast_to([0.0, 0.0, 1.0], pts.shape)
    frac = visible_fraction(tscene, tscene.frame.to_scene(pts), nrm, np.ones(ys.size, bool))
    assert frac[0] == 0.0 and frac[-1] == 1.0  # umbra toward the step, lit beyond the tip
    partial = ys[(frac > 0) & (frac < 1)]
    width = partial.max() - partial.min()
    assert width == pytest.approx(want, rel=0.05)
    # the penumbra sits where the geometry puts it
    assert edge_y - partial.max() == pytest.approx(near, rel=0.01)
    # the visible share grows monotonically away from the step
    assert np.all(np.diff(frac) >= -1e-6)


def test_frame_with_disc_sun_has_shadow_fraction_channel(variant, tmp_path):
    import OpenEXR

    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.frame import read_frame, write_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose

    h = 2.0
    sun = Sun(20.0, 0.0, 100.0, distance_au=0.25, disc=True)  # a 2.1 deg disc: wide penumbra
    tscene = build_scene(step_terrain(h, 0.1, 128), sun, Surface(albedo=0.3))
    cam = CameraModel.from_fov(20.0, 48, 48)
    pose = Pose(0.0, -3.5, 20.0)  # looking down on the ground south of the step
    frame = render_frame(tscene, cam, pose, settings=RenderSettings(spp=256, seed=2))
    sf = frame.shadow_fraction
    assert sf is not None and sf.shape == frame.shape
    v = frame.valid
    assert np.nanmin(sf[v]) >= 0 and np.nanmax(sf[v]) <= 1
    pen = v & (sf > 0.05) & (sf < 0.95)
    assert pen.sum() > 50
    # the rendered radiance follows the visible share of the disc: lit = a E sin(el) / pi
    lit = 0.3 * 100.0 * math.sin(math.radians(20.0)) / math.pi
    ratio = frame.radiance[..., 0][pen] / lit
    assert np.abs(ratio - sf[pen]).mean() < 0.05
    assert np.abs(ratio.mean() - sf[pen].mean()) < 0.02
    # binary mask: the disc's centre hidden
    assert (frame.shadow[v] == (sf[v] < 0.5)).mean() > 0.97
    path = write_frame(frame, tmp_path / "disc.exr")
    with OpenEXR.File(str(path), separate_channels=True) as f:
        names = set(f.channels())
    assert "shadow_fraction" in names
    back = read_frame(path)
    assert back == frame
    assert back.metadata["sun"]["disc"] is True


def test_disc_sun_radiometry_and_set_sun(variant):
    """On open ground the disc delivers the same irradiance as the point sun."""
    from landsight.renderers.camera import RenderSettings, render_radiance
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose

    flat = Terrain(np.zeros((16, 16), np.float32), GeoGrid.centered(16, 16, 4.0), name="flat")
    tscene = build_scene(flat, Sun(30.0, 45.0, 200.0, disc=True), Surface(albedo=0.4))
    cam = CameraModel.from_fov(20.0, 8, 8)
    for el in (30.0, 60.0):
        tscene.set_sun(Sun(el, 45.0, 200.0, disc=True))
        img = render_radiance(tscene, cam, Pose(0, 0, 10.0), RenderSettings(spp=64))
        want = 0.4 * 200.0 * math.sin(math.radians(el)) / math.pi
        # each sample sees one disc direction: cos(i) varies by ~R cot(el) about its mean
        np.testing.assert_allclose(img, want, rtol=0.01)
        assert img.mean() == pytest.approx(want, rel=1e-3)
    from landsight.core.errors import InputError

    with pytest.raises(InputError):
        tscene.set_sun(Sun(30.0, 45.0))  # a point sun needs another scene
