"""The per-sample pipeline: provenance in every record, descent bookkeeping, example configs."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from landsight.studies.config.study import DescentConfig, parse_study
from landsight.studies.config.study_file import load_study
from landsight.studies.experiment.runner import run_study_inline
from landsight.studies.experiment.sweep import expand_sweep

CONFIGS = sorted((Path(__file__).resolve().parents[2] / "studies" / "configs").glob("*.toml"))


def _one_frame(doc: dict) -> dict:
    """A descent study's document without its descent: one frame at the start pose."""
    return {k: v for k, v in doc.items() if k != "descent"}


def test_descent_altitudes_closed_form():
    d = DescentConfig(start_altitude_m=1000, end_altitude_m=60, descent_rate_m_s=40,
                      time_step_s=3)
    # 120 m per step: 1000, 880, ..., 160 (8 steps) then the end altitude
    assert d.altitudes_m() == [1000.0 - 120.0 * k for k in range(8)] + [60.0]


def test_steer_closed_form():
    from landsight.studies.experiment.descent import steer

    # 3-4-5 triangle: 2 m along the way to (3, 4) is (1.2, 1.6); within reach: the target
    assert steer((0.0, 0.0), (3.0, 4.0), 2.0) == pytest.approx((1.2, 1.6))
    assert steer((1.0, 1.0), (2.0, 2.0), 5.0) == (2.0, 2.0)


def test_descent_record_and_retargeting(tmp_path, variant, tiny_descent):
    study = parse_study(tiny_descent())
    summary = run_study_inline(study, tmp_path / "out", threads=1)
    assert summary.done == 1
    sdir = next((tmp_path / "out" / "samples").iterdir())
    rec = json.loads((sdir / "record.json").read_text())
    # provenance of every output
    for key in ("config", "overrides", "seed", "variant", "versions", "git_commit"):
        assert key in rec
    assert rec["variant"] == variant
    assert json.loads((tmp_path / "out" / "study.json").read_text())["config_hash"] == \
        study.hash()
    steps = pd.read_csv(sdir / "descent.csv")
    assert steps["altitude_m"].tolist() == [130.0, 105.0, 80.0, 55.0]
    # drift 1 m/s over 1 s steps
    assert steps["x_m"].tolist() == pytest.approx([0.0, 1.0, 2.0, 3.0])
    assert steps["t_s"].tolist() == pytest.approx([0.0, 1.0, 2.0, 3.0])
    # continuous retargeting: each step aims at the site chosen in the step before; the
    # default terrain has safe ground beside the target, so every step finds a site
    assert steps["site.found"].all() and steps["site.truly_safe"].all()
    assert (steps.loc[0, "target_x_m"], steps.loc[0, "target_y_m"]) == (5.0, -5.0)
    assert steps["target_x_m"].iloc[1:].tolist() == pytest.approx(
        steps["site.x_m"].iloc[:-1].tolist())
    assert steps["target_y_m"].iloc[1:].tolist() == pytest.approx(
        steps["site.y_m"].iloc[:-1].tolist())
    assert (steps.loc[1, "target_x_m"], steps.loc[1, "target_y_m"]) != (5.0, -5.0)
    assert rec["metrics"]["descent"]["n_steps"] == 4
    assert not (sdir / ".steps-scratch").exists()


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_example_configs_validate(path):
    study = load_study(path)
    samples = expand_sweep(study)
    assert samples and len({s.sample_id for s in samples}) == len(samples)


def test_truth_labels_on_the_fused_grid(tmp_path, variant, tiny_descent):
    from landsight.core.exr import read_exr
    from landsight.studies.config.build import terrain as make_terrain
    from landsight.studies.products.mapfiles import read_hazard_map

    doc = _one_frame(tiny_descent())
    doc["spacecraft"] = {"altitude_m": 120.0}
    study = parse_study(doc)
    run_study_inline(study, tmp_path / "o", threads=1)
    sdir = next((tmp_path / "o" / "samples").iterdir())
    ch, meta = read_exr(sdir / "truth.exr")
    grid = read_hazard_map(sdir / "fused.exr").grid
    terrain = make_terrain(study.terrain)
    # brute force: the terrain cell under each fused cell centre, by its bounds
    x0, _, _, y1 = terrain.grid.bounds
    for r, c in [(0, 0), (grid.rows // 2, grid.cols // 3), (grid.rows - 1, grid.cols - 1)]:
        x, y = grid.xy_of(r, c)
        tc = int((x - x0) // terrain.grid.cell_size_m)
        tr = int((y1 - y) // terrain.grid.cell_size_m)
        if 0 <= tr < terrain.grid.rows and 0 <= tc < terrain.grid.cols:
            assert ch["label"][r, c] == terrain.labels[tr, tc]
        else:
            assert ch["label"][r, c] == 2**32 - 1
    assert meta["sensor"] == "truth" and set(ch) >= {"T", "safe", "shadow", "label", "unknown"}
    # scored against the lander-contact truth by default
    assert meta["truth_model"] == "contact" and {"tilt_deg", "protrusion_m"} <= set(ch)
    assert meta["lander"]["pad_count"] == 4
    _same_site_under_perturbation(study, sdir)


#: Perturbation of every H and B in the tie check, and how far a rate may move with it.
PERTURBATION = 1e-4
RATE_TOLERANCE = 1e-3


def _rates(fm, truth_safe, truth_known, landable) -> dict:
    """The fused map's scores (landable decision and class calls) against the truth."""
    from landsight.studies.experiment.metrics import call_counts, cell_metrics, decision_metrics

    m = cell_metrics(fm.hazard.value, fm.unknown, truth_safe, None, truth_known)
    out = {k: m[k] for k in ("missed_hazard_rate", "false_alarm_rate")}
    d = decision_metrics(landable, fm.unknown, truth_safe, truth_known)
    out.update({k: v for k, v in d.items() if k.startswith("landable_")})
    calls = call_counts(fm.hazard.value, fm.unknown, truth_safe, truth_known)
    for truth, row in calls.items():
        total = max(sum(row.values()), 1)
        out.update({f"{truth}.{cls}": n / total for cls, n in row.items()})
    return out


def _same_site_under_perturbation(study, sdir):
    """No ties: with every H and B moved by up to 1e-4 (either sign), the sample's rates
    stay within 1e-3 and its site is the same cell: no value that whole classes of cells
    take lies on a class edge, the landing threshold or a certainty level's boundary."""
    import dataclasses

    import numpy as np

    from landsight.core.exr import read_exr
    from landsight.fusion.site import select_site
    from landsight.hazard.maps import HazardMap
    from landsight.studies.products.mapfiles import read_fused_map

    rec = json.loads((sdir / "record.json").read_text())["metrics"]["site"]
    fm = read_fused_map(sdir / "fused.exr")
    truth, _ = read_exr(sdir / "truth.exr")
    known = truth["unknown"] < 0.5
    safe = known & (truth["safe"] > 0.5)
    sc, lander = study.site, study.lander.spec()
    kw = dict(footprint_m=lander.footprint_m, min_certainty=sc.min_certainty,
              max_divert_m=sc.max_divert_m)
    base_land = fm.landable()
    base = select_site(fm.hazard, fm.certainty, sc.target_x_m, sc.target_y_m,
                       landable=base_land, **kw)
    assert (base.x_m, base.y_m) == (rec["x_m"], rec["y_m"])  # the file reproduces the record
    base_rates = _rates(fm, safe, known, base_land)
    rng = np.random.default_rng(0)
    for sign in (-1.0, 1.0):
        h = np.clip(fm.hazard.value + sign * PERTURBATION * rng.random(fm.grid.shape), 0, 255)
        b = np.clip(fm.certainty + sign * PERTURBATION * rng.random(fm.grid.shape), 0, 1)
        moved = dataclasses.replace(fm, hazard=HazardMap(h, fm.hazard.unknown, fm.grid,
                                                         sensor="fused",
                                                         metadata=fm.hazard.metadata),
                                    certainty=b)
        land = moved.landable()
        rates = _rates(moved, safe, known, land)
        for k, v in base_rates.items():
            assert v == pytest.approx(rates[k], abs=RATE_TOLERANCE, nan_ok=True), (sdir.name, k)
        sel = select_site(moved.hazard, moved.certainty, sc.target_x_m, sc.target_y_m,
                          landable=land, **kw)
        assert (sel.x_m, sel.y_m, sel.meets_threshold) == (
            rec["x_m"], rec["y_m"], rec["meets_threshold"]), sdir.name


def test_study_truth_model_and_lander_preset(tmp_path, variant, tiny_descent):
    from landsight.core.exr import read_exr
    from landsight.hazard.truth import ground_truth
    from landsight.studies.config.build import terrain as make_terrain

    doc = _one_frame(tiny_descent())
    doc.update(spacecraft={"altitude_m": 120.0}, suite=["lidar"], truth="plane-fit",
               lander={"preset": "hda-reference"}, site={"rule": "paper"})
    study = parse_study(doc)
    run_study_inline(study, tmp_path / "o", threads=1)
    sdir = next((tmp_path / "o" / "samples").iterdir())
    ch, meta = read_exr(sdir / "truth.exr")
    assert meta["truth_model"] == "plane-fit" and {"slope_deg", "obstacle_m"} <= set(ch)
    assert meta["lander"]["name"] == "hda-reference"
    # the terrain has both verdicts under the plane-fit truth of this lander
    truth = ground_truth(make_terrain(study.terrain), study.lander.spec(), model="plane-fit")
    assert truth.safe.any() and (~truth.safe & ~truth.unknown).any()
    rec = json.loads((sdir / "record.json").read_text())
    assert rec["config"]["truth"] == "plane-fit"
    # the paper's one-cell rule always lands somewhere, with no threshold to miss
    site = rec["metrics"]["site"]
    assert site["found"] and site["meets_threshold"] and site["hazard_class"] in (
        "UNSAFE", "VERY-RISKY", "RISKY", "SAFE")


def test_world_reuse_is_bit_identical_to_a_fresh_build(tmp_path, variant, tiny_descent):
    import numpy as np

    from landsight.core.exr import read_exr
    from landsight.renderers.backend import set_thread_count
    from landsight.studies.experiment.pipeline import sample_seed
    from landsight.studies.experiment.step import run_step
    from landsight.studies.experiment.sweep import Sample
    from landsight.studies.experiment.world import WorldConfig, WorldMemo

    doc = _one_frame(tiny_descent())
    doc["spacecraft"] = {"altitude_m": 120.0}
    doc["sweep"] = {"sun.elevation_deg": [20.0, 50.0]}
    samples = expand_sweep(parse_study(doc))
    a, b = (s.config for s in samples)
    assert WorldConfig.of(a) == WorldConfig.of(b)  # the sun's direction is not part of the world
    assert WorldConfig.of(a) != WorldConfig.of(a.model_copy(update={"surface": a.surface.model_copy(
        update={"albedo": 0.3})}))
    # the key is the sections themselves: a camera setting is not part of the world
    assert WorldConfig.of(a) == WorldConfig.of(a.model_copy(update={"sensors": a.sensors.model_copy(
        update={"camera": a.sensors.camera.model_copy(update={"spp": 3})})}))
    set_thread_count(1)  # bit-identical renders need one thread (docs/rendering.md)
    try:
        reused, fresh = WorldMemo(), WorldMemo()
        reused.get(a)  # the world is built under the first sun, then moved to the second
        for name, memo in (("reused", reused), ("fresh", fresh)):
            out = tmp_path / name
            out.mkdir()
            s: Sample = samples[1]
            run_step(b, memo.get(b), sample_seed(0, s.overrides), out)
        ch_r, _ = read_exr(tmp_path / "reused" / "camera.exr")
        ch_f, _ = read_exr(tmp_path / "fresh" / "camera.exr")
        for name in ("R", "DN", "shadow", "range"):
            np.testing.assert_array_equal(ch_r[name], ch_f[name])
    finally:
        set_thread_count(2)


def test_demo_study_has_no_ties(tmp_path, variant):
    """The shipped demo study: every sample's rates and site survive 1e-4 changes of
    every H and B."""
    root = Path(__file__).resolve().parents[2]
    study = load_study(root / "studies" / "configs" / "demo.toml")
    summary = run_study_inline(study, tmp_path / "demo", threads=2)
    assert summary.done == len(expand_sweep(study)) == 24, summary.failures
    for sample in expand_sweep(study):
        _same_site_under_perturbation(sample.config, tmp_path / "demo" / "samples" /
                                      sample.sample_id)


def test_disc_sun_moved_or_built_renders_the_same_pixels(tmp_path, variant, tiny_descent):
    """A resumed sample (world built under its own sun) matches the one computed after
    another sample (world moved to its sun): disc sun, new elevation and azimuth."""
    import numpy as np

    from landsight.core.exr import read_exr
    from landsight.renderers.backend import thread_count
    from landsight.studies.experiment.pipeline import sample_seed
    from landsight.studies.experiment.step import run_step
    from landsight.studies.experiment.world import WorldMemo

    doc = _one_frame(tiny_descent())
    doc.update(spacecraft={"altitude_m": 120.0}, suite=["camera"], sun={"disc": True},
               sweep={"sun.elevation_deg": [20.0, 50.0], "sun.azimuth_deg": [45.0, 300.0]})
    samples = expand_sweep(parse_study(doc))
    first, last = samples[0], samples[-1]
    with thread_count(1):  # bit-identical renders need one thread
        reused = WorldMemo()
        reused.get(first.config)
        outs = {}
        for name, memo in (("reused", reused), ("fresh", WorldMemo())):
            outs[name] = tmp_path / name
            outs[name].mkdir()
            run_step(last.config, memo.get(last.config), sample_seed(0, last.overrides),
                      outs[name])
    a, _ = read_exr(outs["reused"] / "camera.exr")
    b, _ = read_exr(outs["fresh"] / "camera.exr")
    for ch in ("R", "DN", "shadow", "shadow_fraction"):
        np.testing.assert_array_equal(a[ch], b[ch])


PROJECTED_STUDY = """schema_version = 1
name = "projected"
seed = 1
suite = ["lidar"]
[terrain]
dem = "dem.tif"
[spacecraft]
altitude_m = 60.0
[sensors.lidar]
beams = 24
subrays = 4
fov_deg = 30.0
"""


def test_sample_on_a_dem_writes_geotiffs_with_its_crs(tmp_path, variant):
    import numpy as np
    import rasterio

    from landsight.scenes.dem import save_geotiff
    from landsight.scenes.grid import GeoGrid

    n = 96
    yy, xx = np.mgrid[0:n, 0:n]
    z = (1500.0 + 0.8 * np.sin(xx / 7.0) * np.cos(yy / 9.0)).astype(np.float32)
    save_geotiff(tmp_path / "dem.tif", z, GeoGrid.centered(n, n, 0.5, 612_345.0, 4_012_345.0),
                 crs="EPSG:32633")
    (tmp_path / "study.toml").write_text(PROJECTED_STUDY)
    run_study_inline(load_study(tmp_path / "study.toml"), tmp_path / "out", threads=2)
    with rasterio.open(tmp_path / "dem.tif") as ds:
        wkt = ds.crs.to_wkt()
    (sample,) = (tmp_path / "out" / "samples").iterdir()
    for name in ("lidar_elevation.tif", "fused.tif", "truth.tif"):
        (path,) = sample.rglob(name)
        with rasterio.open(path) as ds:
            assert ds.crs.to_wkt() == wkt, name
    (fused,) = sample.rglob("fused.tif")
    (truth,) = sample.rglob("truth.tif")
    with rasterio.open(fused) as f, rasterio.open(truth) as t:
        assert f.transform == t.transform and f.descriptions == ("H", "B")
        assert set(np.unique(t.read(1))) <= {0, 127, 255}
