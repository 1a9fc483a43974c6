"""The report says whether the rule files on disk are those that scored the study."""

from __future__ import annotations

from landsight.studies.config.provenance import input_file_digests
from landsight.studies.config.study import StudyConfig
from landsight.studies.report.html import _digests_verified


def test_recorded_digests_are_checked_against_the_files():
    config = StudyConfig()
    study = {"config": config.model_dump(mode="json"), "config_hash": config.hash(),
             "input_files": input_file_digests(config)}
    assert _digests_verified(study).startswith("verified")
    key = next(iter(study["input_files"]))
    tampered = {**study, "input_files": {**study["input_files"], key: "0" * 64}}
    text = _digests_verified(tampered)
    assert text.startswith("NOT verified") and key in text
    # a study.json of an earlier version (no recorded digests): the config hash decides
    older = {k: v for k, v in study.items() if k != "input_files"}
    assert _digests_verified(older).startswith("verified")
    assert _digests_verified({**older, "config_hash": "x"}).startswith("NOT verified")


def _moon_dem(path):
    """A small flat GeoTIFF in a lunar equirectangular CRS (the body comes from it)."""
    import numpy as np
    import rasterio
    from affine import Affine

    with rasterio.open(path, "w", driver="GTiff", width=16, height=16, count=1,
                       dtype="float32", crs="+proj=eqc +R=1737400 +units=m +no_defs",
                       transform=Affine(1.0, 0, 0.0, 0, -1.0, 16.0)) as ds:
        ds.write(np.zeros((16, 16), np.float32), 1)
    return str(path)


def _dem_study_results(tmp_path):
    from landsight.studies.config.study import parse_study
    from landsight.studies.experiment.sweep import expand_sweep
    from landsight.studies.report.results import StudyResults

    study = parse_study({"terrain": {"dem": _moon_dem(tmp_path / "dem.tif")},
                         "sweep": {"sun.elevation_deg": [10.0, 60.0]}})
    samples = expand_sweep(study)
    records = [{"sample_id": s.sample_id, "metrics": {}, "seconds": 1.0, "variant": "x",
                "config": s.config.model_dump(mode="json")} for s in samples]
    doc = {"name": "dem", "config": study.model_dump(mode="json"),
           "config_hash": study.hash(), "input_files": input_file_digests(study)}
    return StudyResults(root=tmp_path, study=doc, records=records, failures=[],
                        params={"sun.elevation_deg": [10.0, 60.0]})


def test_a_dem_study_has_its_digests_checked(tmp_path):
    # study.json holds the full dump (kind's default beside the dem): the report reads it
    res = _dem_study_results(tmp_path)
    assert res.study["config"]["terrain"]["kind"] is not None
    text = _digests_verified(res.study)
    assert text.startswith("verified"), text


def test_config_table_shows_the_values_the_samples_used(tmp_path):
    import re

    from landsight.studies.report.html import render_html

    page = render_html(_dem_study_results(tmp_path), [])
    full = page.split("Full study configuration", 1)[1].split("</details>", 1)[0]
    rows = dict(re.findall(r"<tr><th>([^<]+)</th><td>([^<]*)</td></tr>", full))
    # the swept key: the values the samples ran with, not the unused base default 30
    assert "10" in rows["sun.elevation_deg"] and "60" in rows["sun.elevation_deg"]
    assert "30" not in rows["sun.elevation_deg"]
    # the body left to the DEM: the one the samples resolved, not None
    assert rows["body"] == "moon"
    assert "cannot be checked" not in page
