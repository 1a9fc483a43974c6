"""Calibration of the fused F-hazard map's landing decision, per form of eq. 5.

The sensors' rule bases and decisions are calibrated on their own maps
(:mod:`landsight.studies.calibration.lidar`, :mod:`landsight.studies.calibration.radar`,
:mod:`landsight.studies.calibration.camera`); the fused map, a certainty-weighted blend of
them (eqs. 5-7, with each sensor's certainty scaled by how much of its cell the lander
covers), gets its own decision: a cell is landable where ``H >= landing_threshold`` and
``B >= min_certainty`` (:mod:`landsight.hazard.landing`). Fitted here as code:

Data
    Real study samples (:func:`landsight.studies.experiment.runner.run_study`, the whole pipeline:
    camera frame, lidar and radar scans, their calibrated T maps, alignment, certainty,
    fusion) of a calibration study of procedural terrains (:func:`calibration_study`:
    every kind, two sun elevations, two suites, both certainty rule families, both
    forms), scored against the lander-contact truth on the fused grid that each
    sample writes (``truth.exr``).
Objective
    :mod:`landsight.studies.calibration.decision` per form, over the thresholds off the fused
    plateau values (:func:`landsight.fusion.plateaus.all_fused_plateaus`) and
    :data:`MIN_CERTAINTIES`; groups are kind x suite.
Validation
    A held-out study (:func:`held_out_study`: other seeds and sun elevations, and every
    real DEM given, refined to 1 m with rocks where coarser than the lander) scored the
    same way, per group.

Written to ``fusion/decisions/fused.toml`` (``landsight calibrate --rules fused``; run it
after the sensors' calibrations, whose rule files the samples use).
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from landsight.fusion.fuse import FUSION_FORMS
from landsight.fusion.plateaus import all_fused_plateaus
from landsight.hazard.landing import LandingDecision
from landsight.studies.calibration.decision import (
    Counts,
    choose,
    floor_text,
    group_matrix,
    threshold_counts,
    threshold_grid,
)
from landsight.studies.calibration.repro import REPRODUCIBILITY_NOTE
from landsight.studies.calibration.rulebase_toml import wrap_header
from landsight.studies.calibration.validate import GroupScores, group_scores

#: Candidate certainty floors of the fused decision (none first: it wins a tie).
MIN_CERTAINTIES = (0.0, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3)
#: Candidate margins of the fused decision (m), smallest first, and what the site trials
#: must reach for one to be taken: the share of the sites chosen from truly unsafe targets
#: that are truly landable (the held-out target of every landing decision). A cell-level
#: precision hides where the errors are: they gather at the edge of the landable ground,
#: and a site chosen nearest an unsafe target is an edge cell.
MARGINS_M = (0.0, 1.0, 2.0)
SITE_TARGET = 0.98
#: Site trials per calibration sample: this many targets drawn (seeded by the sample's
#: index) among its truly unsafe cells, each landed from within TRIAL_DIVERT_M.
TRIAL_TARGETS = 10
TRIAL_DIVERT_M = 30.0
#: The suites the decision is fitted and validated on.
SUITES = (["camera", "lidar", "radar"], ["lidar", "radar"])
KINDS = ("default", "rockfield", "craters", "cliff", "flat")


def _base(name: str) -> dict:
    """The calibration study's fixed part (the sensors of the calibrated rule files: the
    lidar of :mod:`landsight.studies.calibration.cases`)."""
    return {"schema_version": 1, "name": name, "seed": 7,
            "terrain": {"kind": "default", "size_cells": 256, "cell_size_m": 0.5},
            "spacecraft": {"altitude_m": 150.0},
            "sensors": {"camera": {"resolution_px": 256, "spp": 4, "fov_deg": 40.0},
                        "lidar": {"beams": 96, "fov_deg": 20.0}}}


def calibration_study() -> dict:
    """The calibration study document (module docstring): 80 samples."""
    doc = _base("calibrate-fused")
    doc["sweep"] = {"terrain.kind": list(KINDS), "terrain.seed": [11],
                    "sun.elevation_deg": [15.0, 45.0], "suite": [list(s) for s in SUITES],
                    "rules.certainty": ["paper", "sun-aware"],
                    "rules.fusion_form": list(FUSION_FORMS)}
    return doc


def held_out_study(dems: Sequence[str | Path] = ()) -> list[dict]:
    """The held-out study documents: other seeds and sun elevations on procedural terrain,
    and each real DEM (refined to 1 m, rocks where coarser than the lander) seen at the
    windows of :mod:`landsight.studies.calibration.cases` (read by window)."""
    from landsight.studies.calibration.cases import DEM_ROCK_ABUNDANCE

    proc = _base("held-out-fused")
    proc["sweep"] = {"terrain.kind": list(KINDS), "terrain.seed": [21],
                     "sun.elevation_deg": [30.0], "suite": [list(s) for s in SUITES],
                     "rules.fusion_form": list(FUSION_FORMS)}
    from landsight.scenes.dem import dem_info
    from landsight.studies.calibration.cases import DEM_WINDOW_OFFSETS

    docs = [proc]
    for i, dem in enumerate(dems):
        grid = dem_info(dem).grid
        ext = min(grid.width_m, grid.height_m)
        for j, (fx, fy) in enumerate(DEM_WINDOW_OFFSETS):  # the windows of the lidar's cases
            d = _base(f"held-out-fused-dem{i}-{j}")
            d["terrain"] = {"dem": str(Path(dem).resolve()), "detail_cell_size_m": 1.0,
                            "dem_read": "window",
                            **({"rock_abundance": DEM_ROCK_ABUNDANCE}
                               if grid.cell_size_m > 4.0 else {})}
            d["spacecraft"] = {**d["spacecraft"], "x_m": fx * ext, "y_m": fy * ext}
            d["site"] = {"target_x_m": fx * ext, "target_y_m": fy * ext}
            d["sweep"] = {"sun.elevation_deg": [30.0], "suite": [list(s) for s in SUITES],
                          "rules.fusion_form": list(FUSION_FORMS)}
            docs.append(d)
    return docs


@dataclass(frozen=True, eq=False)
class FusedSample:
    """What one sample gives the fit: the fused map, the truth on its grid, its labels."""

    form: str
    group: str
    hazard: np.ndarray
    certainty: np.ndarray
    known: np.ndarray  # resolved (known where no mask): only such a cell can be landable
    truth_safe: np.ndarray
    evaluated: np.ndarray
    unknown: np.ndarray  # the fused map's UNKNOWN cells
    fused: object = field(repr=False, default=None)  # the FusedMap, for site trials
    footprint_m: float = 0.0

    @property
    def cell_size_m(self) -> float:
        return float(self.fused.hazard.grid.cell_size_m)


def _group(rec: dict) -> str:
    cfg = rec["config"]
    dem = cfg["terrain"].get("dem")
    what = f"dem:{Path(dem).parent.name}" if dem else cfg["terrain"]["kind"]
    return f"{what} {'+'.join(cfg['suite'])}"


def run_samples(docs: Sequence[dict], workers: int | None = None,
                progress: bool = False) -> list[FusedSample]:
    """Run the study documents in a temporary folder and read back every sample's fused
    map and truth."""
    from landsight.core.exr import read_exr
    from landsight.studies.config.study import parse_study
    from landsight.studies.experiment.runner import run_study
    from landsight.studies.products.mapfiles import read_fused_map
    from landsight.studies.products.store import StudyStore

    out = []
    with tempfile.TemporaryDirectory(prefix="landsight-calibrate-fused-") as tmp:
        for k, doc in enumerate(docs):
            root = Path(tmp) / f"s{k}"
            summary = run_study(parse_study(doc), root, workers=workers, progress=progress)
            if summary.failed:
                raise RuntimeError(f"calibration study {doc['name']}: {summary.failed} samples "
                                   f"failed ({summary.failures[0]['error']})")
            store = StudyStore(root)
            for rec in store.records():
                sdir = store.sample_dir(rec["sample_id"])
                fm = read_fused_map(sdir / "fused.exr")
                truth, _ = read_exr(sdir / "truth.exr")
                known_truth = truth["unknown"] < 0.5
                known = fm.hazard.known if fm.resolved is None else fm.resolved
                out.append(FusedSample(rec["config"]["rules"]["fusion_form"], _group(rec),
                                       fm.hazard.value, fm.certainty, known,
                                       known_truth & (truth["safe"] > 0.5),
                                       known_truth, fm.hazard.unknown, fm,
                                       float(fm.hazard.metadata.get("footprint_m", 0.0))))
    return out


@dataclass(frozen=True)
class FusedFit:
    decision: LandingDecision
    scores: dict  # group -> (precision, recall)
    floors: dict
    n_candidates: int
    sites: dict = field(default_factory=dict)  # margin -> (chosen, truly landable) trials


def _margin_values(s: FusedSample, b_min: float, margin_m: float) -> np.ndarray:
    """H where a cell is landable at every threshold it clears under ``b_min`` and
    ``margin_m`` (the minimum over the margin's disc of H on cells with B >= b_min), NaN
    where it never is: what :meth:`LandingDecision.landable` and the ``resolved`` mask make
    of the map (:meth:`landsight.fusion.fuse.FusedMap.landable`)."""
    from landsight.studies.calibration.lidar import eroded

    ok = ~s.unknown & (s.certainty >= np.float32(b_min))
    v = eroded(np.where(ok, s.hazard, -1.0), ~ok, margin_m, s.cell_size_m)
    return np.where(s.known & (v >= 0), v, np.nan)


def fit_form(samples: Sequence[FusedSample], form: str, margin_m: float = 0.0) -> FusedFit:
    """The objective over thresholds x :data:`MIN_CERTAINTIES` on one form's samples, at
    one margin."""
    mine = [s for s in samples if s.form == form]
    thresholds = threshold_grid(all_fused_plateaus([form]))
    names = sorted({s.group for s in mine})
    keys, ps, rs = [], [], []
    for b_min in MIN_CERTAINTIES:
        groups: dict[str, Counts] = {}
        for s in mine:
            c = threshold_counts(_margin_values(s, b_min, margin_m), s.truth_safe,
                                 s.evaluated, thresholds)
            groups[s.group] = groups[s.group] + c if s.group in groups else c
        p, r = group_matrix(groups, names)
        keys += [(b_min, k) for k in range(len(thresholds) - 1, -1, -1)]
        ps.append(p[::-1])
        rs.append(r[::-1])
    p, r = np.concatenate(ps), np.concatenate(rs)
    choice = choose(p, r)
    b_min, k = keys[choice.index]
    i = choice.index
    decision = LandingDecision(float(thresholds[k]), margin_m=float(margin_m),
                               min_certainty=float(b_min), source=f"fused.toml [{form}]")
    return FusedFit(decision, {g: (float(p[i, j]), float(r[i, j]))
                               for j, g in enumerate(names)},
                    dict(zip(names, map(float, choice.floors), strict=True)),
                    choice.n_candidates)


def site_trials(samples: Sequence[FusedSample], form: str, decision: LandingDecision
                ) -> tuple[int, int]:
    """``(chosen, truly landable)`` sites of :data:`TRIAL_TARGETS` targets per sample,
    drawn among its truly unsafe cells (seeded by the sample's order), each landed from
    within :data:`TRIAL_DIVERT_M` on the map's landable cells under ``decision``."""
    from landsight.fusion.site import NoSiteError, select_site

    chosen = landable = 0
    for n, s in enumerate(x for x in samples if x.form == form):
        g = s.fused.hazard.grid
        mask = decision.landable(s.hazard, s.unknown, cell_size_m=g.cell_size_m,
                                 certainty=s.certainty) & s.known
        rows, cols = np.nonzero(s.evaluated & ~s.truth_safe)
        if rows.size == 0:
            continue
        pick = np.random.default_rng(n).choice(rows.size, min(TRIAL_TARGETS, rows.size),
                                               replace=False)
        xs, ys = g.xy_of(rows[pick], cols[pick])
        for tx, ty in zip(np.atleast_1d(xs), np.atleast_1d(ys), strict=True):
            try:
                sel = select_site(s.fused.hazard, s.certainty, float(tx), float(ty),
                                  landable=mask, footprint_m=s.footprint_m,
                                  max_divert_m=TRIAL_DIVERT_M, strict=True)
            except NoSiteError:
                continue
            r, c = g.rc_of(sel.x_m, sel.y_m)
            chosen += 1
            landable += bool(s.truth_safe[int(r), int(c)])
    return chosen, landable


def fit_form_sites(samples: Sequence[FusedSample], form: str) -> FusedFit:
    """:func:`fit_form` at every margin of :data:`MARGINS_M`; the smallest whose site
    trials reach :data:`SITE_TARGET` (else the one whose sites are most often landable)."""
    fits = [fit_form(samples, form, m) for m in MARGINS_M]
    sites = {m: site_trials(samples, form, f.decision) for m, f in zip(MARGINS_M, fits,
                                                                        strict=True)}

    def share(m):
        chosen, ok = sites[m]
        return ok / chosen if chosen else 0.0

    good = [m for m in MARGINS_M if share(m) >= SITE_TARGET]
    pick = good[0] if good else max(MARGINS_M, key=share)
    f = fits[MARGINS_M.index(pick)]
    return FusedFit(f.decision, f.scores, f.floors, f.n_candidates * len(MARGINS_M), sites)


def validate_form(samples: Sequence[FusedSample], form: str, decision: LandingDecision
                  ) -> dict[str, GroupScores]:
    """Held-out scores of ``decision`` per group (:meth:`LandingDecision.landable`)."""
    out: dict[str, GroupScores] = {}
    for s in samples:
        if s.form != form:
            continue
        calls = decision.landable(s.hazard, s.unknown, cell_size_m=s.cell_size_m,
                                  certainty=s.certainty) & s.known
        out[s.group] = out.get(s.group, GroupScores()) + group_scores(calls, s.truth_safe,
                                                                       s.evaluated)
    return out


def run_fused_calibration(held_out_dems: Sequence[str | Path] = (), quick: bool = False,
                          workers: int | None = None, progress: bool = False):
    """Run both studies, fit and validate each form; return ``(toml_text, fits,
    validations)`` (dicts keyed by form)."""
    cal_doc = calibration_study()
    held_docs = held_out_study(held_out_dems)
    if quick:
        cal_doc["sweep"].update({"terrain.kind": ["default", "flat"], "terrain.seed": [11],
                                 "rules.certainty": ["paper"]})
        held_docs = [dict(held_docs[0], sweep={**held_docs[0]["sweep"],
                                                 "terrain.kind": ["default"]})]
    cal = run_samples([cal_doc], workers, progress)
    held = run_samples(held_docs, workers, progress)
    fits = {form: fit_form_sites(cal, form) for form in FUSION_FORMS}
    vals = {form: validate_form(held, form, fits[form].decision) for form in FUSION_FORMS}
    held_sites = {form: site_trials(held, form, fits[form].decision) for form in FUSION_FORMS}
    text = fused_document(fits, vals, cal_doc, held_docs, held_sites)
    if quick:
        text = "# QUICK SUITE (a trial run, not the shipped calibration)\n" + text
    return text, fits, vals


def fused_document(fits: dict, vals: dict, cal_doc: dict, held_docs: Sequence[dict],
                   held_sites: dict | None = None) -> str:
    """``fused.toml``: one table per form, the method and scores in the header."""
    sweep = cal_doc["sweep"]
    held_terrains = sorted({f"dem:{Path(d['terrain']['dem']).parent.name}"
                            for d in held_docs if "dem" in d["terrain"]})
    header = [
        "Landing decision of the fused F-hazard map (landsight.hazard.landing), per form of",
        "eq. 5: a cell is landable where H >= landing_threshold and B >= min_certainty on",
        "every cell within margin_m, and a sensor finer than the lander saw it (resolved).",
        "CALIBRATED by `landsight calibrate --rules fused` (studies/calibration/fused.py) on",
        "study samples made with the shipped sensor rule files - rerun it after them.",
        "",
        f"Grid: thresholds off the fused plateau values x min_certainty {list(MIN_CERTAINTIES)}.",
        "Objective: the largest smallest recall over the groups (kind x suite) of the",
        "landable calls against the lander-contact truth on the fused grid, subject to",
        floor_text() + ", at each margin of " + json.dumps(list(MARGINS_M)) + " m; of those",
        f"the smallest margin whose site trials ({TRIAL_TARGETS} targets per calibration "
        f"sample on truly unsafe cells, {TRIAL_DIVERT_M:g} m divert) land on truly landable",
        f"ground at least {SITE_TARGET:g} of the time (cell precision hides where the "
        "errors are: at the edge of the landable ground, where a site chosen nearest an",
        "unsafe target lies).",
        "Calibration study: " + json.dumps(sweep, sort_keys=True) + "; base "
        + json.dumps({k: cal_doc[k] for k in ("terrain", "spacecraft", "sensors")},
                     sort_keys=True) + ".",
        "Held-out study (never fitted on): seed 21, sun 30 deg, the same kinds and suites"
        + (", and " + ", ".join(held_terrains) + " refined to 1 m" if held_terrains else "")
        + ".",
    ]
    header += [f"Chosen [{form}]: landing_threshold {f.decision.landing_threshold:g}, "
               f"min_certainty {f.decision.min_certainty:g}, margin "
               f"{f.decision.margin_m:g} m." for form, f in fits.items()]
    header += [REPRODUCIBILITY_NOTE, ""]
    for form, f in fits.items():
        header.append(f"Scores, calibration [{form}]: per group [precision floor, precision, "
                      "recall]: " + json.dumps({k: [round(f.floors[k], 4), round(p, 4),
                                                     round(r, 4)]
                                                 for k, (p, r) in sorted(f.scores.items())}))
        header.append(f"Scores, calibration site trials [{form}]: per margin [chosen, truly "
                      "landable]: " + json.dumps({f"{m:g} m": list(v)
                                                  for m, v in f.sites.items()}))
        header.append(f"Scores, held out [{form}]: " + json.dumps(
            {k: v.summary() for k, v in sorted(vals[form].items())}, sort_keys=True))
        if held_sites:
            header.append(f"Scores, held-out site trials [{form}]: [chosen, truly landable] "
                          + json.dumps(list(held_sites[form])))
    lines = [f"# {h}".rstrip() for h in wrap_header(header)]
    for form, f in fits.items():
        lines += ["", f"[{form}]", f"landing_threshold = {f.decision.landing_threshold!r}",
                  f"margin_m = {f.decision.margin_m!r}",
                  f"min_certainty = {f.decision.min_certainty!r}"]
    return "\n".join(lines) + "\n"
