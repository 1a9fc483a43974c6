"""``landsight report`` on a real (tiny) descent study: suite x landing target, pooled.

The numbers behind the descent figures are recomputed here from the samples'
``descent.csv`` tables, the EXR maps of the final step and the terrain's own ground
truth, never from the report's code.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from landsight.core.exr import read_exr
from landsight.scenes.grid import GeoGrid

Z95 = 1.959963984540054
SUITES = ("camera+lidar+radar", "lidar+radar")
SENSORS = ("camera", "lidar", "radar", "fused")


@pytest.fixture(scope="module")
def descent_dir(tmp_path_factory, tiny_descent) -> Path:
    """The tiny descent (tests/conftest.py) with three steps, swept over suite x target:
    only pooled parameters (a group and a replicate). 105, 80, 55 m: the radar (minimum
    range 100 m) sees the first step only."""
    from landsight.studies.config.study import parse_study
    from landsight.studies.experiment.runner import run_study_inline
    from landsight.studies.report.page import build_report

    doc = tiny_descent()
    doc["name"] = "tiny-descent-report"
    doc["descent"]["start_altitude_m"] = 105.0
    doc["sweep"] = {"suite": [["camera", "lidar", "radar"], ["lidar", "radar"]],
                    "site.target_x_m": [-6.0, 6.0]}
    out = tmp_path_factory.mktemp("descent-report") / "study"
    summary = run_study_inline(parse_study(doc), out, threads=2)
    assert summary.done == 4, summary.failures
    build_report(out, max_panels=1, view3d=False)
    return out


def _samples(d: Path) -> list[tuple[dict, pd.DataFrame, Path]]:
    out = []
    for sdir in sorted((d / "samples").iterdir()):
        rec = json.loads((sdir / "record.json").read_text())
        out.append((rec, pd.read_csv(sdir / "descent.csv"), sdir))
    return out


def _suite(rec: dict) -> str:
    return "+".join(rec["overrides"]["suite"])


def _wilson(k: int, n: int) -> tuple[float, float]:
    p = k / n
    den = 1 + Z95 * Z95 / n
    centre = (p + Z95 * Z95 / (2 * n)) / den
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95 * Z95 / (4 * n * n)) / den
    return centre - half, centre + half


def test_error_against_altitude_is_the_descent_tables(descent_dir):
    fig = pd.read_csv(descent_dir / "report" / "descent_errors_vs_altitude.csv")
    samples = _samples(descent_dir)
    n_checked = 0
    for suite in SUITES:
        tables = [t for r, t, _ in samples if _suite(r) == suite]
        assert len(tables) == 2
        for s in SENSORS:
            if f"{s}.certainty" not in tables[0]:
                assert fig[(fig["suite"] == suite) & (fig["sensor"] == s)].empty
                continue
            for metric in ("missed_hazard_rate", "false_alarm_rate", "certainty"):
                for alt in (105.0, 80.0, 55.0):
                    vals = []
                    for t in tables:
                        row = t[t["altitude_m"] == alt].iloc[0]
                        v = row[f"{s}.{metric}"]
                        # no value where the sensor saw nothing
                        if np.isfinite(v) and row[f"{s}.coverage"] > 0:
                            vals.append(v)
                    got = fig[(fig["suite"] == suite) & (fig["sensor"] == s)
                              & (fig["metric"] == metric) & (fig["altitude_m"] == alt)]
                    if not vals:
                        assert got.empty, (suite, s, metric, alt)
                        continue
                    got = got.iloc[0]
                    assert got["mean"] == pytest.approx(sum(vals) / len(vals))
                    assert got["sample_min"] == pytest.approx(min(vals))
                    assert got["sample_max"] == pytest.approx(max(vals))
                    assert got["n"] == len(vals)
                    # two descents: the bootstrap's 2.5 % and 97.5 % resampled means are
                    # the two values; one descent: no interval
                    if len(vals) == 2:
                        assert (got["ci_low"], got["ci_high"]) == pytest.approx(
                            (min(vals), max(vals)))
                    else:
                        assert np.isnan(got["ci_low"]) and np.isnan(got["ci_high"])
                    n_checked += 1
    assert n_checked > 30
    # the radar is below its 100 m minimum range after the first step: one point only
    radar = fig[fig["sensor"] == "radar"]
    assert set(radar["altitude_m"]) == {105.0}


def _exr_rates(sdir: Path) -> tuple[int, int, int, int]:
    """Fused missed hazards / truly unsafe and false alarms / truly safe, from the maps."""
    fused, _ = read_exr(sdir / "fused.exr")
    truth, _ = read_exr(sdir / "truth.exr")
    known = (fused["unknown"] < 0.5) & (truth["unknown"] < 0.5)
    safe = truth["safe"] > 0.5
    called_safe = fused["H"] >= 212.5  # the SAFE class: from the RISKY/SAFE crossover up
    return (int((known & ~safe & called_safe).sum()), int((known & ~safe).sum()),
            int((known & safe & ~called_safe).sum()), int((known & safe).sum()))


def test_error_bars_per_suite_pool_the_final_maps(descent_dir):
    bars = pd.read_csv(descent_dir / "report" / "error_rates_per_group.csv")
    samples = _samples(descent_dir)
    for suite in SUITES:
        counts = np.zeros(4, np.int64)
        per_sample = []
        for rec, table, sdir in samples:
            if _suite(rec) != suite:
                continue
            c = np.array(_exr_rates(sdir))
            counts += c
            per_sample.append((c[0] / c[1], c[2] / c[3]))
            # the sample folder holds the final step: its maps give descent.csv's last row
            last = table.iloc[-1]
            assert last["fused.missed_hazard_rate"] == pytest.approx(c[0] / c[1])
            assert last["fused.false_alarm_rate"] == pytest.approx(c[2] / c[3])
        sel = bars[(bars["group"] == suite) & (bars["sensor"] == "fused")].set_index("metric")
        for j, (metric, k, n) in enumerate((("missed_hazard_rate", counts[0], counts[1]),
                                            ("false_alarm_rate", counts[2], counts[3]))):
            assert sel.loc[metric, "errors"] == k and sel.loc[metric, "cells"] == n
            assert sel.loc[metric, "pooled_rate"] == pytest.approx(k / n)
            # the bar: the mean of the two descents' rates, its bootstrap interval their
            # range (two values), over n = 2 samples
            rates = [r[j] for r in per_sample]
            assert sel.loc[metric, "value"] == pytest.approx(np.mean(rates))
            assert (sel.loc[metric, "ci_low"], sel.loc[metric, "ci_high"]) == pytest.approx(
                (min(rates), max(rates)))
            assert sel.loc[metric, "n"] == 2
    # a sensor that is not in the suite has no bar; no swept x axis: no error curves
    assert bars[(bars["group"] == "lidar+radar") & (bars["sensor"] == "camera")].empty
    assert not list((descent_dir / "report").glob("errors_vs_*"))


def _footprint_safe_brute_force(rec: dict, x_m: float, y_m: float) -> bool:
    """The contact truth of the terrain cell holding the site, found by a plain search."""
    from landsight.hazard.truth import ground_truth
    from landsight.studies.config.build import terrain as make_terrain
    from landsight.studies.config.study import LanderConfig, TerrainConfig

    cfg = rec["config"]
    assert cfg["truth"] == "contact"
    terrain = make_terrain(TerrainConfig.model_validate(cfg["terrain"]))
    truth = ground_truth(terrain, LanderConfig.model_validate(cfg["lander"]).spec())
    g = truth.grid
    for row in range(g.rows):
        y_top = g.origin_y_m - row * g.cell_size_m
        for col in range(g.cols):
            x_left = g.origin_x_m + col * g.cell_size_m
            if x_left <= x_m < x_left + g.cell_size_m and y_top - g.cell_size_m < y_m <= y_top:
                return bool(truth.safe[row, col]) and not bool(truth.unknown[row, col])
    return False


def test_site_safety_counts_the_final_sites(descent_dir):
    site = pd.read_csv(descent_dir / "report" / "site_safety.csv").set_index("group")
    samples = _samples(descent_dir)
    for suite in SUITES:
        mine = [(r, t) for r, t, _ in samples if _suite(r) == suite]
        finals = [t.iloc[-1] for _, t in mine]
        safe = [bool(f["site.found"]) and _footprint_safe_brute_force(r, f["site.x_m"],
                                                                       f["site.y_m"])
                for (r, _), f in zip(mine, finals, strict=True)]
        assert safe == [bool(f["site.truly_safe"]) for f in finals]
        k, n = sum(safe), len(mine)
        assert site.loc[suite, "n_samples"] == n == 2
        assert site.loc[suite, "n_truly_safe"] == k
        assert (site.loc[suite, "ci_low"], site.loc[suite, "ci_high"]) == \
            pytest.approx(_wilson(k, n))
        # the final divert is from the initial target, not the last retargeting
        diverts = [math.hypot(f["site.x_m"] - r["overrides"]["site.target_x_m"],
                              f["site.y_m"] - r["config"]["site"]["target_y_m"])
                   for (r, _), f in zip(mine, finals, strict=True) if f["site.found"]]
        assert site.loc[suite, "median_final_divert_from_initial_target_m"] == pytest.approx(
            float(np.median(diverts)))


def test_trajectories_are_every_step_of_every_descent(descent_dir):
    tracks = pd.read_csv(descent_dir / "report" / "descent_tracks.csv")
    samples = _samples(descent_dir)
    assert len(tracks) == sum(len(t) for _, t, _ in samples) == 12
    assert tracks["shown"].all()  # 4 descents, all drawn
    for rec, table, _ in samples:
        mine = tracks[tracks["sample_id"] == rec["sample_id"]].sort_values("step")
        assert mine["altitude_m"].tolist() == table["altitude_m"].tolist()
        assert mine["site_x_m"].to_numpy() == pytest.approx(table["site.x_m"].to_numpy())
        assert mine["site_y_m"].to_numpy() == pytest.approx(table["site.y_m"].to_numpy())
        assert mine["nadir_x_m"].tolist() == pytest.approx([0.0, 1.0, 2.0])  # 1 m/s drift
        assert (mine["initial_target_x_m"] == rec["overrides"]["site.target_x_m"]).all()
        assert mine["site_truly_safe"].tolist() == table["site.truly_safe"].tolist()
    from PIL import Image

    w, h = Image.open(descent_dir / "report" / "descent_tracks.png").size
    assert w > 600 and h > 600  # 2 x 2 small multiples


def test_map_panels_of_a_final_step(descent_dir):
    """The panel of a descent sample says it is the final step and gives the divert from
    the initial target (the record's divert_m is from the last retargeting)."""
    page = (descent_dir / "report.html").read_text()
    rec, table, _ = _samples(descent_dir)[0]
    last = table.iloc[-1]
    d0 = math.hypot(last["site.x_m"] - rec["overrides"]["site.target_x_m"],
                    last["site.y_m"] - rec["config"]["site"]["target_y_m"])
    assert f"{d0:.1f} m from the initial target" in page
    assert f"{last['site.divert_m']:.1f} m at the last retargeting" in page
    assert "final step of a 3-step descent" in page
    for title in ("Error against altitude during descent", "Descent trajectories",
                  "Error rates per suite", "Selected site truly safe, per suite"):
        assert f"<h3>{title}</h3>" in page
    # 8 figures: altitude errors, tracks, error bars, site safety, confusion, one panel,
    # and the paired comparisons of the two swept paired keys (suite, target)
    assert page.count("<img ") == 8
    assert "<h3>Paired comparison: suite</h3>" in page


def test_zoom_onto_the_known_part_of_a_mostly_unknown_map():
    """A final-step fused grid spans every sensor's grid, known or not (an all-UNKNOWN
    radar map covers the terrain): the panels zoom onto the known cells and markers."""
    from landsight.studies.report.figures.maps import Marker
    from landsight.studies.report.figures.windows import zoom_view

    g = GeoGrid.centered(100, 100, 1.0)  # 100 m x 100 m, x and y in -50..50
    unknown = np.ones(g.shape, bool)
    unknown[40:50, 55:65] = False  # known: x 5..15, y 0..10 (cell edges)
    v = zoom_view(g, unknown, [Marker(-5.0, 5.0, kind="target")])
    xmin, xmax, ymin, ymax = v
    # square, around x -5..15 and y 0..10, with a 10 % margin on the larger side (20 m)
    assert xmax - xmin == pytest.approx(24.0) and ymax - ymin == pytest.approx(24.0)
    assert (xmin + xmax) / 2 == pytest.approx(5.0) and (ymin + ymax) / 2 == pytest.approx(5.0)
    unknown[:, 10:90] = False  # known over 80 % of the width and all the height: no zoom
    assert zoom_view(g, unknown, []) is None
    assert zoom_view(g, np.ones(g.shape, bool), []) is None  # nothing known: whole map
