"""The report and manifest of a tiny study with replicates, two x parameters and both
certainty rule sets: intervals over replicates, heat maps, the paired rule difference
and the manifest's columns. The numbers are recomputed here from the records."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

Z95 = 1.959963984540054
#: 2 rule sets x 2 sun elevations x 2 altitudes x 2 replicates = 16 samples.
SWEEP = ('"rules.certainty" = ["paper", "sun-aware"]\n"sun.elevation_deg" = [15.0, 45.0]\n'
         '"spacecraft.altitude_m" = [55.0, 65.0]\nreplicates = 2')


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory, tiny_study) -> Path:
    from landsight.studies.config.study_file import load_study
    from landsight.studies.experiment.runner import run_study_inline
    from landsight.studies.report.page import build_report

    tmp = tmp_path_factory.mktemp("replicates")
    f = tmp / "rep.toml"
    f.write_text(tiny_study(name="tiny-replicates", sweep=SWEEP))
    out = tmp / "study"
    summary = run_study_inline(load_study(f), out, threads=2)
    assert summary.done == 16, summary.failures
    build_report(out, max_panels=1, view3d=False)
    return out


def _records(d: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(d.glob("samples/*/record.json"))]


def _point(rec: dict) -> tuple:
    o = rec["overrides"]
    return o["rules.certainty"], o["sun.elevation_deg"], o["spacecraft.altitude_m"]


def _wilson(k: int, n: int) -> tuple[float, float]:
    p = k / n
    den = 1 + Z95 * Z95 / n
    centre = (p + Z95 * Z95 / (2 * n)) / den
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95 * Z95 / (4 * n * n)) / den
    return centre - half, centre + half


def test_points_pool_the_replicates_with_their_interval(study_dir):
    """Each point is the mean of its two replicates; for two values the 2.5 % and 97.5 %
    resampled means are the values themselves, so the interval is their range."""
    df = pd.read_csv(study_dir / "report" / "errors_vs_sun_elevation_deg.csv")
    by_point: dict[tuple, list[dict]] = {}
    for r in _records(study_dir):
        by_point.setdefault(_point(r), []).append(r)
    n_checked = 0
    for (rule, sun, alt), recs in by_point.items():
        assert sorted(r["replicate"] for r in recs) == [0, 1]
        for metric in ("missed_hazard_rate", "false_alarm_rate", "certainty"):
            vals = [r["metrics"]["fused"][metric] for r in recs]
            vals = [v for v in vals if v is not None and math.isfinite(v)]
            row = df[(df["rules.certainty"] == rule) & (df["sun.elevation_deg"] == sun)
                     & (df["spacecraft.altitude_m"] == alt) & (df["sensor"] == "fused")
                     & (df["metric"] == metric)].iloc[0]
            assert row["n"] == len(vals) == 2
            assert row["value"] == pytest.approx(np.mean(vals))
            assert (row["ci_low"], row["ci_high"]) == pytest.approx((min(vals), max(vals)))
            n_checked += 1
    assert n_checked == 8 * 3
    # altitude and rule set are facets, never pooled: one row per point and map score
    # (missed hazards, false alarms, landable precision and recall, certainty)
    assert len(df[df["sensor"] == "fused"]) == 8 * 5


def test_heatmap_of_sun_elevation_and_altitude(study_dir):
    hm = pd.read_csv(study_dir / "report"
                     / "heatmap_sun_elevation_deg_x_spacecraft_altitude_m.csv")
    recs = _records(study_dir)
    for rule in ("paper", "sun-aware"):
        for sun in (15.0, 45.0):
            for alt in (55.0, 65.0):
                mine = [r for r in recs if _point(r) == (rule, sun, alt)]
                cell = hm[(hm["rules.certainty"] == rule) & (hm["sun.elevation_deg"] == sun)
                          & (hm["spacecraft.altitude_m"] == alt)].set_index("quantity")
                missed = [r["metrics"]["fused"]["missed_hazard_rate"] for r in mine]
                assert cell.loc["missed_hazard_rate", "value"] == pytest.approx(np.mean(missed))
                k = sum(bool(r["metrics"]["site"]["truly_safe"]) for r in mine)
                site = cell.loc["site_truly_safe"]
                assert (site["successes"], site["n"]) == (k, 2)
                assert (site["ci_low"], site["ci_high"]) == pytest.approx(_wilson(k, 2))


def test_paired_rule_difference(study_dir):
    """Sun-aware minus paper, pair by pair (same sun, altitude and replicate), averaged
    over the replicates at each sun elevation, one series per altitude."""
    d = pd.read_csv(study_dir / "report" / "certainty_rules_difference.csv")
    recs = {(_point(r), r["replicate"]): r for r in _records(study_dir)}
    for sun in (15.0, 45.0):
        for alt in (55.0, 65.0):
            for metric in ("missed_hazard_rate", "false_alarm_rate"):
                diffs = [recs[(("sun-aware", sun, alt), k)]["metrics"]["fused"][metric]
                         - recs[(("paper", sun, alt), k)]["metrics"]["fused"][metric]
                         for k in (0, 1)]
                row = d[(d["sun.elevation_deg"] == sun) & (d["spacecraft.altitude_m"] == alt)
                        & (d["metric"] == metric)].iloc[0]
                assert row["n"] == 2
                assert row["difference"] == pytest.approx(np.mean(diffs))
                assert (row["ci_low"], row["ci_high"]) == pytest.approx(
                    (min(diffs), max(diffs)))
    page = (study_dir / "report.html").read_text()
    assert "<h3>Sun-aware vs paper certainty rules (paired difference)</h3>" in page


def test_every_figure_at_most_four_series(study_dir, tmp_path):
    from landsight.studies.report.page import report_figures
    from landsight.studies.report.results import load_results

    items = [it for it in report_figures(load_results(study_dir), tmp_path, max_panels=0,
                                         view3d=False) if it.png is not None]
    keys = {it.key for it in items}
    assert {"errors_vs_sun_elevation_deg", "errors_vs_spacecraft_altitude_m",
            "heatmap_sun_elevation_deg_x_spacecraft_altitude_m", "certainty_rules_difference",
            "site_safety_vs_sun_elevation_deg", "shadow_vs_sun_elevation"} <= keys
    assert max(it.max_series for it in items) <= 4
    # rule set and altitude split the error curves into 4 rows of 5 panels
    errors = next(it for it in items if it.key == "errors_vs_sun_elevation_deg")
    assert sum(1 for n in errors.series_per_axis if n > 0) == 20


def test_manifest_columns(study_dir):
    df = pd.read_csv(study_dir / "manifest.csv").set_index("sample_id")
    recs = _records(study_dir)
    for r in recs:
        row = df.loc[r["sample_id"]]
        assert row["seed"] == r["seed"] and row["replicate"] == r["replicate"]
        assert (study_dir / row["folder"] / "record.json").is_file()
        # every resolved parameter, swept or not
        assert row["param.sun.elevation_deg"] == r["overrides"]["sun.elevation_deg"]
        assert row["param.sun.azimuth_deg"] == r["config"]["sun"]["azimuth_deg"]
        assert row["param.sensors.lidar.beams"] == r["config"]["sensors"]["lidar"]["beams"]
        assert row["param.suite"] == "camera+lidar+radar"
        assert row["fused.missed_hazard_rate"] == pytest.approx(
            r["metrics"]["fused"]["missed_hazard_rate"])
        assert bool(row["site.truly_safe"]) == bool(r["metrics"]["site"]["truly_safe"])
        # the confusion matrix as integer columns: row = true class, column = predicted
        c = np.array(r["metrics"]["fused"]["confusion"])
        assert row["fused.confusion.SAFE.RISKY"] == c[3, 2]
        assert row["fused.confusion.UNSAFE.SAFE"] == c[0, 3]
    assert "fused.confusion" not in df.columns and "param.sweep" not in df.columns
    assert df["fused.confusion.SAFE.SAFE"].dtype.kind == "i"
    assert sorted(df["replicate"]) == [0] * 8 + [1] * 8
