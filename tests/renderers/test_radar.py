"""Radar model against a brute-force integration of the antenna pattern over a plane."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose
from landsight.scenes.terrain import Terrain

IDEAL = {"noise_m": 0.0, "range_resolution_m": 0.0}


def _plane_scene(n=64, cell=32.0, slope_x=0.0):
    from landsight.renderers.scene import build_scene

    g = GeoGrid.centered(n, n, cell)
    x, _ = g.meshgrid()
    return build_scene(Terrain((slope_x * x).astype(np.float32), g))


def _brute_force(d_beam, h, bw_deg, factor, thr_rel, n_psi=300, n_phi=360):
    """Power-weighted centroid and leading edge of one beam over the plane z = 0 seen from
    height h, integrating two-way gain * cos(incidence) / R^2 on a dense polar grid."""
    psi_max = 0.5 * factor * np.radians(bw_deg)
    psi = (np.arange(n_psi) + 0.5) / n_psi * psi_max
    phi = (np.arange(n_phi) + 0.5) / n_phi * 2 * np.pi
    pp, ff = np.meshgrid(psi, phi, indexing="ij")
    a = np.cross(d_beam, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(d_beam, a)
    w = (np.cos(pp)[..., None] * d_beam + np.sin(pp)[..., None]
         * (np.cos(ff)[..., None] * a + np.sin(ff)[..., None] * b))
    cos_inc = -w[..., 2]
    r = h / cos_inc
    gain2 = np.exp(-8 * np.log(2) * (pp / np.radians(bw_deg)) ** 2)
    p = gain2 * cos_inc / r**2 * np.sin(pp)  # per d(psi) d(phi)
    centroid = (p * r).sum() / p.sum()
    density = gain2 * cos_inc / r**2          # per solid angle
    leading = r[density >= thr_rel * density.max()].min()
    return centroid, leading


def test_flat_plane_matches_brute_force_integration(variant):
    from landsight.renderers.radar import RadarModel, scan_radar

    h = 1000.0
    ts = _plane_scene()
    cen = scan_radar(ts, Pose(0, 0, h), RadarModel(range_mode="centroid", **IDEAL))
    lead = scan_radar(ts, Pose(0, 0, h), RadarModel(**IDEAL))
    assert cen.valid.all() and lead.valid.all()
    dirs = cen.directions
    for r, c in [(0, 0), (3, 4), (4, 4), (7, 2), (5, 7)]:
        want_c, want_l = _brute_force(dirs[r, c], h, 4.4, 2.0, 0.1)
        assert cen.range_m[r, c] == pytest.approx(want_c, abs=0.02)
        # 1024 sub-rays resolve the threshold crossing to ~0.1 deg: ~1 m at 1 km, 22 deg
        assert lead.range_m[r, c] == pytest.approx(want_l, abs=1.0)
    # the leading edge is nearer than the beam-centre range, the centroid farther
    centre_range = h / -dirs[..., 2]
    assert np.all(lead.range_m < centre_range)
    assert np.all(cen.range_m > centre_range)


def test_tilted_plane_large_scale_slope(variant):
    from landsight.renderers.radar import RadarModel, scan_radar

    slope = 10.0
    ts = _plane_scene(slope_x=np.tan(np.radians(slope)))
    scan = scan_radar(ts, Pose(0, 0, 1000.0), RadarModel(range_mode="centroid", **IDEAL))
    x, y, z = scan.valid_points()
    a = np.column_stack([x, y, np.ones_like(x)])
    (px, py, _), *_ = np.linalg.lstsq(a, z, rcond=None)
    assert np.degrees(np.arctan(np.hypot(px, py))) == pytest.approx(slope, abs=0.1)


def test_range_window(variant):
    from landsight.renderers.radar import RadarModel, scan_radar

    ts = _plane_scene(n=64, cell=512.0)  # 32 km plane
    with pytest.warns(RuntimeWarning, match="no beam returned"):
        low = scan_radar(ts, Pose(0, 0, 50.0), RadarModel(subrays=64))
    assert not low.valid.any()
    with pytest.warns(RuntimeWarning, match="no beam returned"):
        high = scan_radar(ts, Pose(0, 0, 10500.0), RadarModel(subrays=64))
    assert not high.valid.any()
    ok = scan_radar(ts, Pose(0, 0, 5000.0), RadarModel(subrays=64))
    assert ok.valid.all()


def test_seeded_noise(variant):
    from landsight.renderers.radar import RadarModel, scan_radar

    ts = _plane_scene()
    m = RadarModel(subrays=256, range_resolution_m=0.0)
    a = scan_radar(ts, Pose(0, 0, 800.0), m, seed=5)
    b = scan_radar(ts, Pose(0, 0, 800.0), m, seed=5)
    c = scan_radar(ts, Pose(0, 0, 800.0), m, seed=6)
    ideal = scan_radar(ts, Pose(0, 0, 800.0), RadarModel(subrays=256, **IDEAL))
    np.testing.assert_array_equal(a.range_m, b.range_m)
    assert not np.array_equal(a.range_m, c.range_m)
    # default sigma 0.5 m: 64 beams stay within 5 sigma of the noise-free ranges
    assert np.all(np.abs(a.range_m - ideal.range_m) < 2.5)
    assert np.std(a.range_m - ideal.range_m) > 0.2


@pytest.mark.parametrize("bad", [
    {"beamwidth_deg": 0.0}, {"rows": 0}, {"subrays": 0}, {"threshold_db": 3.0},
    {"range_mode": "peak"}, {"footprint_factor": 0.0}, {"min_range_m": -1.0},
])
def test_bad_model_raises_input_error(bad):
    from landsight.renderers.radar import RadarModel

    with pytest.raises(InputError) as err:
        RadarModel(**bad)
    assert err.value.field in bad


def test_defaults_follow_method_table_ii():
    from landsight.renderers.radar import RadarModel

    m = RadarModel()
    assert (m.rows, m.cols, m.beamwidth_deg) == (8, 8, 4.4)
    assert (m.min_range_m, m.max_range_m) == (100.0, 10000.0)
    assert m.field_of_view_deg == pytest.approx((35.2, 35.2))
    # half-power beamwidth: one-way gain 1/2 at half the beamwidth, two-way 1/4
    assert m.two_way_gain(np.radians(2.2)) == pytest.approx(0.25)
