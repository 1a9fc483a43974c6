"""Lander-contact evaluation against a brute force written separately and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.hazard.contact import lander_contact
from landsight.hazard.contact_geometry import contact_geometry, disc_offsets
from landsight.hazard.lander import LanderSpec
from tests.hazard.contact_reference import reference_contact

# --- against the brute force --------------------------------------------------------------

LANDERS = {
    "4 pads, yaw unknown": LanderSpec(footprint_m=1.6, pad_diameter_m=0.4, yaw_samples=5),
    "3 pads, yaw unknown": LanderSpec(footprint_m=1.6, pad_count=3, pad_diameter_m=0.3,
                                      yaw_samples=4),
    "5 pads, fixed yaw": LanderSpec(footprint_m=1.8, pad_count=5, pad_diameter_m=0.4,
                                    yaw_deg=17.0),
    "4 pads, uneven angles": LanderSpec(footprint_m=1.6, pad_count=4, pad_diameter_m=0.3,
                                        pad_angles_deg=(0.0, 80.0, 190.0, 270.0),
                                        yaw_samples=3),
}


def _random_terrain(seed: int, shape=(22, 24)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = np.cumsum(np.cumsum(rng.normal(0, 0.05, shape), 0), 1) * 0.3
    rocks = (rng.random(shape) < 0.04) * rng.uniform(0.1, 0.6, shape)
    return 1734.0 + base + rocks  # an absolute elevation: relative heights must keep digits


@pytest.mark.parametrize("name", list(LANDERS))
@pytest.mark.parametrize("seed", [0, 1])
def test_matches_brute_force(name, seed):
    lander = LANDERS[name]
    z = _random_terrain(seed)
    unknown = np.zeros(z.shape, bool)
    if seed == 1:
        unknown[11, 9] = True  # a hole: every lander over it is UNKNOWN
    fast = lander_contact(z, 0.2, lander, unknown=unknown)
    tilt, prot, unk = reference_contact(z, 0.2, lander, unknown=unknown)
    np.testing.assert_array_equal(fast.unknown, unk)
    assert (~unk).sum() > 20  # the comparison covers real cells
    np.testing.assert_allclose(fast.tilt_deg[~unk], tilt[~unk], rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.protrusion_m[~unk], prot[~unk], rtol=0, atol=1e-9)
    assert np.isnan(fast.tilt_deg[unk]).all() and not fast.safe[unk].any()


# --- closed forms ---------------------------------------------------------------------------


def _grid_xy(rows, cols, s):
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    return j * s, -i * s


@pytest.mark.parametrize("slope_deg,direction_deg", [(4.0, 0.0), (9.0, 33.0), (12.0, 250.0)])
def test_tilted_plane_tilt_is_its_slope(slope_deg, direction_deg):
    lander = LanderSpec(footprint_m=3.4, pad_diameter_m=0.5, obstacle_limit_m=0.39,
                        slope_limit_deg=10.0)
    x, y = _grid_xy(48, 50, 0.1)
    d = math.radians(direction_deg)
    z = 250.0 + math.tan(math.radians(slope_deg)) * (math.cos(d) * x + math.sin(d) * y)
    m = lander_contact(z, 0.1, lander)
    k = ~m.unknown
    assert k.sum() > 100
    np.testing.assert_allclose(m.tilt_deg[k], slope_deg, atol=1e-9)
    np.testing.assert_allclose(m.protrusion_m[k], 0.0, atol=1e-9)
    assert m.safe[k].all() == (slope_deg <= 10.0) and m.safe[k].any() == (slope_deg <= 10.0)


def test_thin_rock_unsafe_exactly_under_the_plate():
    # pads on cell centres (fixed yaw, radii multiples of the cell): the plate disc is the
    # set of centres within 1.6 m, and no pad disc reaches past it
    s = 0.2
    lander = LanderSpec(footprint_m=3.2, pad_diameter_m=0.8, yaw_deg=0.0,
                        obstacle_limit_m=0.39, slope_limit_deg=10.0)
    z = np.zeros((41, 41))
    z[20, 20] = 0.5  # one cell: a rock far thinner than a pad
    m = lander_contact(z, s, lander)
    ii, jj = np.meshgrid(np.arange(41), np.arange(41), indexing="ij")
    dist_m = np.hypot(ii - 20, jj - 20) * s
    under = dist_m <= 1.6 + 1e-9
    known = ~m.unknown
    np.testing.assert_array_equal(m.safe[known], ~under[known])
    # away from the pads the lander sits level and the rock stands its full height
    pads = [(0, 6), (-6, 0), (0, -6), (6, 0)]  # pad centres: 1.2 m = 6 cells out
    near_pad = np.zeros_like(under)
    for di, dj in pads:
        near_pad |= np.hypot(ii - 20 + di, jj - 20 + dj) * s <= 0.4 + 1e-9
    inner = under & ~near_pad & known
    assert inner.sum() > 50
    np.testing.assert_allclose(m.protrusion_m[inner], 0.5, atol=1e-12)
    np.testing.assert_allclose(m.tilt_deg[inner], 0.0, atol=1e-12)


def test_thin_rock_with_unknown_yaw():
    s = 0.1
    lander = LanderSpec(footprint_m=3.4, pad_diameter_m=0.5, obstacle_limit_m=0.39,
                        slope_limit_deg=10.0)
    z = np.zeros((61, 61))
    z[30, 30] = 0.6
    m = lander_contact(z, s, lander)
    ii, jj = np.meshgrid(np.arange(61), np.arange(61), indexing="ij")
    dist_m = np.hypot(ii - 30, jj - 30) * s
    known = ~m.unknown
    # every heading but those with a pad on the rock leaves the rock under the belly
    assert not m.safe[known & (dist_m <= 1.7 - s)].any()
    assert m.safe[known & (dist_m > 1.7 + s)].all()
    np.testing.assert_allclose(m.protrusion_m[known & (dist_m <= 1.7 - s)], 0.6, atol=1e-12)


def test_rock_under_one_pad_tilts_by_height_over_pad_spacing():
    s = 0.1
    lander = LanderSpec(footprint_m=3.0, pad_diameter_m=0.6, yaw_deg=0.0)
    z = np.zeros((41, 41))
    height = 0.3
    z[20, 32] = height  # under the east pad (1.2 m = 12 cells east of the centre cell)
    m = lander_contact(z, s, lander)
    spacing = math.sqrt(2.0) * 1.2  # between neighbouring pads
    assert m.tilt_deg[20, 20] == pytest.approx(math.degrees(math.atan(height / spacing)),
                                               abs=1e-12)
    # resting on the east pad, the higher diagonal, and the north (or south) pad: the plane
    # z = H/2.4 (x - y) + H/2 (or its mirror) dips below the flat ground at the far rim
    di, dj = disc_offsets(1.5 / s)
    x, y = dj * s, -di * s
    rim_depth = np.max(-(height / 2.4 * (x - y) + height / 2))
    assert rim_depth > 0.1
    assert m.protrusion_m[20, 20] == pytest.approx(rim_depth, abs=1e-12)


def test_crater_rim_under_the_belly():
    # an axisymmetric rim of height 0.45 m at 0.6 m from the centre; pads stand on flat
    # ground outside it (1.2 m out), so the lander is level and the rim protrudes fully
    s = 0.05
    lander = LanderSpec(footprint_m=3.0, pad_diameter_m=0.5, yaw_samples=8,
                        obstacle_limit_m=0.39)
    n = 81
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    rho = np.hypot(ii - 40, jj - 40) * s
    rim = np.where(np.abs(rho - 0.6) < 0.25, 0.45 * np.cos(np.pi * (rho - 0.6) / 0.5) ** 2, 0.0)
    z = rim - np.where(rho < 0.6, 0.3 * (1 - (rho / 0.6) ** 2), 0.0)  # a bowl inside
    m = lander_contact(z, s, lander)
    assert m.tilt_deg[40, 40] == pytest.approx(0.0, abs=1e-12)
    plate = rho <= 1.5 + 1e-9
    assert m.protrusion_m[40, 40] == pytest.approx(z[plate].max(), abs=1e-12)
    assert not m.safe[40, 40]


def test_far_bad_value_changes_nothing_near():
    rng = np.random.default_rng(4)
    z = rng.normal(0, 0.05, (40, 40)) + 12.0
    lander = LanderSpec(footprint_m=1.6, pad_diameter_m=0.4)
    a = lander_contact(z, 0.2, lander)
    z2 = z.copy()
    z2[0, 0] = -3.4028235e38
    b = lander_contact(z2, 0.2, lander)
    near = np.zeros(z.shape, bool)
    near[10:, 10:] = True
    np.testing.assert_array_equal(a.tilt_deg[near], b.tilt_deg[near])
    np.testing.assert_array_equal(a.protrusion_m[near], b.protrusion_m[near])


# --- yaw sampling -----------------------------------------------------------------------


@pytest.mark.parametrize("kind,cell_size_m", [("default", 0.1), ("rockfield", 0.1),
                                               ("craters", 0.2), ("rockfield", 0.2)])
def test_yaw_sampling_converged(kind, cell_size_m):
    """Doubling the default heading samples changes at most 0.5 % of the verdicts."""
    from landsight.hazard.truth import surface_with_rock_peaks
    from landsight.scenes.procedural import generate

    terrain = generate(kind, seed=2, size_cells=int(32 / cell_size_m),
                       cell_size_m=cell_size_m)
    z = surface_with_rock_peaks(terrain)
    base = LanderSpec(footprint_m=3.4, pad_diameter_m=0.5, obstacle_limit_m=0.39,
                      slope_limit_deg=10.0)
    n = base.yaw_count(cell_size_m)
    assert n == math.ceil(math.radians(90) * 1.45 / (0.5 * cell_size_m))  # 46 or 23
    fine = LanderSpec(footprint_m=3.4, pad_diameter_m=0.5, obstacle_limit_m=0.39,
                      slope_limit_deg=10.0, yaw_samples=2 * n)
    a, b = lander_contact(z, cell_size_m, base), lander_contact(z, cell_size_m, fine)
    known = ~a.unknown
    changed = (a.safe != b.safe)[known].mean()
    assert changed <= 0.005, f"{changed:.2%} of the cells changed"
    assert 0.02 < a.safe[known].mean() < 0.98  # a terrain with both verdicts


# --- geometry and input checks ---------------------------------------------------------------


def test_disc_offsets_and_geometry():
    di, dj = disc_offsets(0.0)
    assert di.tolist() == [0] and dj.tolist() == [0]
    di, dj = disc_offsets(1.0)
    assert sorted(zip(di.tolist(), dj.tolist(), strict=True)) == [
        (-1, 0), (0, -1), (0, 0), (0, 1), (1, 0)]
    geo = contact_geometry(LanderSpec(footprint_m=3.4, pad_diameter_m=0.5, yaw_samples=16), 0.1)
    assert len(geo.yaws_deg) == 16 and geo.yaws_deg[1] == pytest.approx(90 / 16)
    # four pads: the centre lies on both diagonals at yaw 0, so all four triples hold it
    assert geo.n_triples[0] == 4
    assert geo.pad_dj[0].tolist() == [14, 0, -14, 0] and geo.pad_di[0].tolist() == [0, -14, 0, 14]


def test_too_coarse_grid_is_an_input_error():
    with pytest.raises(InputError, match="too coarse"):
        contact_geometry(LanderSpec(footprint_m=1.0, pad_diameter_m=0.2), 2.0)
    with pytest.raises(InputError, match="cell_size_m"):
        lander_contact(np.zeros((5, 5)), 0.0)
    with pytest.raises(InputError, match="unknown"):
        lander_contact(np.zeros((5, 5)), 0.1, unknown=np.zeros((4, 4), bool))


def test_a_map_smaller_than_the_lander_is_all_unknown():
    """No cell of a map narrower than the lander's reach can hold it: UNKNOWN, not a crash."""
    for shape in ((2, 2), (8, 8), (200, 3)):
        cm = lander_contact(np.zeros(shape), 0.2, LanderSpec())
        assert cm.unknown.all() and not cm.safe.any()
        assert np.isnan(cm.tilt_deg).all() and np.isnan(cm.protrusion_m).all()
