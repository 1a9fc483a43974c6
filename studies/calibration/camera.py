"""Calibration of the camera's eq. 1 rule sets against the lander-contact truth.

Howard & Seraji 2004, section II-C: the camera's T-hazard comes from the local
intensity standard deviation V (eq. 1) and four sets the paper gives no numbers for.
The fit mirrors :mod:`landsight.studies.calibration.lidar` for the lidar, in the image:

Data
    Each case is a procedural terrain under a sun elevation, one nadir frame from
    ``altitude_m`` (the study camera: 256 px over 50 deg, 4 samples per pixel), V over the
    lander footprint in pixels at the nadir ground sample distance (the pipeline's
    window), and the contact truth at each pixel's hit point.
Model
    ``SMOOTH = [p, p + d]``, ``ROUGH = [p, p + d, p + 2d]``, ``VERY-ROUGH = [p + d,
    p + 2d, p + 3d]``, ``ROCKY = [p + 2d, p + 3d]``, in units of the image's white level
    (:func:`landsight.hazard.thazard.default_intensity_scale`); ``camera-paper`` keeps the
    previous hand-set shapes.
Objective
    As for the lidar (:mod:`landsight.studies.calibration.decision`), with the landing
    threshold fitted beside ``(p, d)``: a pixel is landable where ``T >= threshold``
    (the eq. 1 window spans the lander: the footprint is counted there, once); groups are
    kind x sun elevation. A camera sees no tilt, so where no candidate reaches the
    precision target the group's floor is what the best reaches.
Validation
    Held-out seeds and sun elevations, through :func:`landsight.hazard.thazard.camera_hazard`.
"""

from __future__ import annotations

import itertools
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from landsight.fusion.plateaus import t_plateaus
from landsight.hazard.lander import LanderSpec
from landsight.hazard.landing import DECISION_TABLE, DEFAULT_DECISION, LandingDecision
from landsight.hazard.rulebases import rule_base_file
from landsight.studies.calibration.decision import (
    Counts,
    choose,
    floor_text,
    group_matrix,
    threshold_counts,
    threshold_grid,
)
from landsight.studies.calibration.repro import REPRODUCIBILITY_NOTE
from landsight.studies.calibration.rulebase_toml import rule_base_toml, wrap_header
from landsight.studies.calibration.validate import GroupScores, group_scores

if TYPE_CHECKING:  # for annotations only
    from landsight.renderers.frame import CameraFrame

#: Grid of the first breakpoint and the spacing, in units of the white level.
P_GRID = tuple(round(0.02 * k, 2) for k in range(1, 16))
D_GRID = tuple(round(0.01 * k, 2) for k in range(2, 11))
CAMERA_PX = 256
CAMERA_FOV_DEG = 50.0
CAMERA_SPP = 4
KINDS = ("default", "rockfield", "craters", "cliff", "flat")


@dataclass(frozen=True)
class CameraCase:
    kind: str
    seed: int
    altitude_m: float
    sun_elevation_deg: float

    @property
    def group(self) -> str:
        """Kind and sun elevation: the unit of every target."""
        return f"{self.kind} @sun {self.sun_elevation_deg:g} deg"

    @property
    def label(self) -> str:
        return (f"{self.kind} seed={self.seed} h={self.altitude_m:g} m "
                f"sun={self.sun_elevation_deg:g} deg")


def calibration_suite() -> list[CameraCase]:
    """Every kind, two seeds, two altitudes, three sun elevations (60 cases)."""
    return [CameraCase(k, s, a, e) for k in KINDS for s in (11, 12) for a in (100.0, 200.0)
            for e in (15.0, 30.0, 60.0)]


def held_out_suite() -> list[CameraCase]:
    """Other seeds, another altitude and sun elevations between the fitted ones."""
    return [CameraCase(k, s, 150.0, e) for k in KINDS for s in (21, 22) for e in (20.0, 45.0)]


@dataclass(frozen=True, eq=False)
class CameraData:
    case: CameraCase
    v_rel: np.ndarray  # V / white level
    unknown: np.ndarray
    truth_safe: np.ndarray
    evaluated: np.ndarray
    footprint_px: float
    image: CameraFrame | None = field(repr=False, default=None)
    window_px: int = 0
    scale: float = 1.0


def case_data(case: CameraCase, lander: LanderSpec) -> CameraData:
    from landsight.fusion.site import disc_kernel, footprint_minimum
    from landsight.hazard.image_roughness import intensity_std
    from landsight.hazard.thazard import default_intensity_scale
    from landsight.hazard.truth import ground_truth
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose
    from landsight.scenes.procedural import generate
    from landsight.scenes.sun import Sun
    from landsight.studies.sensors.camera import odd_window_px as _odd

    terrain = generate(case.kind, seed=case.seed, size_cells=384, cell_size_m=0.5)
    truth = ground_truth(terrain, lander)
    ts = build_scene(terrain, Sun(case.sun_elevation_deg, 135.0))
    cam = CameraModel.from_fov(CAMERA_FOV_DEG, CAMERA_PX)
    cx, cy = terrain.grid.center_m
    ground = float(np.median(terrain.elevation_m[terrain.valid_mask]))
    frame = render_frame(ts, cam, Pose(cx, cy, ground + case.altitude_m),
                         settings=RenderSettings(spp=CAMERA_SPP, seed=case.seed))
    gsd = case.altitude_m * cam.ifov_mrad * 1e-3
    window = _odd(lander.footprint_m / gsd)
    unknown = ~frame.valid
    v, v_unknown = intensity_std(frame.dn.astype(np.float64), window, unknown=unknown)
    scale = default_intensity_scale(frame.dn, unknown)
    pos = frame.position_world_m
    r, c = terrain.grid.rc_of(pos[..., 0], pos[..., 1])
    inside = frame.valid & (r >= 0) & (r < terrain.grid.rows) & (c >= 0) & \
        (c < terrain.grid.cols)
    rr, cc = np.where(inside, r, 0), np.where(inside, c, 0)
    truth_known = inside & ~truth.unknown[rr, cc]
    safe = truth_known & truth.safe[rr, cc]
    kernel = disc_kernel(lander.footprint_m / gsd, 1.0)
    whole = footprint_minimum((~v_unknown).astype(np.float32), kernel, 0.0) > 0.5
    return CameraData(case, np.where(v_unknown, 0.0, v / scale), v_unknown, safe,
                      truth_known & whole, lander.footprint_m / gsd, image=frame,
                      window_px=window, scale=scale)


def camera_document(p: float, d: float) -> dict:
    doc = rule_base_file("camera-paper").data
    s = doc["inputs"]["intensity_std"]["sets"]
    s["SMOOTH"] = {"type": "left_shoulder", "points": [p, p + d]}
    s["ROUGH"] = {"type": "triangle", "points": [p, p + d, p + 2 * d]}
    s["VERY-ROUGH"] = {"type": "triangle", "points": [p + d, p + 2 * d, p + 3 * d]}
    s["ROCKY"] = {"type": "right_shoulder", "points": [p + 2 * d, p + 3 * d]}
    for k in s:
        s[k]["points"] = [round(x, 6) for x in s[k]["points"]]
    return doc


def _table(doc: dict, n: int = 2001, top: float = 1.0):
    from landsight.hazard.fuzzy.rules import RuleBase

    rb = RuleBase.from_dict(doc, params={"intensity_scale": 1.0})
    g = np.linspace(0.0, top, n)
    return g, np.asarray(rb.infer({"intensity_std": g}, keep_strengths=False).output)


def score(calls: np.ndarray, d: CameraData) -> GroupScores:
    return group_scores(calls, d.truth_safe, d.evaluated)


@dataclass(frozen=True)
class CameraFit:
    p: float
    d: float
    decision: LandingDecision
    scores: dict  # group -> (precision, recall)
    floors: dict  # group -> precision floor
    n_candidates: int


def fit(data: Sequence[CameraData]) -> CameraFit:
    """The objective of :mod:`landsight.studies.calibration.decision` over ``(p, d)`` and
    the threshold grid (groups: kind x sun elevation); no margin."""
    thresholds = threshold_grid(t_plateaus())
    names = sorted({x.case.group for x in data})
    keys, ps, rs = [], [], []
    for p, d in itertools.product(P_GRID, D_GRID):
        g, t = _table(camera_document(p, d))
        groups: dict[str, Counts] = {}
        for x in data:
            values = np.where(x.unknown, np.nan, np.interp(x.v_rel, g, t))
            c = threshold_counts(values, x.truth_safe, x.evaluated, thresholds)
            groups[x.case.group] = groups[x.case.group] + c if x.case.group in groups else c
        pm, rm = group_matrix(groups, names)
        keys += [((p, d), k) for k in range(len(thresholds) - 1, -1, -1)]
        ps.append(pm[::-1])
        rs.append(rm[::-1])
    pm, rm = np.concatenate(ps), np.concatenate(rs)
    choice = choose(pm, rm)
    (p, d), k = keys[choice.index]
    i = choice.index
    return CameraFit(p, d, LandingDecision(float(thresholds[k]), source="camera.toml"),
                     {g: (float(pm[i, j]), float(rm[i, j])) for j, g in enumerate(names)},
                     dict(zip(names, map(float, choice.floors), strict=True)),
                     choice.n_candidates)


def validate(data: Sequence[CameraData], doc: dict, decision: LandingDecision,
             lander: LanderSpec) -> dict:
    """Landable-call scores per group through :func:`landsight.hazard.thazard.camera_hazard`
    and the map's landable mask."""
    from landsight.hazard.fuzzy.rules import RuleBase
    from landsight.hazard.thazard import camera_hazard

    out: dict[str, GroupScores] = {}
    for x in data:
        frame = x.image
        rb = RuleBase.from_dict(doc, params={"intensity_scale": x.scale})
        hz = camera_hazard(frame.dn, frame.image_grid(),
                           unknown=~frame.valid, window_px=x.window_px, lander=lander,
                           rule_base=rb, intensity_scale=x.scale, keep_strengths=False,
                           decision=decision)
        g = x.case.group
        out[g] = out.get(g, GroupScores()) + score(hz.landable(), x)
    return out


def run_camera_calibration(lander: LanderSpec | None = None, progress: bool = False,
                           quick: bool = False):
    """Fit and validate; return ``(toml_text, fit, held_out_scores, paper_scores)``."""
    from landsight.renderers.backend import set_variant, thread_count

    set_variant()
    with thread_count(1):  # bit-identical renders: the same command writes the same file
        return _run(lander or LanderSpec(), progress, quick)


def _run(lander: LanderSpec, progress: bool, quick: bool):
    from tqdm import tqdm

    cal, held = calibration_suite(), held_out_suite()
    if quick:
        cal = [c for c in cal if c.seed == 11 and c.altitude_m == 100.0 and
               c.sun_elevation_deg == 30.0 and c.kind in ("default", "flat")]
        held = [c for c in held if c.seed == 21 and c.sun_elevation_deg == 45.0
                and c.kind in ("default", "flat")]
    bar = tqdm(total=len(cal) + len(held), desc="calibrate camera: rendering", unit="case",
               disable=not (progress and sys.stderr.isatty()), leave=False)
    cal_d, held_d = [], []
    for c in cal:
        cal_d.append(case_data(c, lander))
        bar.update()
    for c in held:
        held_d.append(case_data(c, lander))
        bar.update()
    bar.close()
    f = fit(cal_d)
    doc = camera_document(f.p, f.d)
    v_cal = validate(held_d, doc, f.decision, lander)
    v_paper = validate(held_d, rule_base_file("camera-paper").data, DEFAULT_DECISION, lander)
    doc["name"] = "camera"
    doc["description"] = ("Howard & Seraji 2004 II-C: intensity roughness V -> T-hazard "
                          "(camera), sets and landing decision calibrated against the "
                          "lander-contact truth")
    doc[DECISION_TABLE] = {"landing_threshold": f.decision.landing_threshold,
                           "margin_m": 0.0}

    def summary(groups):
        return {k: v.summary() for k, v in sorted(groups.items())}

    header = [
        "Howard & Seraji 2004, section II-C: camera T-hazard from the local intensity",
        "standard deviation V (eq. 1), in units of the image's white level (`intensity_scale`,",
        "a robust white level of each image). The rules are the paper's; the set breakpoints",
        "and the landing decision are CALIBRATED by `landsight calibrate --rules camera`",
        "(studies/calibration/camera.py) - rerun the command rather than editing. The previous",
        "hand-set shapes stay as `camera-paper`.",
        "",
        "Method: SMOOTH [p, p+d], ROUGH [p, p+d, p+2d], VERY-ROUGH [p+d, p+2d, p+3d], ROCKY",
        f"[p+2d, p+3d]; grid p in {list(P_GRID)}, d in {list(D_GRID)};",
        "a pixel is landable where T >= landing_threshold (the eq. 1 window spans the",
        f"lander); thresholds off the plateau values ({f.n_candidates} candidates).",
        "Objective: the largest smallest recall over the calibration groups (kind x sun",
        "elevation) of the landable calls against the lander-contact truth at each pixel's",
        "hit point, subject to", floor_text() + ".",
        f"Lander: {lander.describe()}.",
        f"Calibration suite ({len(cal)} cases): kinds {', '.join(KINDS)}; seeds 11, 12; "
        "altitudes 100, 200 m;",
        f"sun elevations 15, 30, 60 deg (azimuth 135); nadir {CAMERA_PX} px over "
        f"{CAMERA_FOV_DEG:g} deg, {CAMERA_SPP} spp, Lambert.",
        f"Chosen: p = {f.p:g}, d = {f.d:g}; landing_threshold "
        f"{f.decision.landing_threshold:g}.",
        f"Held-out suite ({len(held)} cases, never fitted on): seeds 21, 22; altitude 150 m; "
        "sun 20, 45 deg.",
        REPRODUCIBILITY_NOTE,
        "",
        "Scores, calibration: per group [precision floor, precision, recall] of the chosen: "
        + json.dumps({k: [round(f.floors[k], 4), round(p, 4), round(r, 4)]
                      for k, (p, r) in sorted(f.scores.items())}),
        "Scores, held out, calibrated: " + json.dumps(summary(v_cal)),
        "Scores, held out, camera-paper on its SAFE class: " + json.dumps(summary(v_paper)),
    ]
    if quick:
        header.insert(0, "QUICK SUITE (a trial run, not the shipped calibration)")
    return rule_base_toml(doc, wrap_header(header)), f, v_cal, v_paper
