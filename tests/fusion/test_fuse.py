"""F-hazard (eq. 5/6) and certainty (eq. 7) on small grids worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.fusion.fuse import fuse_hazard, fuse_maps, fused_certainty
from landsight.hazard.maps import UNKNOWN_BGR, HazardMap
from landsight.scenes.grid import GeoGrid

# Peaks and areas of the docs/method.md section 2 triangles, written out by hand.
P = {"UNSAFE": 0.0, "VERY-RISKY": 85.0, "RISKY": 170.0, "SAFE": 255.0}
A = {"UNSAFE": 42.5, "VERY-RISKY": 85.0, "RISKY": 85.0, "SAFE": 42.5}

# Four cells, three sensors (camera C, lidar L, radar R):
#   cell 0: C = 255 (SAFE), L = 170 (RISKY), R = 85 (VERY-RISKY), all at full degree
#   cell 1: C = 200 (RISKY 55/85, SAFE 30/85), L UNKNOWN, R = 20 (UNSAFE 65/85, VR 20/85)
#   cell 2: no sensor saw it
#   cell 3: only C = 42.5 (UNSAFE 0.5 = VERY-RISKY 0.5: a tie)
H_C = np.array([[255.0, 200.0, 0.0, 42.5]])
H_L = np.array([[170.0, 0.0, 0.0, 0.0]])
H_R = np.array([[85.0, 20.0, 0.0, 0.0]])
U_C = np.array([[False, False, True, False]])
U_L = np.array([[False, True, True, True]])
U_R = np.array([[False, False, True, True]])
BETA_C, BETA_L, BETA_R = 1.0, 0.5, 0.1


def eq6(terms):
    """H = (bC pC AC + bL pL AL + bR pR AR) / (bC AC + bL AL + bR AR), literally."""
    num = sum(b * p * a for b, p, a in terms)
    den = sum(b * a for b, _, a in terms)
    return num / den


def test_literal_form_matches_eq6_by_hand():
    h, unknown = fuse_hazard([H_C, H_L, H_R], [U_C, U_L, U_R], [BETA_C, BETA_L, BETA_R],
                             form="literal")
    cell0 = eq6([(BETA_C, P["SAFE"], A["SAFE"]), (BETA_L, P["RISKY"], A["RISKY"]),
                 (BETA_R, P["VERY-RISKY"], A["VERY-RISKY"])])
    assert cell0 == pytest.approx(18785.0 / 93.5)
    # Lidar UNKNOWN: beta_L = 0, its term drops out; C is RISKY, R is UNSAFE (largest degree).
    cell1 = eq6([(BETA_C, P["RISKY"], A["RISKY"]), (0.0, 0.0, 0.0),
                 (BETA_R, P["UNSAFE"], A["UNSAFE"])])
    assert cell1 == pytest.approx(14450.0 / 89.25)
    np.testing.assert_allclose(h[0, :2], [cell0, cell1], rtol=1e-6)
    assert unknown.tolist() == [[False, False, True, False]]
    assert h[0, 2] == 0.0
    # The tie at 42.5 goes to the less safe set: UNSAFE, peak 0.
    assert h[0, 3] == 0.0


def test_general_form_blends_every_activated_set():
    h, unknown = fuse_hazard([H_C, H_L, H_R], [U_C, U_L, U_R], [BETA_C, BETA_L, BETA_R],
                             form="general")
    # Cell 1, by hand: C activates RISKY (55/85) and SAFE (30/85); R UNSAFE (65/85), VR (20/85).
    num_c = 55 / 85 * P["RISKY"] * A["RISKY"] + 30 / 85 * P["SAFE"] * A["SAFE"]  # 13175
    den_c = 55 / 85 * A["RISKY"] + 30 / 85 * A["SAFE"]  # 70
    num_r = 65 / 85 * P["UNSAFE"] * A["UNSAFE"] + 20 / 85 * P["VERY-RISKY"] * A["VERY-RISKY"]
    den_r = 65 / 85 * A["UNSAFE"] + 20 / 85 * A["VERY-RISKY"]  # 52.5
    cell1 = (BETA_C * num_c + BETA_R * num_r) / (BETA_C * den_c + BETA_R * den_r)
    assert cell1 == pytest.approx(13345.0 / 75.25)
    assert h[0, 1] == pytest.approx(cell1, rel=1e-6)
    # Exact peaks activate one set each: the general form equals the literal one.
    assert h[0, 0] == pytest.approx(18785.0 / 93.5, rel=1e-6)
    # Tie at 42.5 blends UNSAFE and VERY-RISKY equally: (0.5*0*42.5 + 0.5*85*85)/(0.5*42.5+0.5*85)
    assert h[0, 3] == pytest.approx((0.5 * 85 * 85) / (0.5 * 42.5 + 0.5 * 85), rel=1e-6)
    assert unknown[0, 2]


def test_certainty_eq7_with_unknown_cell_rule():
    b = fused_certainty([np.full((1, 4), BETA_C), np.full((1, 4), BETA_L),
                         np.full((1, 4), BETA_R)], [U_C, U_L, U_R])
    np.testing.assert_allclose(b[0], [(1 + 0.5 + 0.1) / 3, (1 + 0.1) / 3, 0.0, 1 / 3],
                               rtol=1e-6)
    # n counts the on-board sensors, not the maps given.
    assert fused_certainty([np.ones(1)], n=4)[0] == pytest.approx(0.25)


def test_zero_certainty_but_seen_keeps_value_with_b_zero():
    h, unknown = fuse_hazard([np.array([170.0]), np.array([255.0])],
                             [np.array([False]), np.array([False])], [0.0, 0.0])
    # Equal weights: (170*85 + 255*42.5) / (85 + 42.5)
    assert h[0] == pytest.approx((170 * 85 + 255 * 42.5) / 127.5, rel=1e-6)
    assert not unknown[0]


def _maps():
    grid = GeoGrid(0.0, 4.0, 1.0, 1, 4)
    return [HazardMap(v, u, grid, sensor=s) for v, u, s in
            ((H_C, U_C, "camera"), (H_L, U_L, "lidar"), (H_R, U_R, "radar"))]


def test_fused_map_and_its_preview():
    fm = fuse_maps(_maps(), [BETA_C, BETA_L, BETA_R])
    assert fm.hazard.sensor == "fused"
    assert fm.sensors == ("camera", "lidar", "radar")
    assert len(fm.betas) == 3 and fm.betas[1][0, 1] == 0.0  # UNKNOWN -> beta 0
    img = fm.preview()
    # two panels (H, then B) of 4 columns with a white gap of 2 between
    assert img.dtype == np.uint8 and img.shape == (1, 10, 3)
    h = np.clip(fm.hazard.value, 0, 255).astype(np.uint8)[0]
    b = np.clip(fm.certainty * 255.0 + 0.5, 0, 255).astype(np.uint8)[0]
    for panel, gray in ((img[0, :4], h), (img[0, 6:], b)):
        assert panel[2].tolist() == list(UNKNOWN_BGR)  # cell 2: no sensor saw it
        assert all(panel[c].tolist() == [gray[c]] * 3 for c in (0, 1, 3))
    assert (img[0, 4:6] == 255).all()


def test_fuse_maps_rejects_unaligned_and_bad_beta():
    m = _maps()
    other = HazardMap(H_C, U_C, GeoGrid(1.0, 4.0, 1.0, 1, 4))
    with pytest.raises(InputError):
        fuse_maps([m[0], other], [1.0, 1.0])
    with pytest.raises(InputError):
        fuse_maps(m, [1.0, 1.5, 0.1])
