"""Landing-site selection against a brute-force search on hand-built maps."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.fusion.site import NoSiteError, select_site, select_site_paper
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid


def brute_force(h, unknown, b, grid, tx, ty, footprint, min_b, max_divert, thr, step):
    """Every cell, every footprint cell, explicit loops; ranking of the site.py docstring."""
    rows, cols = h.shape
    cs = grid.cell_size_m
    radius = footprint / 2
    best = []
    for r in range(rows):
        for c in range(cols):
            hmin, bmin = math.inf, math.inf
            k = int(radius / cs) + 1
            for dr in range(-k, k + 1):
                for dc in range(-k, k + 1):
                    if math.hypot(dr, dc) * cs > radius + 1e-9:
                        continue
                    rr, cc = r + dr, c + dc
                    if not (0 <= rr < rows and 0 <= cc < cols) or unknown[rr, cc]:
                        hmin, bmin = -1.0, min(bmin, 0.0)
                        continue
                    hmin, bmin = min(hmin, h[rr, cc]), min(bmin, b[rr, cc])
            x = grid.origin_x_m + (c + 0.5) * cs
            y = grid.origin_y_m - (r + 0.5) * cs
            d = math.hypot(x - tx, y - ty)
            if hmin < (thr if thr is not None else 0.0) or bmin < min_b - 1e-7:
                continue
            if max_divert is not None and d > max_divert:
                continue
            # with a threshold every qualifying cell is one class; the paper's rule (no
            # threshold) ranks by the class of the crossovers of the output triangles
            cls = 0 if thr is not None else sum(hmin >= e for e in (42.5, 127.5, 212.5))
            level = math.floor(bmin / step + 0.5) if step > 0 else bmin  # nearest level
            best.append((-cls, -level, d, r, c))
    best.sort()
    return best


def _random_map(seed, rows=14, cols=17, cs=0.5):
    rng = np.random.default_rng(seed)
    grid = GeoGrid(100.0, 50.0, cs, rows, cols)
    h = rng.choice([0.0, 85.0, 170.0, 230.0, 255.0], size=(rows, cols),
                   p=[0.1, 0.1, 0.2, 0.3, 0.3])
    unknown = rng.random((rows, cols)) < 0.08
    b = rng.choice([0.2, 0.5, 0.9, 1.0], size=(rows, cols))
    return grid, h, unknown, b


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("footprint", [0.0, 1.0, 1.6])
def test_matches_brute_force(seed, footprint):
    grid, h, unknown, b = _random_map(seed)
    hm = HazardMap(h, unknown, grid)
    b = np.where(unknown, 0.0, b)
    tx, ty = 104.3, 46.1
    ref = brute_force(h, unknown, b, grid, tx, ty, footprint, 0.4, None, 200.0, 0.05)
    site = select_site(hm, b, tx, ty, footprint_m=footprint, min_certainty=0.4)
    if not ref:
        with pytest.raises(NoSiteError):
            select_site(hm, b, tx, ty, footprint_m=footprint, min_certainty=0.4, strict=True)
        # not strict: the best reachable known footprint, by the paper's ranking
        ref = brute_force(h, unknown, b, grid, tx, ty, footprint, 0.0, None, None, 0.05)
        assert not site.meets_threshold and site.shortfall.startswith("all_")
    else:
        assert site.meets_threshold and site.shortfall is None
        assert site.hazard_min >= 200.0
    _, _, d, r, c = ref[0]
    assert (site.row, site.col) == (r, c)
    assert site.divert_m == pytest.approx(d)
    assert site.x_m == pytest.approx(100.0 + (c + 0.5) * 0.5)
    assert site.y_m == pytest.approx(50.0 - (r + 0.5) * 0.5)
    assert site.hazard == h[r, c] and site.certainty == pytest.approx(b[r, c])


def test_paper_rule_matches_brute_force():
    grid, h, unknown, b = _random_map(7)
    b = np.where(unknown, 0.0, b)
    ref = brute_force(h, unknown, b, grid, 101.0, 49.0, 0.0, 0.0, None, None, 0.0)
    site = select_site_paper(HazardMap(h, unknown, grid), b, 101.0, 49.0)
    assert (site.row, site.col) == ref[0][3:]


def test_footprint_disc_excludes_unknown_and_hazards_nearby():
    grid = GeoGrid(0.0, 11.0, 1.0, 11, 11)
    h = np.full((11, 11), 255.0)
    unknown = np.zeros((11, 11), bool)
    h[5, 5] = 0.0  # a rock at the target
    unknown[5, 8] = True
    hm = HazardMap(h, unknown, grid)
    # Target at the rock (5.5, 5.5). With a 3 m disc (radius 1.5 m: the 8-neighbours and
    # the 4 cells two steps away are out) the nearest safe disc centre avoids the rock by
    # > 1.5 m, the UNKNOWN cell too, and the map edge.
    site = select_site(hm, None, 5.5, 5.5, footprint_m=3.0, n_alternatives=0)
    r, c = site.row, site.col
    assert math.hypot(r - 5, c - 5) > 1.5 and math.hypot(r - 5, c - 8) > 1.5
    assert 1 <= r <= 9 and 1 <= c <= 9
    assert site.divert_m == pytest.approx(2.0)  # (3, 5): the first in row-major order
    assert (r, c) == (3, 5)
    # Paper's cell rule: a neighbour of the rock is fine.
    assert select_site_paper(hm, None, 5.5, 5.5).divert_m == pytest.approx(1.0)


def test_alternatives_are_separated_and_ranked():
    grid = GeoGrid(0.0, 20.0, 1.0, 20, 20)
    hm = HazardMap(np.full((20, 20), 255.0), np.zeros((20, 20), bool), grid)
    site = select_site(hm, None, 10.0, 10.0, footprint_m=4.0, n_alternatives=3)
    pts = [(site.x_m, site.y_m)] + [(a.x_m, a.y_m) for a in site.alternatives]
    assert len(site.alternatives) == 3
    for i in range(len(pts)):
        for j in range(i):
            assert math.dist(pts[i], pts[j]) >= 4.0
    dists = [site.divert_m] + [a.divert_m for a in site.alternatives]
    assert dists == sorted(dists)
    assert site.to_dict()["x"] == site.x_m and len(site.to_dict()["alternatives"]) == 3


def test_certainty_ranks_before_distance():
    grid = GeoGrid(0.0, 1.0, 1.0, 1, 5)
    hm = HazardMap(np.full((1, 5), 255.0), np.zeros((1, 5), bool), grid)
    b = np.array([[0.5, 0.5, 0.5, 0.5, 0.9]])
    assert select_site(hm, b, 0.5, 0.5, footprint_m=0.0).col == 4
    # Within one certainty step, distance decides.
    b = np.array([[0.5, 0.5, 0.5, 0.5, 0.52]])
    assert select_site(hm, b, 0.5, 0.5, footprint_m=0.0, certainty_step=0.1).col == 0
    assert select_site(hm, b, 0.5, 0.5, footprint_m=0.0, certainty_step=0.0).col == 4


def test_no_site_reasons():
    grid = GeoGrid(0.0, 4.0, 1.0, 4, 4)
    risky = HazardMap(np.full((4, 4), 170.0), np.zeros((4, 4), bool), grid)
    with pytest.raises(NoSiteError) as e:
        select_site(risky, None, 2.0, 2.0, footprint_m=0.0, strict=True)
    assert e.value.reason == "all_unsafe"
    safe = HazardMap(np.full((4, 4), 255.0), np.zeros((4, 4), bool), grid)
    with pytest.raises(NoSiteError) as e:
        select_site(safe, np.full((4, 4), 0.3), 2.0, 2.0, footprint_m=0.0, min_certainty=0.5,
                    strict=True)
    assert e.value.reason == "all_uncertain"
    with pytest.raises(NoSiteError) as e:
        select_site(safe, None, 50.0, 2.0, footprint_m=0.0, max_divert_m=10.0, strict=True)
    assert e.value.reason == "none_within_divert"
    assert e.value.details["nearest_m"] == pytest.approx(math.hypot(50.0 - 3.5, 0.5))
    with pytest.raises(NoSiteError) as e:
        select_site(HazardMap(np.zeros((4, 4)), np.ones((4, 4), bool), grid), None, 0.0, 0.0)
    assert e.value.reason == "all_unknown"
    # A 6 m disc never fits in a 4 m map: the edge counts as unsafe.
    with pytest.raises(NoSiteError) as e:
        select_site(safe, None, 2.0, 2.0, footprint_m=6.0, strict=True)
    assert e.value.reason == "all_unsafe" and e.value.details["footprint_m"] == 6.0
    with pytest.raises(InputError):
        select_site(safe, None, 2.0, 2.0, min_certainty=1.5)


def test_no_site_error_dict_keys_are_its_attributes():
    grid = GeoGrid(0.0, 4.0, 1.0, 4, 4)
    safe = HazardMap(np.full((4, 4), 255.0), np.zeros((4, 4), bool), grid)
    with pytest.raises(NoSiteError) as e:
        select_site(safe, np.full((4, 4), 0.3), 2.0, 2.0, footprint_m=0.0, min_certainty=0.5,
                    strict=True)
    d = e.value.to_dict()
    assert d["reason"] == e.value.reason == "all_uncertain"
    assert d["message"] == e.value.message and d["message"].startswith("16 safe footprints")
    assert d == {"reason": e.value.reason, "message": e.value.message, **e.value.details}
    assert d["n_safe"] == 16 and d["min_certainty"] == 0.5
    json.dumps(d)  # the CLI prints it as one JSON line
    # a detail never hides the attributes
    clash = NoSiteError("all_unknown", "nothing known", {"reason": "x", "message": "y", "n": 1})
    assert clash.to_dict() == {"reason": "all_unknown", "message": "nothing known", "n": 1}


def test_best_reachable_site_when_none_qualifies():
    grid = GeoGrid(0.0, 4.0, 1.0, 4, 4)
    h = np.full((4, 4), 170.0)
    h[0, 3] = 120.0
    risky = HazardMap(h, np.zeros((4, 4), bool), grid)
    site = select_site(risky, None, 3.5, 3.5, footprint_m=0.0)
    # the paper's ranking: the best class (RISKY) first, then the nearest: (0, 2), not the
    # nearer VERY-RISKY (0, 3)
    assert (site.row, site.col) == (0, 2) and site.hazard_class == "RISKY"
    assert not site.meets_threshold and site.shortfall.startswith("all_unsafe: ")
    assert site.to_dict()["meets_threshold"] is False
    safe = HazardMap(np.full((4, 4), 255.0), np.zeros((4, 4), bool), grid)
    uncertain = select_site(safe, np.full((4, 4), 0.3), 2.0, 2.0, footprint_m=0.0,
                            min_certainty=0.5)
    assert not uncertain.meets_threshold and uncertain.shortfall.startswith("all_uncertain")
    # nothing known within the divert distance is not reachable: still no site
    with pytest.raises(NoSiteError) as e:
        select_site(safe, None, 50.0, 2.0, footprint_m=0.0, max_divert_m=10.0)
    assert e.value.reason == "none_within_divert"
    ok = select_site(safe, None, 2.0, 2.0, footprint_m=0.0)
    assert ok.meets_threshold and ok.shortfall is None


def test_no_knife_edge_at_the_threshold():
    """Cells every sensor calls fully SAFE clear the default threshold in both eq. 5 forms
    by the stated margin, and 1e-4 changes to H and B choose the same site."""
    from landsight.fusion.fuse import fuse_hazard
    from landsight.hazard.classes import SITE_MARGIN, SITE_THRESHOLD, fully_safe_fused_values

    t_safe = (170.0 + 255.0 + 255.0) / 3.0
    for form in ("literal", "general"):
        h, _ = fuse_hazard([np.full((6, 6), t_safe)] * 2, [np.zeros((6, 6), bool)] * 2,
                           [np.ones((6, 6)), np.full((6, 6), 0.5)], form=form)
        assert float(h.min()) == pytest.approx(fully_safe_fused_values()[form], abs=1e-3)
        assert float(h.min()) >= SITE_THRESHOLD + SITE_MARGIN - 1e-3
    rng = np.random.default_rng(5)
    h = rng.choice([212.5, 255.0, 170.0], size=(30, 30))
    b = rng.choice([0.5, 1.0, 0.75], size=(30, 30))
    g = GeoGrid(0.0, 30.0, 1.0, 30, 30)
    base = select_site(HazardMap(h, np.zeros(h.shape, bool), g), b, 12.3, 17.8,
                       footprint_m=2.0)
    for sign in (-1.0, 1.0):
        for _ in range(3):
            dh = sign * 1e-4 * rng.random(h.shape)
            db = sign * 1e-4 * rng.random(h.shape)
            moved = select_site(HazardMap(np.clip(h + dh, 0, 255), np.zeros(h.shape, bool), g),
                                np.clip(b + db, 0, 1), 12.3, 17.8, footprint_m=2.0)
            assert (moved.row, moved.col) == (base.row, base.col)
