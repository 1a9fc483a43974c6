"""Calibration of the radar's rule sets and landing decision, at the radar's own cells.

The paper's radar sees slope only (Table II); ``slope`` keeps the slope column of Table I
with the paper-reading sets. This module fits the same set family as the lidar's
(:mod:`landsight.studies.calibration.lidar`: ``FLAT = [u, v]``, ``SLOPED = [u, v, 1]``, ``STEEP =
[v, 1]`` in units of the tilt limit) and the landing threshold, on the radar scans of the
same calibration cases (:mod:`landsight.studies.calibration.cases`: the default radar, 8 x 8
beams of 4.4 deg, cells of 8-16 m from 100-200 m) against the lander-contact truth at the
radar cells' centres, with the objective of :mod:`landsight.studies.calibration.decision`,
and validates it on the held-out suite. No margin: a radar cell is coarser than any
margin. Written to ``hazard/rules/radar.toml`` (``landsight calibrate --rules radar``).

A radar cell is many times the lander: it cannot see the rocks the truth fails on, so its
precision is bounded by how much of the ground under a smooth-looking cell is landable.
Fusion therefore weighs it by how much of a cell the lander covers
(:func:`landsight.fusion.certainty.resolution_certainty`), and the fused decision
(:mod:`landsight.studies.calibration.fused`) asks for certainty it cannot give alone.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from landsight.fusion.plateaus import t_plateaus
from landsight.hazard.lander import LanderSpec
from landsight.hazard.landing import DECISION_TABLE, DEFAULT_DECISION, LandingDecision
from landsight.hazard.rulebases import rule_base_file
from landsight.studies.calibration.cases import Case, calibration_suite
from landsight.studies.calibration.decision import (
    Counts,
    candidates,
    choose,
    floor_text,
    group_matrix,
    threshold_counts,
    threshold_grid,
)
from landsight.studies.calibration.repro import REPRODUCIBILITY_NOTE
from landsight.studies.calibration.rulebase_toml import rule_base_toml, wrap_header
from landsight.studies.calibration.validate import Validation, targets_met, validate


def radar_document(u: float, v: float) -> dict:
    """The slope-only rule base with the sets of the module docstring (from ``slope``)."""
    d = rule_base_file("slope").data
    d.pop(DECISION_TABLE, None)
    s = d["inputs"]["slope_deg"]["sets"]
    s["FLAT"] = {"type": "left_shoulder", "points": [u, v]}
    s["SLOPED"] = {"type": "triangle", "points": [u, v, 1.0]}
    s["STEEP"] = {"type": "right_shoulder", "points": [v, 1.0]}
    return d


def slope_table(doc: dict, lander: LanderSpec, n: int = 2001, top: float = 1.05):
    """T over the normalised slope ``slope / limit`` in ``[0, top]``."""
    from landsight.hazard.fuzzy.rules import RuleBase

    rb = RuleBase.from_dict(doc, params=lander.params())
    g = np.linspace(0.0, top, n)
    out = rb.infer({"slope_deg": g * lander.slope_limit_deg}, keep_strengths=False).output
    return g, np.asarray(out, np.float64)


@dataclass(frozen=True)
class RadarFit:
    """The chosen sets and decision, with the calibration scores per group."""

    u: float
    v: float
    decision: LandingDecision
    scores: dict  # group -> (precision, recall)
    floors: dict  # group -> precision floor
    n_candidates: int


def fit_radar(data: Sequence, lander: LanderSpec) -> RadarFit:
    """The objective of :mod:`landsight.studies.calibration.decision` over ``(u, v)`` and
    the threshold grid, on the radar's data of every case."""
    thresholds = threshold_grid(t_plateaus())
    # by terrain: the radar's scans are the same at every lidar noise level
    data = [d for d in data if d.case.noise_m == data[0].case.noise_m]
    names = sorted({d.case.terrain for d in data})
    keys, ps, rs = [], [], []
    for u, v in candidates():
        g, t = slope_table(radar_document(u, v), lander)
        groups: dict[str, Counts] = {}
        for d in data:
            sd = d.radar
            x = np.clip(sd.slope_deg / lander.slope_limit_deg, 0.0, g[-1])
            values = np.where(sd.unknown, np.nan, np.interp(x, g, t))
            c = threshold_counts(values, sd.truth_safe, sd.evaluated, thresholds)
            g_ = d.case.terrain
            groups[g_] = groups[g_] + c if g_ in groups else c
        p, r = group_matrix(groups, names)
        keys += [((u, v), k) for k in range(len(thresholds) - 1, -1, -1)]
        ps.append(p[::-1])
        rs.append(r[::-1])
    p, r = np.concatenate(ps), np.concatenate(rs)
    choice = choose(p, r)
    (u, v), k = keys[choice.index]
    i = choice.index
    return RadarFit(u, v, LandingDecision(float(thresholds[k]), source="radar.toml"),
                    {g: (float(p[i, j]), float(r[i, j])) for j, g in enumerate(names)},
                    dict(zip(names, map(float, choice.floors), strict=True)),
                    choice.n_candidates)


def radar_calibration(cal_data: Sequence, held_data: Sequence, held_cases: Sequence[Case],
                      lander: LanderSpec) -> tuple[str, RadarFit, Validation, Validation]:
    """Fit on ``cal_data``, validate the fit and the paper-reading ``slope`` (on its SAFE
    class) on ``held_data``; return ``(toml_text, fit, calibrated, paper)``."""
    f = fit_radar(cal_data, lander)
    v_cal = validate(held_data, radar_document(f.u, f.v), f.decision, "radar (calibrated)",
                     lander, sensor="radar")
    v_paper = validate(held_data, rule_base_file("slope").data, DEFAULT_DECISION, "slope",
                       lander, sensor="radar")
    doc = radar_document(f.u, f.v)
    doc["name"] = "radar"
    doc["description"] = ("Slope column of Howard & Seraji 2004 Table I: slope -> T-hazard "
                          "(radar), sets and landing decision calibrated at the radar's "
                          "cells against the lander-contact truth")
    doc[DECISION_TABLE] = {"landing_threshold": f.decision.landing_threshold,
                           "margin_m": 0.0}
    header = [
        "Slope-only T-hazard of the radar (Howard & Seraji 2004, Table II: the radar sees",
        "slope), the slope column of Table I. The set breakpoints and the landing decision",
        "are CALIBRATED by `landsight calibrate --rules radar` (studies/calibration/radar.py)",
        "at the radar's own cells - rerun the command rather than editing; the",
        "paper-reading sets stay available as `slope`.",
        "",
        "Method: FLAT = left shoulder [u, v], SLOPED = [u, v, 1], STEEP = [v, 1] in units of",
        "the lander's tilt limit; a cell is landable where T >= landing_threshold.",
        f"Grid: u, v as table1 ({len(candidates())} set shapes) x the thresholds off the "
        f"plateau values ({f.n_candidates} candidates).",
        "Objective: the largest smallest recall over the calibration kinds (the terrains and",
        "poses of table1, the radar's scans of one lidar noise level) of its landable calls",
        "against the lander-contact truth at the cells' centres, subject to",
        floor_text() + ".",
        f"Lander: {lander.describe()}.",
        f"Calibration suite ({len(calibration_suite())} cases) and held-out suite "
        f"({len(held_cases)} cases) as table1; radar 8 x 8 beams of 4.4 deg, noise 0.5 m.",
        f"Chosen: u = {f.u:g}, v = {f.v:g}; landing_threshold "
        f"{f.decision.landing_threshold:g}.",
        REPRODUCIBILITY_NOTE,
        "",
        "Scores, calibration: per group [precision floor, precision, recall] of the chosen: "
        + json.dumps({k: [round(f.floors[k], 4), round(p, 4), round(r, 4)]
                      for k, (p, r) in sorted(f.scores.items())}),
        "Scores, held out, calibrated: " + json.dumps(v_cal.summary(), sort_keys=True),
        "Scores, held out, slope on its SAFE class: "
        + json.dumps(v_paper.summary(), sort_keys=True),
        "Scores, held-out targets met: " + json.dumps(targets_met(v_cal), sort_keys=True),
    ]
    return rule_base_toml(doc, wrap_header(header)), f, v_cal, v_paper
