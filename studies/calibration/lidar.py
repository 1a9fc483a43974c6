"""Calibration of the lidar's Table I rule sets and landing decision against the
lander-contact truth.

Howard & Seraji 2004 give the rules of Table I but no set shapes, and select sites by
the classes of the output sets. This module fits both as code, so that "landable" means
landable for the lander, and records how:

Data
    Each case is a terrain (procedural kind and seed; real DEMs only held out), one
    lidar frame from ``altitude_m`` with range noise ``noise_m`` (the study pipeline's
    scan, gridding at the beam spacing and noise-aware roughness) and the contact truth
    (:mod:`landsight.hazard.truth`) on the lidar map's grid
    (:mod:`landsight.studies.calibration.cases`). A case keeps only the plane-fit
    characteristics, so every candidate is scored without scanning again.
Model
    Each input of Table I has three sets in units of the lander's limit: ``FLAT`` a left
    shoulder ``[u, v]``, ``SLOPED`` a triangle ``[u, v, 1]``, ``STEEP`` a right shoulder
    ``[v, 1]`` (the same for ``SMOOTH``/``ROUGH``/``ROCKY`` with the clearance); the
    paper-reading sets are ``u = 1/3, v = 2/3`` (``table1-paper``). The decision
    (:mod:`landsight.hazard.landing`): a cell is landable where ``T >= landing_threshold``
    and every cell within ``margin_m`` is too. The T windows span the lander, so the
    footprint is counted there, once; a margin is only what the fit finds it needs.
Objective
    :mod:`landsight.studies.calibration.decision`: over the ``(u, v)`` grid of both inputs,
    the margins :data:`MARGINS_M` and the threshold grid, precision first (the floor on
    every calibration group, kind x noise level) and recall second (the largest
    smallest recall). T comes from a table of the rule base over the normalised inputs
    (bilinear), fast enough for the whole grid.
Validation
    The chosen sets and decision run through the real engine on the **held-out** suite
    (other seeds, rock mixtures, every real DEM given at several post spacings, with
    rocks where the DEM is coarser than the lander) and are scored per held-out terrain
    and noise level (:mod:`landsight.studies.calibration.validate`).

The same command writes the same file on the same machine: every seed is fixed and
nothing depends on the clock. Across machines the scores in the header may move in their
last digits (:mod:`landsight.studies.calibration.repro` says what must match exactly).
"""

from __future__ import annotations

import itertools
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.fusion.plateaus import t_plateaus
from landsight.hazard.lander import LanderSpec
from landsight.hazard.landing import (
    DECISION_TABLE,
    DEFAULT_DECISION,
    DEM_DECISION_TABLE,
    LandingDecision,
)
from landsight.hazard.noise_roughness import NOISE_ALLOWANCE_TABLE
from landsight.hazard.rulebases import rule_base_file
from landsight.studies.calibration.cases import (
    FINE_CELL_M,
    KINDS,
    LIDAR_BEAMS,
    LIDAR_FOV_DEG,
    NOISE_LEVELS_M,
    TERRAIN_CELL_M,
    TERRAIN_CELLS,
    Case,
    SensorData,
    calibration_suite,
    case_data,
    held_out_suite,
    quick_suites,
)
from landsight.studies.calibration.decision import (
    U_GRID,
    V_STEPS,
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

#: Candidate margins of the decision (m): none first, so that none wins a tie.
MARGINS_M = (0.0, 1.0, 2.0)
#: Candidate noise allowances (noise sigmas of the window's noisiest cell,
#: :mod:`landsight.hazard.noise_roughness`): the exceedance level (3.7 sigmas for a 9-cell
#: window at 1 %) says when noise alone reads as roughness; what a landing decision
#: needs also weighs the rocks an allowance hides, so the fit chooses it with the sets.
NOISE_K_SIGMAS = (0.0, 1.0, 2.0, 3.0)


# --- the rule base as a function of (u, v) -------------------------------------------------


def table1_document(u_slope: float, v_slope: float, u_rough: float, v_rough: float,
                    base: Path | None = None) -> dict:
    """The Table I rule base with the sets of the module docstring (TOML as a dict), from
    ``base`` (default: the shipped terrain rule base ``table1-paper``)."""
    d = rule_base_file(base or "table1-paper").data
    for table in (DECISION_TABLE, DEM_DECISION_TABLE, NOISE_ALLOWANCE_TABLE):
        d.pop(table, None)
    for name, (u, v), sets in (("slope_deg", (u_slope, v_slope), ("FLAT", "SLOPED", "STEEP")),
                               ("roughness_m", (u_rough, v_rough),
                                ("SMOOTH", "ROUGH", "ROCKY"))):
        if not 0.0 < u < v < 1.0:
            raise InputError(name, f"needs 0 < u < v < 1, got u={u:g}, v={v:g}")
        s = d["inputs"][name]["sets"]
        s[sets[0]] = {"type": "left_shoulder", "points": [u, v]}
        s[sets[1]] = {"type": "triangle", "points": [u, v, 1.0]}
        s[sets[2]] = {"type": "right_shoulder", "points": [v, 1.0]}
    return d


#: The T table of the fit: points per input, and its extent in units of the limits
#: (beyond 1 every set is saturated).
TABLE_POINTS = 211
TABLE_TOP = 1.05


def t_table(doc: dict, lander: LanderSpec) -> np.ndarray:
    """T over normalised inputs ``slope / limit`` and ``roughness / clearance`` in
    ``[0, TABLE_TOP]`` (:data:`TABLE_POINTS` each), ndarray (points, points)."""
    from landsight.hazard.fuzzy.rules import RuleBase

    rb = RuleBase.from_dict(doc, params=lander.params())
    g = np.linspace(0.0, TABLE_TOP, TABLE_POINTS)
    s, r = np.meshgrid(g * lander.slope_limit_deg, g * lander.obstacle_limit_m, indexing="ij")
    out = rb.infer({"slope_deg": s, "roughness_m": r}, keep_strengths=False).output
    return np.asarray(out, np.float64)


@dataclass(frozen=True, eq=False)
class TableCells:
    """Where a map's cells fall in a :func:`t_table` (computed once per case and noise
    allowance, used for every set shape): the flat index of each cell's lower table node
    and its bilinear weights along both inputs."""

    index: np.ndarray
    w_slope: np.ndarray
    w_rough: np.ndarray
    shape: tuple[int, int]


def table_cells(slope_deg: np.ndarray, roughness_m: np.ndarray, lander: LanderSpec
                ) -> TableCells:
    """:class:`TableCells` of cells with these characteristics (arrays of one shape)."""
    n = TABLE_POINTS
    i = np.clip(slope_deg / lander.slope_limit_deg, 0, TABLE_TOP) / TABLE_TOP * (n - 1)
    j = np.clip(roughness_m / lander.obstacle_limit_m, 0, TABLE_TOP) / TABLE_TOP * (n - 1)
    i0 = np.minimum(np.floor(i), n - 2).astype(np.int64)
    j0 = np.minimum(np.floor(j), n - 2).astype(np.int64)
    return TableCells((i0 * n + j0).ravel(), (i - i0).ravel(), (j - j0).ravel(),
                      tuple(np.shape(slope_deg)))


def predict_t(table: np.ndarray, cells: TableCells) -> np.ndarray:
    """Bilinear T of the cells from :func:`t_table`, ndarray of the cells' shape."""
    t = table.ravel()
    n = table.shape[1]
    k, a, b = cells.index, cells.w_slope, cells.w_rough
    low = t[k] * (1 - b) + t[k + 1] * b
    high = t[k + n] * (1 - b) + t[k + n + 1] * b
    return (low * (1 - a) + high * a).reshape(cells.shape)


def eroded(t: np.ndarray, unknown: np.ndarray, margin_m: float, cell_size_m: float
           ) -> np.ndarray:
    """T with UNKNOWN as -1, its minimum over the disc of radius ``margin_m`` (what a
    margin makes of ``T >= threshold``: :meth:`LandingDecision.landable`)."""
    from landsight.fusion.site import footprint_minimum
    from landsight.hazard.contact_geometry import disc_mask

    h = np.where(unknown, -1.0, t).astype(np.float32)
    radius = margin_m / cell_size_m
    if radius < 1.0:
        return h
    return footprint_minimum(h, disc_mask(radius).astype(np.uint8), -1.0)


@dataclass(frozen=True)
class Fit:
    """The chosen set breakpoints, noise allowance, decision and their calibration
    scores."""

    u_slope: float
    v_slope: float
    u_rough: float
    v_rough: float
    decision: LandingDecision
    scores: dict  # group -> (precision, recall)
    floors: dict  # group -> precision floor
    best_precision: float
    n_candidates: int
    noise_k_sigma: float | None = None  # None: a map without noise (a DEM's own)

    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.u_slope, self.v_slope, self.u_rough, self.v_rough)


def sensor_counts(values: np.ndarray, sd: SensorData, thresholds: np.ndarray) -> Counts:
    """Counts of one case's map at every threshold (UNKNOWN cells never landable)."""
    return threshold_counts(np.where(values < 0, np.nan, values), sd.truth_safe, sd.evaluated,
                            thresholds)


def _shape_rows(table: np.ndarray, cells: Sequence[TableCells], data: Sequence, sensor: str,
                names: list[str], thresholds: np.ndarray, group_of, margins=MARGINS_M):
    """Per margin of ``margins``, the precision and recall matrices (thresholds high to
    low, groups in ``names`` order) of one set shape's T table (``cells``: each case's
    :class:`TableCells`)."""
    t_cases = [(d, predict_t(table, c)) for d, c in zip(data, cells, strict=True)]
    for margin in margins:
        groups: dict[str, Counts] = {}
        for d, t in t_cases:
            sd = getattr(d, sensor)
            c = sensor_counts(eroded(t, sd.unknown, margin, sd.grid.cell_size_m), sd,
                              thresholds)
            g = group_of(d.case)
            groups[g] = groups[g] + c if g in groups else c
        p, r = group_matrix(groups, names)
        yield margin, p[::-1], r[::-1]  # high thresholds first: the conservative wins a tie


def fit(data: Sequence, lander: LanderSpec, progress=None, sensor: str = "lidar") -> Fit:
    """The grid search of the module docstring over every case (all noise levels)."""
    thresholds = threshold_grid(t_plateaus())
    names = sorted({d.case.group for d in data})
    cells = {k: [table_cells(getattr(d, sensor).slope_deg,
                             getattr(d, sensor).roughness_beyond(k), lander) for d in data]
             for k in NOISE_K_SIGMAS}
    keys, ps, rs = [], [], []
    for (us, vs), (ur, vr) in itertools.product(candidates(), candidates()):
        table = t_table(table1_document(us, vs, ur, vr), lander)
        for k_sigma in NOISE_K_SIGMAS:
            for margin, p, r in _shape_rows(table, cells[k_sigma], data, sensor, names,
                                            thresholds, lambda c: c.group):
                keys += [((us, vs, ur, vr), k_sigma, margin, k)
                         for k in range(len(thresholds) - 1, -1, -1)]
                ps.append(p)
                rs.append(r)
        if progress is not None:
            progress()
    return _fit_of(keys, np.concatenate(ps), np.concatenate(rs), names, thresholds,
                   "table1.toml")


def _fit_of(keys, p, r, names, thresholds, source: str) -> Fit:
    choice = choose(p, r)
    params, k_sigma, margin, k = keys[choice.index]
    i = choice.index
    scores = {g: (float(p[i, j]), float(r[i, j])) for j, g in enumerate(names)}
    decision = LandingDecision(float(thresholds[k]), margin_m=float(margin), source=source)
    return Fit(*params, decision, scores, dict(zip(names, map(float, choice.floors),
                                                   strict=True)),
               choice.best_precision, choice.n_candidates, k_sigma)


def fit_dem_decision(data: Sequence, lander: LanderSpec, params: tuple) -> Fit:
    """The decision of a DEM's own T map (``landsight hazard --dem``, sensor ``dem``) with
    the chosen sets: the thresholds on the terrains themselves (no scan, no noise), groups
    by terrain kind. No margin: a DEM's map sees every post, so the sampling a sensor's
    margin stands for is not there (and a rock's landable exclusion stays the lander's)."""
    thresholds = threshold_grid(t_plateaus())
    one = [d for d in data if d.case.noise_m == data[0].case.noise_m]
    names = sorted({d.case.terrain for d in one})
    table = t_table(table1_document(*params), lander)
    cells = [table_cells(d.dem.slope_deg, d.dem.roughness_m, lander) for d in one]
    keys, ps, rs = [], [], []
    for margin, p, r in _shape_rows(table, cells, one, "dem", names, thresholds,
                                    lambda c: c.terrain, margins=(0.0,)):
        keys += [(params, None, margin, k) for k in range(len(thresholds) - 1, -1, -1)]
        ps.append(p)
        rs.append(r)
    return _fit_of(keys, np.concatenate(ps), np.concatenate(rs), names, thresholds,
                   "table1.toml [decision_dem]")


# --- the rule-base file ------------------------------------------------------------------------


def fitted_document(f: Fit) -> dict:
    """The rule base of a fit with the noise allowance it was fitted with (what the
    validation and the written file use: a map made with the sets but another allowance
    is another classifier)."""
    doc = table1_document(*f.params)
    doc[NOISE_ALLOWANCE_TABLE] = {"k_sigma": f.noise_k_sigma}
    return doc


def calibrated_document(f: Fit, held_out: Validation, paper: Validation,
                        held_out_cases: Sequence[Case], lander: LanderSpec, f_dem: Fit,
                        v_dem: Validation) -> tuple[dict, str]:
    """The calibrated ``table1`` (dict and TOML text with the method in its header)."""
    doc = fitted_document(f)
    doc["name"] = "table1"
    doc["description"] = ("Howard & Seraji 2004 Table I: slope x roughness -> T-hazard "
                          "(lidar), sets and landing decision calibrated against the "
                          "lander-contact truth")
    doc[DECISION_TABLE] = {"landing_threshold": f.decision.landing_threshold,
                           "margin_m": f.decision.margin_m}
    doc[DEM_DECISION_TABLE] = {"landing_threshold": f_dem.decision.landing_threshold,
                               "margin_m": f_dem.decision.margin_m}
    cal = calibration_suite()
    met = targets_met(held_out)
    header = [
        "Howard & Seraji 2004, Table I: lidar T-hazard from slope and roughness.",
        "The rules are the paper's; the set breakpoints and the landing decision are",
        "CALIBRATED by `landsight calibrate` (studies/calibration/lidar.py) - do not edit by hand,",
        "rerun the command. The paper-reading sets stay available as `table1-paper`.",
        "",
        "Method: FLAT = left shoulder [u, v], SLOPED = [u, v, 1], STEEP = [v, 1] in units of",
        "the lander's tilt limit; SMOOTH/ROUGH/ROCKY likewise in units of its clearance.",
        "Roughness: the largest plane-fit residual beyond k_sigma noise sigmas of the",
        "window's noisiest cell ([noise_allowance]; hazard/noise_roughness.py).",
        "Decision: a cell is landable where T >= landing_threshold and every cell within",
        "margin_m is too (the T windows span the lander: the footprint is counted there);",
        "[decision] for a lidar's map, [decision_dem] for a DEM's own map (hazard --dem:",
        "every post, no noise, no margin), fitted with the chosen sets on the calibration",
        "terrains.",
        f"Grid search over u in {list(U_GRID)}, v = u + {list(V_STEPS)} "
        f"({len(candidates()) ** 2} set shapes),",
        f"noise allowances k_sigma {list(NOISE_K_SIGMAS)}, "
        f"margins {list(MARGINS_M)} m, thresholds {threshold_grid(t_plateaus())[0]:g} to "
        f"{threshold_grid(t_plateaus())[-1]:g} (off the plateau values) ({f.n_candidates} "
        "candidates).",
        "Objective: the largest smallest recall over the calibration groups (kind x noise)",
        "of the landable calls against the lander-contact truth, subject to",
        floor_text() + ".",
        f"Lander: {lander.describe()}.",
        f"Calibration suite ({len(cal)} cases): kinds {', '.join(KINDS)} and "
        + ", ".join(sorted({c.terrain for c in cal} - set(KINDS))) + "; seeds 11, 12; "
        "altitudes 100, 200 m;",
        f"lidar range noise {', '.join(f'{n:g}' for n in NOISE_LEVELS_M)} m; {LIDAR_BEAMS}^2 "
        f"beams over {LIDAR_FOV_DEG:g} deg, {TERRAIN_CELLS}^2 terrains at {TERRAIN_CELL_M:g} m "
        f"(the fine-rock mixture at {FINE_CELL_M:g} m).",
        f"Chosen: slope u = {f.u_slope:g}, v = {f.v_slope:g}; roughness u = {f.u_rough:g}, "
        f"v = {f.v_rough:g}; noise allowance k_sigma {f.noise_k_sigma:g}; landing_threshold "
        f"{f.decision.landing_threshold:g}, margin "
        f"{f.decision.margin_m:g} m; on a DEM's own map landing_threshold "
        f"{f_dem.decision.landing_threshold:g}, margin {f_dem.decision.margin_m:g} m.",
        f"Held-out suite ({len(held_out_cases)} cases, never fitted on): "
        + "; ".join(sorted({c.terrain for c in held_out_cases})) + ".",
        REPRODUCIBILITY_NOTE,
        "",
        "Scores, calibration: per group [precision floor, precision, recall] of the chosen: "
        + json.dumps({k: [round(f.floors[k], 4), round(p, 4), round(r, 4)]
                      for k, (p, r) in sorted(f.scores.items())}),
        "Scores, held out, calibrated: " + json.dumps(held_out.summary(), sort_keys=True),
        "Scores, held out, table1-paper on its SAFE class: "
        + json.dumps(paper.summary(), sort_keys=True),
        "Scores, held-out targets met: " + json.dumps(met, sort_keys=True),
        "Scores, held out, a DEM's own map: " + json.dumps(v_dem.summary(), sort_keys=True),
    ]
    return doc, rule_base_toml(doc, wrap_header(header))


def scan_suites(cal: Sequence[Case], held: Sequence[Case], lander: LanderSpec,
                progress: bool = False) -> tuple[list, list]:
    """The case data of both suites (one lidar and one radar scan per case)."""
    from tqdm import tqdm

    bar = tqdm(total=len(cal) + len(held), desc="calibrate: scanning", unit="case",
               disable=not (progress and sys.stderr.isatty()), leave=False)
    out = []
    for suite in (cal, held):
        rows = []
        for c in suite:
            rows.append(case_data(c, lander))
            bar.update()
        out.append(rows)
    bar.close()
    return out[0], out[1]


@dataclass(frozen=True)
class GroundCalibration:
    """Both ground-sensor calibrations of one scan of the suites: ``(toml_text, fit,
    calibrated validation, paper-reading validation)`` of Table I (the lidar) and of the
    radar (:mod:`landsight.studies.calibration.radar`), and the held-out cases."""

    table1: tuple
    radar: tuple
    held_out: list
    dem: tuple = ()  # (fit, validation) of a DEM's own map's decision


def calibrate_ground(held_out_dems: Sequence[str | Path] = (), quick: bool = False,
                     lander: LanderSpec | None = None, progress: bool = False
                     ) -> GroundCalibration:
    """Scan both suites once, fit and validate Table I and the radar's rule base."""
    from tqdm import tqdm

    from landsight.renderers.backend import set_variant
    from landsight.studies.calibration.radar import radar_calibration

    set_variant()
    lander = lander or LanderSpec()
    cal, held = quick_suites() if quick else (calibration_suite(), held_out_suite(held_out_dems))
    if quick:
        held = held + [Case("dem", 0, 150.0, 0.05, dem=str(Path(d).resolve()), post_m=0.5)
                       for d in held_out_dems]
    cal_data, held_data = scan_suites(cal, held, lander, progress)
    with tqdm(total=len(candidates()) ** 2, desc="calibrate: fitting", unit="shape",
              disable=not (progress and sys.stderr.isatty()), leave=False) as fbar:
        f = fit(cal_data, lander, progress=fbar.update)
    paper_doc = rule_base_file("table1-paper").data
    fitted = fitted_document(f)
    v_cal = validate(held_data, fitted, f.decision, "table1 (calibrated)",
                     lander)
    v_paper = validate(held_data, paper_doc, DEFAULT_DECISION, "table1-paper", lander)
    f_dem = fit_dem_decision(cal_data, lander, f.params)
    v_dem = validate(held_data, fitted, f_dem.decision,
                     "table1 on the DEM's own map", lander, sensor="dem")
    _, text = calibrated_document(f, v_cal, v_paper, held, lander, f_dem, v_dem)
    radar = radar_calibration(cal_data, held_data, held, lander)
    if quick:
        mark = "# QUICK SUITE (a trial run, not the shipped calibration)\n"
        text, radar = mark + text, (mark + radar[0], *radar[1:])
    return GroundCalibration((text, f, v_cal, v_paper), radar, list(held), (f_dem, v_dem))


def run_calibration(held_out_dems: Sequence[str | Path] = (), quick: bool = False,
                    lander: LanderSpec | None = None, progress: bool = False):
    """Table I alone (:func:`calibrate_ground`): ``(toml_text, fit, calibrated_validation,
    paper_validation, held_out_cases)``."""
    g = calibrate_ground(held_out_dems, quick, lander, progress)
    return (*g.table1, g.held_out)
