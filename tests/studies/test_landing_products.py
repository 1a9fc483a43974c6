"""The landable products of a study sample: in every map, in landable.tif, and exactly
what site selection qualifies; the per-target endpoints of [site] targets."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from landsight.studies.config.study import parse_study
from landsight.studies.experiment.runner import run_study_inline


@pytest.fixture(scope="module")
def sample(tmp_path_factory, tiny_study):
    from landsight.renderers.backend import set_variant

    set_variant(threads=2)
    doc = tomllib.loads(tiny_study(name="landable", sweep=""))
    doc["terrain"] = {"kind": "rockfield", "size_cells": 96, "cell_size_m": 0.5, "seed": 3}
    doc["spacecraft"] = {"altitude_m": 80.0}
    doc["sensors"]["lidar"] = {"beams": 48, "fov_deg": 30.0}
    doc["site"] = {"targets": "random", "target_count": 12, "target_radius_m": 15.0}
    root = tmp_path_factory.mktemp("landable")
    study = parse_study(doc)
    assert run_study_inline(study, root / "o", threads=2).failed == 0
    (sdir,) = (root / "o" / "samples").iterdir()
    return study, sdir


def _nearest_best_level(land, b, grid, tx, ty, step=0.05):
    """Brute force of the ranking: the highest certainty level, then the nearest cell."""
    best = None
    for r, c in zip(*np.nonzero(land), strict=True):
        x, y = grid.xy_of(r, c)
        key = (-math.floor(b[r, c] / step + 0.5), math.hypot(x - tx, y - ty), r, c)
        best = key if best is None or key < best else best
    return best


def test_every_map_carries_its_landable_decision(sample):
    from landsight.core.exr import read_exr
    from landsight.hazard.landing import map_decision
    from landsight.studies.products.mapfiles import read_hazard_map

    _, sdir = sample
    for name in ("camera_hazard.exr", "lidar_hazard.exr", "radar_hazard.exr"):
        ch, meta = read_exr(sdir / name)
        hm = read_hazard_map(sdir / name)
        d = map_decision(hm.metadata)
        assert d.source != "default", name  # the rule file's calibrated decision
        cell = getattr(hm.grid, "cell_size_m", None)
        want = d.landable(hm.value, hm.unknown, cell)
        np.testing.assert_array_equal(ch["landable"] == 1.0, want, err_msg=name)


def test_landable_tif_and_select_qualify_the_same_cells(sample):
    import rasterio

    from landsight.fusion.site import select_site
    from landsight.studies.products.mapfiles import read_fused_map

    study, sdir = sample
    fm = read_fused_map(sdir / "fused.exr")
    from landsight.core.exr import read_exr

    ch, _ = read_exr(sdir / "fused.exr")
    land = ch["landable"] == 1.0
    np.testing.assert_array_equal(land, fm.landable())
    assert land.any() and (~land & fm.hazard.known).any()
    assert not (land & ~fm.resolved).any()  # a coarse sensor alone never blesses a cell
    with rasterio.open(sdir / "landable.tif") as src:
        band = src.read(1)
    np.testing.assert_array_equal(band, np.where(fm.unknown, 127, np.where(land, 255, 0)))
    rng = np.random.default_rng(4)
    x0, y0, x1, y1 = fm.grid.bounds
    for tx, ty in zip(rng.uniform(x0, x1, 6), rng.uniform(y0, y1, 6), strict=True):
        sel = select_site(fm.hazard, fm.certainty, tx, ty, footprint_m=4.0, n_alternatives=0,
                          strict=True)
        want = _nearest_best_level(land, fm.certainty, fm.grid, tx, ty)
        assert (sel.row, sel.col) == want[2:] and sel.landable


def test_random_targets_and_their_endpoints(sample):
    study, sdir = sample
    rec = json.loads((sdir / "record.json").read_text())["metrics"]
    sites, site = rec["sites"], rec["site"]
    assert len(sites) == 12 and site["n_targets"] == 12
    tx, ty = study.site.target_x_m, study.site.target_y_m
    assert all(math.hypot(s["target_x_m"] - tx, s["target_y_m"] - ty) <= 15.0 for s in sites)
    assert len({(s["target_x_m"], s["target_y_m"]) for s in sites}) == 12
    # the endpoints are the shares over the targets, recomputed here from the list
    assert site["safe_landing_rate"] == pytest.approx(np.mean([s["truly_safe"] for s in sites]))
    assert site["sensorless_safe_rate"] == pytest.approx(
        np.mean([s["target_truly_safe"] for s in sites]))
    found = [s["divert_m"] for s in sites if s["found"]]
    assert site["mean_divert_m"] == pytest.approx(np.mean(found))
    for s in sites:
        if s["found"]:
            d = math.hypot(s["x_m"] - s["target_x_m"], s["y_m"] - s["target_y_m"])
            assert s["divert_m"] == pytest.approx(d)
    # the fused map's landable scores are in the record (and so in manifest.csv)
    for k in ("landable_precision", "landable_recall", "landable_false_alarm_rate"):
        assert k in rec["fused"] and k in rec["lidar"]
    calls = rec["fused"]["calls"]
    assert sum(calls["truly_safe"].values()) + sum(calls["truly_unsafe"].values()) == \
        rec["fused"]["n_known"]


def test_hazardous_targets_lie_on_unsafe_ground(tmp_path, tiny_study, variant):
    doc = tomllib.loads(tiny_study(name="hazardous", sweep=""))
    doc["terrain"] = {"kind": "rockfield", "size_cells": 96, "cell_size_m": 0.5}
    doc["site"] = {"targets": "hazardous", "target_count": 5, "target_radius_m": 20.0}
    assert run_study_inline(parse_study(doc), tmp_path / "o", threads=2).failed == 0
    (sdir,) = (tmp_path / "o" / "samples").iterdir()
    rec = json.loads((sdir / "record.json").read_text())["metrics"]
    assert rec["site"]["sensorless_safe_rate"] == 0.0
    assert all(not s["target_truly_safe"] for s in rec["sites"])
