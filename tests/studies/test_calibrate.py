"""The Table I calibration: its model, its determinism, and the shipped file it wrote."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from landsight.hazard.lander import LanderSpec
from landsight.hazard.rulebases import load_rule_base, rule_base_path
from landsight.studies.calibration.cases import Case, calibration_suite, held_out_suite
from landsight.studies.calibration.lidar import (
    calibrate_ground,
    predict_t,
    run_calibration,
    t_table,
    table1_document,
    table_cells,
)
from landsight.studies.calibration.repro import reproduction_differences
from landsight.studies.cli import main


def test_paper_sets_are_a_third_and_two_thirds():
    paper = tomllib.loads(rule_base_path("table1-paper").read_text())
    doc = table1_document(1 / 3, 2 / 3, 1 / 3, 2 / 3)
    assert doc["inputs"] == paper["inputs"] and doc["rules"] == paper["rules"]
    with pytest.raises(ValueError):
        table1_document(0.5, 0.4, 0.2, 0.3)


def test_t_table_matches_the_engine():
    from landsight.hazard.fuzzy.rules import RuleBase

    lander = LanderSpec()
    doc = table1_document(0.4, 0.6, 0.2, 0.5)
    table = t_table(doc, lander)
    rng = np.random.default_rng(0)
    slope = rng.uniform(0, 18, (30, 30))
    rough = rng.uniform(0, 0.6, (30, 30))
    fast = predict_t(table, table_cells(slope, rough, lander))
    # the lookup is the order-1 spline of the table (scipy's, written separately)
    from scipy.ndimage import map_coordinates

    n, top = table.shape[0], 1.05
    i = np.clip(slope / lander.slope_limit_deg, 0, top) / top * (n - 1)
    j = np.clip(rough / lander.obstacle_limit_m, 0, top) / top * (n - 1)
    spline = map_coordinates(table, [i.ravel(), j.ravel()], order=1).reshape(i.shape)
    np.testing.assert_allclose(fast, spline, atol=1e-9)
    exact = RuleBase.from_dict(doc, params=lander.params()).infer(
        {"slope_deg": slope, "roughness_m": rough}, keep_strengths=False).output
    # bilinear over a 0.5 % grid of the limits: a few gray levels at the sets' kinks, far
    # less on average (the fit only ranks candidates; validation runs the real engine)
    err = np.abs(fast - exact)
    assert err.max() < 2.5 and err.mean() < 0.1


def test_suites_are_disjoint_and_cover_every_kind(tmp_path):
    cal, held = calibration_suite(), held_out_suite([tmp_path / "dem.tif"])
    assert {c.seed for c in cal}.isdisjoint({c.seed for c in held if not c.dem})
    assert {c.kind for c in cal} == {"default", "rockfield", "craters", "cliff", "flat"}
    assert any(c.relief_deg for c in cal) and not any(c.dem for c in cal)  # no real terrain
    assert any(c.rocks_k for c in held) and any(c.dem for c in held)
    # every DEM at every post spacing and noise level, in two windows
    dem = [c for c in held if c.dem]
    assert {(c.post_m, c.noise_m) for c in dem} == {(p, n) for p in (0.2, 0.5, 1.0)
                                                   for n in (0.03, 0.05, 0.1)}
    assert len(dem) == 2 * 9
    assert Case("cliff", 1, 100.0, 0.05, rocks_k=0.08).group == "cliff+rocks0.08 @0.05 m"
    assert Case("dem", 0, 150.0, 0.1, dem=str(tmp_path / "x" / "dem.tif"),
                post_m=0.2).group == "dem:x 0.2 m @0.1 m"


def test_quick_calibration_is_deterministic_and_loads(variant):
    a = run_calibration(quick=True)
    b = run_calibration(quick=True)
    assert a[0] == b[0] and a[0].startswith("# QUICK SUITE")
    doc = tomllib.loads(a[0])
    assert doc["name"] == "table1" and "Scores, held out, calibrated" in a[0]
    fit = a[1]
    assert 0 < fit.u_slope < fit.v_slope < 1 and 0 < fit.u_rough < fit.v_rough < 1
    assert doc["decision"]["landing_threshold"] == fit.decision.landing_threshold
    # the file states the noise allowance it was fitted with, so the pipeline uses it
    from landsight.hazard.noise_roughness import stated_k_sigma
    from landsight.studies.calibration.lidar import NOISE_K_SIGMAS

    assert fit.noise_k_sigma in NOISE_K_SIGMAS
    assert stated_k_sigma(doc) == fit.noise_k_sigma


def test_shipped_ground_rules_are_the_calibration_output(variant, real_data):
    """``landsight calibrate`` (table1 and radar: one scan of both suites) with every real
    DEM held out writes the shipped files: the rule bases, decisions and method exactly,
    the scores to the cross-machine tolerance."""
    dems = sorted(str(p) for p in real_data.glob("*/dem.tif"))
    g = calibrate_ground(dems)
    for name, (text, *_rest) in (("table1", g.table1), ("radar", g.radar)):
        assert reproduction_differences(rule_base_path(name).read_text(), text) == [], name
    assert load_rule_base("table1").name == "table1" and load_rule_base("radar").name == "radar"


def test_bad_output_path_exits_2(tmp_path, capsys):
    assert main(["calibrate", "--out", str(tmp_path / "x.txt")]) == 2
    assert "--out: must be a .toml file" in capsys.readouterr().err
    assert main(["calibrate", "--out", str(tmp_path / "no" / "x.toml")]) == 2
    assert main(["calibrate", "--out", str(tmp_path / "x.toml"), "--held-out-dem",
                 str(tmp_path / "none.tif")]) == 2
    assert "--held-out-dem" in capsys.readouterr().err


def test_an_unwritable_out_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    import os

    import landsight.studies.calibration.lidar as cal

    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if str(p) == str(tmp_path)
                        else real(p, mode))
    monkeypatch.setattr(cal, "calibrate_ground", lambda *a, **k: pytest.fail("worked first"))
    assert main(["calibrate", "--out", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "not writable" in err


def test_camera_calibration_reproduces_the_shipped_file(variant, tmp_path):
    """``landsight calibrate --rules camera`` writes the shipped camera rules (scores to the
    cross-machine tolerance)."""
    out = tmp_path / "camera.toml"
    assert main(["calibrate", "--rules", "camera", "--out", str(out)]) == 0
    assert reproduction_differences(rule_base_path("camera").read_text(), out.read_text()) == []
    doc = tomllib.loads(out.read_text())
    sets = doc["inputs"]["intensity_std"]["sets"]
    p, q = sets["SMOOTH"]["points"]
    assert sets["ROCKY"]["points"] == pytest.approx([p + 2 * (q - p), p + 3 * (q - p)])
    assert load_rule_base("camera-paper").name == "camera-paper"
    assert doc["decision"]["landing_threshold"] > 0


def test_fused_calibration_reproduces_the_shipped_decisions(variant, real_data, tmp_path):
    """``landsight calibrate --rules fused`` writes the shipped fusion/decisions/fused.toml."""
    from landsight.fusion.decision import FUSED_DECISIONS

    out = tmp_path / "fused.toml"
    dems = sorted(str(p) for p in real_data.glob("*/dem.tif"))
    argv = ["calibrate", "--rules", "fused", "--out", str(out)]
    for d in dems:
        argv += ["--held-out-dem", d]
    assert main(argv) == 0
    shipped = FUSED_DECISIONS.resolve("fused").read_text()
    assert reproduction_differences(shipped, out.read_text()) == []


def test_camera_quick_calibration_is_deterministic(variant):
    from landsight.studies.calibration.camera import run_camera_calibration

    a = run_camera_calibration(quick=True)[0]
    assert a == run_camera_calibration(quick=True)[0] and "QUICK SUITE" in a
