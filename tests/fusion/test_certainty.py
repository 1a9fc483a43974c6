"""Certainty rule sets (paper section II-E) and the sun-aware camera rule set."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.fusion.certainty import (
    available_rule_sets,
    certainty_factor,
    certainty_inputs,
    load_certainty_rules,
    local_incidence_deg,
    rule_set_name,
)

# Output sets of fusion/rules/*.toml, by hand: peaks and areas of the triangles
# LOW (0, 0.1, 0.5), MEDIUM (0.1, 0.5, 0.9), HIGH (0.5, 1, 1).
PEAK = {"LOW": 0.1, "MEDIUM": 0.5, "HIGH": 1.0}
AREA = {"LOW": 0.25, "MEDIUM": 0.4, "HIGH": 0.25}
TABLE = {"camera": ("HIGH", "MEDIUM", "LOW"), "lidar": ("MEDIUM", "HIGH", "MEDIUM"),
         "radar": ("LOW", "MEDIUM", "HIGH")}


def weighted(strengths: dict) -> float:
    """Peak/area weighted average sum w A p / sum w A, written out."""
    num = sum(w * AREA[s] * PEAK[s] for s, w in strengths.items())
    den = sum(w * AREA[s] for s, w in strengths.items())
    return num / den


def distance_degrees(h: float) -> tuple[float, float, float]:
    """NEAR / DISTANT / FAR degrees of the TOML sets, by hand (300/1000/1500/5000 m)."""
    near = float(np.clip((1000 - h) / 700, 0, 1))
    distant = float(min(np.clip((h - 300) / 700, 0, 1), np.clip((5000 - h) / 3500, 0, 1)))
    far = float(np.clip((h - 1500) / 3500, 0, 1))
    return near, distant, far


@pytest.mark.parametrize("sensor", ["camera", "lidar", "radar"])
@pytest.mark.parametrize("altitude", [100.0, 650.0, 1200.0, 3000.0, 8000.0])
def test_paper_table_rules(sensor, altitude):
    rules = load_certainty_rules(sensor)
    degrees = distance_degrees(altitude)
    strengths: dict = {}
    for d, out in zip(degrees, TABLE[sensor], strict=True):
        strengths[out] = max(strengths.get(out, 0.0), d)
    expect = weighted({k: v for k, v in strengths.items() if v > 0})
    beta = certainty_factor(rules, {"altitude_m": altitude}, shape=(2, 3))
    assert beta.shape == (2, 3)
    np.testing.assert_allclose(beta, expect, rtol=1e-6)


def test_paper_rules_ordering_at_extremes():
    near = {s: float(certainty_factor(load_certainty_rules(s), {"altitude_m": 50.0},
                                      shape=(1,))[0]) for s in TABLE}
    far = {s: float(certainty_factor(load_certainty_rules(s), {"altitude_m": 9000.0},
                                     shape=(1,))[0]) for s in TABLE}
    assert near == pytest.approx({"camera": 1.0, "lidar": 0.5, "radar": 0.1})
    assert far == pytest.approx({"camera": 0.1, "lidar": 0.5, "radar": 1.0})


def test_unknown_cell_rule_sets_beta_to_zero():
    unknown = np.array([[True, False], [False, True]])
    beta = certainty_factor(load_certainty_rules("lidar"), {"altitude_m": 1200.0}, unknown)
    assert beta.tolist() == [[0.0, 1.0], [1.0, 0.0]]


def test_sun_aware_equals_paper_under_high_sun_on_flat_ground():
    paper = load_certainty_rules("camera")
    sun = load_certainty_rules(rule_set_name("camera", "sun-aware"))
    for h in (100.0, 650.0, 3000.0):
        ins = certainty_inputs(sun, h, {"sun_elevation_deg": 45.0})
        assert ins["incidence_deg"] == pytest.approx(45.0)  # flat ground: 90 - elevation
        assert certainty_factor(sun, ins, shape=(1,))[0] == pytest.approx(
            certainty_factor(paper, {"altitude_m": h}, shape=(1,))[0], rel=1e-6)


def test_sun_aware_falls_at_low_sun_and_facing_away():
    sun = load_certainty_rules("camera_sun")
    near = 100.0
    # Sun at 5 deg: only "low_sun -> LOW" fires (and flat-ground incidence 85 -> AWAY too).
    low = certainty_factor(sun, certainty_inputs(sun, near, {"sun_elevation_deg": 5.0}),
                           shape=(1,))[0]
    assert low == pytest.approx(PEAK["LOW"])
    # Sun at 20 deg: SUN HIGH 0.5, LOW 0.5; flat incidence 70 -> FACING 0.6, AWAY 0.4.
    mid = certainty_factor(sun, certainty_inputs(sun, near, {"sun_elevation_deg": 20.0}),
                           shape=(1,))[0]
    assert mid == pytest.approx(weighted({"HIGH": 0.5, "LOW": 0.5}), rel=1e-6)
    # Per-cell incidence: a facet facing away (120 deg) drops to LOW under a high sun.
    inc = np.array([[30.0, 120.0]])
    beta = certainty_factor(sun, {"altitude_m": near, "sun_elevation_deg": 60.0,
                                  "incidence_deg": inc})
    np.testing.assert_allclose(beta[0], [1.0, PEAK["LOW"]], rtol=1e-6)


def test_local_incidence_closed_forms():
    # Flat ground: incidence = 90 - elevation, any azimuth.
    assert local_incidence_deg(0.0, 0.0, 30.0, 200.0) == pytest.approx(60.0)
    # A 60 deg slope facing the sun (aspect = sun azimuth) at elevation 30: sun on the normal.
    assert local_incidence_deg(60.0, 135.0, 30.0, 135.0) == pytest.approx(0.0, abs=1e-6)
    # Facing away: normal 60 deg from vertical, sun 60 deg from vertical on the other side.
    assert local_incidence_deg(60.0, 315.0, 30.0, 135.0) == pytest.approx(120.0)


def test_rule_set_lookup_and_errors(tmp_path):
    assert {"camera", "camera_sun", "lidar", "radar"} <= set(available_rule_sets())
    assert rule_set_name("lidar", "sun-aware") == "lidar"
    with pytest.raises(InputError):
        rule_set_name("camera", "moon-aware")
    with pytest.raises(InputError):
        load_certainty_rules("sonar")
    with pytest.raises(InputError):
        certainty_inputs(load_certainty_rules("camera_sun"), 100.0, {})  # no sun elevation
