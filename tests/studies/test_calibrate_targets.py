"""The held-out targets: a group that cannot be scored is never counted as met."""

from __future__ import annotations

import json
import math

from landsight.studies.calibration.validate import (
    GroupScores,
    Validation,
    group_targets,
    targets_met,
)

GROUP_FLAG = ("precision >= 0.98 and recall >= 0.6 on every held-out terrain and noise level")


def _validation(groups: dict) -> Validation:
    return Validation("calibrated", groups, trials=4, trials_needing_site=0,
                      trials_found_when_needed=0, sites_chosen=0, sites_truly_landable=0)


def test_a_dem_with_no_landable_cells_is_not_assessable_and_not_met():
    # no landable ground and no landable call: precision and recall are both 0/0
    empty = GroupScores(tp=0, fp=0, fn=0, tn=500)
    assert math.isnan(empty.precision) and math.isnan(empty.recall)
    assert group_targets(empty)[0] == "not assessable"
    good = GroupScores(tp=90, fp=1, fn=10, tn=400)
    assert group_targets(good)[0] == "met"
    assert targets_met(_validation({"flat": good}))[GROUP_FLAG] is True
    assert targets_met(_validation({"flat": good, "dem:empty": empty}))[GROUP_FLAG] is False


def test_no_landable_call_on_landable_ground_is_not_met():
    # precision 0/0 but recall 0: a decision that never says landable fails the recall target
    silent = GroupScores(tp=0, fp=0, fn=50, tn=400)
    assert group_targets(silent) == ("NOT met", "no landable call, recall 0.000")
    assert targets_met(_validation({"dem": silent}))[GROUP_FLAG] is False


def test_the_summary_of_an_unscorable_group_is_valid_json():
    summary = _validation({"dem:empty": GroupScores(tn=10)}).summary()
    text = json.dumps(summary, allow_nan=False)
    assert json.loads(text)["landable_calls"]["dem:empty"]["precision"] is None
