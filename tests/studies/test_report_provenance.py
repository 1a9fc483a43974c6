"""The report says whether the rule files on disk are those that scored the study."""

from __future__ import annotations

from landsight.studies.config import StudyConfig
from landsight.studies.provenance import input_file_digests
from landsight.studies.report_html import _digests_verified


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
