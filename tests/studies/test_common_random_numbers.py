"""Common random numbers: samples that differ only in what is done with the sensors'
data (suite, rules, site policy...) see the very same frames; replicates do not."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.exr import read_exr
from landsight.studies.config.study import parse_study
from landsight.studies.experiment.pipeline import sample_seed
from landsight.studies.experiment.runner import run_study_inline
from landsight.studies.experiment.sweep import expand_sweep


def _doc(tiny_study, sweep: str):
    import tomllib

    return tomllib.loads(tiny_study(name="crn", sweep=sweep))


def test_replicates_expand_last_with_stable_ids(tiny_study):
    doc = _doc(tiny_study, '"suite" = [["camera", "lidar"], ["lidar"]]\nreplicates = 2')
    samples = list(expand_sweep(parse_study(doc)))
    assert [(s.overrides["suite"], s.replicate) for s in samples] == [
        (["camera", "lidar"], 0), (["camera", "lidar"], 1), (["lidar"], 0), (["lidar"], 1)]
    assert [s.sample_id for s in samples] == [s.sample_id for s in
                                              expand_sweep(parse_study(doc))]
    # without replicates a study's ids are those of earlier versions (no replicate key)
    plain = list(expand_sweep(parse_study(_doc(tiny_study, '"suite" = [["lidar"]]'))))
    assert "replicate" not in plain[0].overrides and plain[0].replicate == 0


@pytest.mark.parametrize("bad", ["replicates = 0", "replicates = 1.5", 'replicates = "2"',
                                 '"sun.elevation_deg" = 10.0'])
def test_bad_replicates_are_one_line(tiny_study, bad):
    from landsight.core.errors import InputError

    with pytest.raises(InputError, match="sweep"):
        parse_study(_doc(tiny_study, bad))


def test_seeds_pair_suites_and_rules_but_not_replicates_or_parameters():
    base = {"suite": ["camera", "lidar"], "sun.elevation_deg": 20.0, "replicate": 0}
    same = [{**base, "suite": ["lidar"]}, {**base, "rules.certainty": "sun-aware"},
            {**base, "site.target_x_m": 5.0}]
    other = [{**base, "replicate": 1}, {**base, "sun.elevation_deg": 30.0}]
    assert all(sample_seed(7, o) == sample_seed(7, base) for o in same)
    assert all(sample_seed(7, o) != sample_seed(7, base) for o in other)
    assert sample_seed(8, base) != sample_seed(7, base)


def test_the_same_lidar_frame_in_every_suite_of_a_replicate(tmp_path, variant, tiny_study):
    """The issue's acceptance test: two suites, two replicates; the lidar frames of one
    replicate are bit-identical across suites, and the replicates differ."""
    path = tmp_path / "crn.toml"
    path.write_text(tiny_study(name="crn", sweep='"suite" = [["camera", "lidar", "radar"], '
                                                 '["lidar", "radar"]]\nreplicates = 2'))
    from landsight.studies.config.study_file import load_study

    study = load_study(path)
    summary = run_study_inline(study, tmp_path / "out", threads=2)
    assert summary.done == 4, summary.failures
    samples = list(expand_sweep(study))
    frames = {}
    for s in samples:
        ch, _ = read_exr(tmp_path / "out" / "samples" / s.sample_id / "lidar.exr")
        frames[("+".join(s.overrides["suite"]), s.replicate)] = ch
    for r in (0, 1):
        a, b = frames[("camera+lidar+radar", r)], frames[("lidar+radar", r)]
        assert set(a) == set(b)
        for name in a:
            np.testing.assert_array_equal(a[name], b[name], err_msg=f"{name}, replicate {r}")
    r0, r1 = frames[("lidar+radar", 0)], frames[("lidar+radar", 1)]
    valid = (r0["valid"] > 0) & (r1["valid"] > 0)
    assert valid.any() and not np.array_equal(r0["range"][valid], r1["range"][valid])
    # and the pairs compare through the CLI: the JSON on the last line and in the folder
    import json

    from landsight.studies.cli import main

    assert main(["compare", str(tmp_path / "out")]) == 0
    doc = json.loads((tmp_path / "out" / "paired_suite.json").read_text())
    assert doc["n_pairs"] == 2 and doc["a"] == "camera+lidar+radar" and doc["b"] == "lidar+radar"
    assert doc["both_safe"] + doc["a_only_safe"] + doc["b_only_safe"] + doc["neither_safe"] == 2
    assert main(["compare", str(tmp_path / "out"), "--key", "sun.elevation_deg"]) == 2
