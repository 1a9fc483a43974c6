"""The report's figures of descents (a ``[descent]`` study: one frame per step, continuous
retargeting).

* :func:`figure_descent_errors`: the error against altitude during the descent, rates
  and certainty factors per sensor from each sample's step table; the mean over
  descents with its 95 % bootstrap interval as a band, one row of panels per group;
* :func:`figure_descent_tracks`: the trajectories of the selected site over the final
  F-hazard map (paper Fig. 9 at every step).

Descents are split into groups by the swept groups and any swept x parameter: pooling
descents at different sun elevations, say, would mix their errors.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from landsight.studies.report.aggregate import mean_ci, order_of, ordered
from landsight.studies.report.figures.curves import CurvePanel, plot_curve_panels
from landsight.studies.report.figures.errors import BAND_TEXT, score_curve
from landsight.studies.report.figures.item import FigureItem, write_figure
from landsight.studies.report.figures.maps import MapPanel
from landsight.studies.report.figures.tracks import TrackPanel, plot_track_panels
from landsight.studies.report.figures.windows import extent_of, square_view
from landsight.studies.report.results import (
    StudyResults,
    group_label,
    lander_footprint_m,
    sweep_roles,
    target_world_m,
    to_float,
    truthy,
)

#: Most rows (groups) of the error-against-altitude figure; the CSV holds every group.
MAX_DESCENT_ROWS = 6
#: Rate metrics of a descent step row, with panel titles and y labels.
_DESCENT_METRICS = (("landable_precision", "Landable precision",
                     "landable calls truly safe (decision)"),
                    ("landable_recall", "Landable recall", "truly safe cells called landable"),
                    ("missed_hazard_rate", "Missed-hazard rate", "truly unsafe cells called SAFE"),
                    ("false_alarm_rate", "False-alarm rate", "truly safe cells called not SAFE"),
                    ("certainty", "Certainty factor", "mean certainty over known cells"))


def _descent_groups(res: StudyResults) -> tuple[list[str], dict[int, int], list[tuple]]:
    """The keys that split descents into groups, each descent's group rank and the
    distinct groups in rank order."""
    roles = sweep_roles(res.params)
    split = [*roles.groups, *roles.x]
    keys = res.group_keys(split)
    ranks, distinct = order_of([keys[i] for i in res.descents])
    return split, dict(zip(res.descents, ranks, strict=True)), distinct


def _altitude_axis(alts: Sequence[float]) -> str:
    """Log x when the altitudes span a factor 3 or more (the final approach then gets
    room), else linear."""
    a = [v for v in alts if math.isfinite(v) and v > 0]
    return "log" if a and max(a) / min(a) >= 3.0 else "linear"


def figure_descent_errors(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """The landing decision's precision and recall, missed-hazard and false-alarm rates
    and certainty per sensor against altitude during the descents: the mean over descents
    with its bootstrap interval, one row per group."""
    if not res.descents:
        return None
    split, rank, combos = _descent_groups(res)
    series = [*res.sensors, "fused"]
    metrics = [m for m, _, _ in _DESCENT_METRICS]
    d = res.descent_scores
    # a sensor that saw nothing has no rate (NaN) and no certainty (the pipeline writes 0
    # there): no point, not a zero
    seen = np.isfinite(d["value"]) & ((d["metric"] != "certainty") | (d["coverage"] > 0))
    d = d[seen].assign(_g=d["sample"][seen].map(rank))
    p = ordered(mean_ci(d, ["_g", "map", "metric", "altitude_m"]),
                {"_g": None, "metric": metrics, "map": series, "altitude_m": None},
                descending=["altitude_m"])
    if p.empty:
        return None
    n_descents = Counter(rank.values())
    panels = []
    for ci in range(min(len(combos), MAX_DESCENT_ROWS)):
        for metric, title, ylabel in _DESCENT_METRICS:
            mine = p[(p["_g"] == ci) & (p["metric"] == metric)]
            curves = [score_curve(s, part.rename(columns={"mean": "value"}), "altitude_m", s)
                      for s, part in mine.groupby("map", sort=False)]
            panels.append(CurvePanel(title=title, ylabel=ylabel, curves=curves,
                                     ylim=(-0.02, 1.02)))
    key = "descent_errors_vs_altitude"
    xscale = _altitude_axis(p["altitude_m"].tolist())
    fig = plot_curve_panels(panels, xlabel="Altitude above terrain (m)",
                            ncols=len(_DESCENT_METRICS),
                            xscale=xscale, invert_x=True,
                            row_titles=[group_label(split, c) for c in combos[:MAX_DESCENT_ROWS]]
                            if split else None,
                            interval_label=BAND_TEXT.replace("the samples", "the descents").replace(
                                "n = samples", "n = descents"),
                            title="Error against altitude during descent")
    table = p.rename(columns={"map": "sensor"}).assign(
        n_descents=[n_descents[g] for g in p["_g"]],
        **{k: pd.Series([combos[g][j] for g in p["_g"]], dtype=object)
           for j, k in enumerate(split)})[
        ["altitude_m", "sensor", "metric", "mean", "ci_low", "ci_high", "n", "sample_min",
         "sample_max", "n_descents", *split]]
    n_shown = min(len(combos), MAX_DESCENT_ROWS)
    caption = (f"Each step of every descent ({len(res.descents)} descents) scores each sensor's "
               f"T-hazard map and the F-hazard map against ground truth, as the spacecraft "
               f"comes down (altitude decreases to the right"
               f"{', log scale' if xscale == 'log' else ''}). "
               f"Landable precision and recall: the map's landing decision (its calibrated "
               f"landable mask) against the lander-contact truth. "
               f"Missed-hazard rate: share of truly unsafe cells classified SAFE; false-alarm "
               f"rate: share of truly safe cells classified not SAFE (UNKNOWN cells excluded); "
               f"right: each sensor's certainty factor (fused: mean B, eq. 7) over its known "
               f"cells, from the paper's distance rules (Table II). Lines are the mean over "
               f"descents of the per-step values at each altitude (n descents above each "
               f"altitude), shaded bands its 95 % percentile-bootstrap interval over the "
               f"descents (none where n = 1); no point where a sensor saw nothing (e.g. the "
               f"radar below its minimum range)."
               + (f" One row per {', '.join(split)}" + (
                   f" ({n_shown} of {len(combos)} shown; the CSV holds all)"
                   if n_shown < len(combos) else "") + "." if split else "")
               + " The numbers are the samples' descent.csv tables.")
    return write_figure(fig, table, out_dir, key, "Error against altitude during descent",
                        caption)


def choose_descents(res: StudyResults, max_samples: int = 6) -> list[int]:
    """Descents to draw as trajectories: taken in turn from each group, first ones first."""
    _, rank, _ = _descent_groups(res)
    queues = [list(q) for _, q in pd.Series(list(rank)).groupby(list(rank.values()))]
    out: list[int] = []
    while len(out) < max_samples and any(queues):
        for q in queues:
            if q and len(out) < max_samples:
                out.append(q.pop(0))
    return sorted(out)


def _step_rows(res: StudyResults, i: int, split: Sequence[str], target: tuple[float, float],
               shown: bool) -> list[dict]:
    """The table rows of one descent: one per step."""
    rows = []
    for st in res.steps[i]:
        ok = truthy(st.get("site.found"))
        rows.append({"sample_id": res.records[i]["sample_id"],
                     **{k: res.params[k][i] for k in split},
                     "step": int(to_float(st.get("step"))), "t_s": to_float(st.get("t_s")),
                     "altitude_m": to_float(st.get("altitude_m")),
                     "nadir_x_m": to_float(st.get("x_m")), "nadir_y_m": to_float(st.get("y_m")),
                     "target_x_m": to_float(st.get("target_x_m")),
                     "target_y_m": to_float(st.get("target_y_m")), "site_found": ok,
                     "site_x_m": to_float(st.get("site.x_m")) if ok else float("nan"),
                     "site_y_m": to_float(st.get("site.y_m")) if ok else float("nan"),
                     "site_truly_safe": truthy(st.get("site.truly_safe")) if ok else False,
                     "initial_target_x_m": target[0], "initial_target_y_m": target[1],
                     "shown": shown})
    return rows


def _final_map(res: StudyResults, i: int) -> MapPanel | None:
    """The final F-hazard map of a descent (the last step's ``fused.exr``), if written."""
    from landsight.core.exr import read_exr
    from landsight.scenes.grid import GeoGrid

    fused = res.sample_dir(res.records[i]["sample_id"]) / "fused.exr"
    if not fused.is_file():
        return None
    ch, meta = read_exr(fused)
    unk = ch.get("unknown", np.zeros_like(ch["H"])) > 0.5
    return MapPanel("final F-hazard", ch["H"], kind="hazard", unknown=unk,
                    extent=extent_of(GeoGrid.from_dict(meta["grid"])))


def figure_descent_tracks(res: StudyResults, out_dir: Path, max_samples: int = 6
                          ) -> FigureItem | None:
    """The site selected at every step of the descents over the final F-hazard map."""
    idx = res.descents
    if not idx:
        return None
    split = _descent_groups(res)[0]
    shown = choose_descents(res, max_samples)
    rows, panels = [], []
    n_safe = n_found = 0
    for i in idx:
        rec = res.records[i]
        steps = res.steps[i]
        cfg = rec.get("config", {})
        tx, ty = target_world_m(rec) if "target_x_m" in cfg.get("site", {}) else (
            to_float(steps[0].get("target_x_m")), to_float(steps[0].get("target_y_m")))
        found = truthy(steps[-1].get("site.found"))
        safe = truthy(steps[-1].get("site.truly_safe")) if found else None
        n_found += bool(found)
        n_safe += bool(safe)
        mine = _step_rows(res, i, split, (tx, ty), i in shown)
        rows += mine
        if i not in shown:
            continue
        sx, sy, nx, ny, alt = (np.array([r[c] for r in mine]) for c in
                               ("site_x_m", "site_y_m", "nadir_x_m", "nadir_y_m", "altitude_m"))
        foot = lander_footprint_m(cfg)
        # zoomed on the track: retargeting moves the site by metres, the map spans hundreds
        view = square_view([tx, *sx[np.isfinite(sx)]], [ty, *sy[np.isfinite(sy)]],
                           margin_frac=0.15, min_side_m=max(12.0, 6 * foot))
        label = group_label(split, tuple(res.params[k][i] for k in split)) if split else ""
        verdict = {True: "final site truly safe", False: "final site NOT safe",
                   None: "no final site"}[safe]
        panels.append(TrackPanel(
            title=f"{rec['sample_id']}" + (f" ({label})" if label else "") + f"\n{verdict}",
            site_x_m=sx, site_y_m=sy, altitude_m=alt, target_xy_m=(tx, ty),
            final_truly_safe=safe, footprint_m=foot, background=_final_map(res, i), view=view,
            nadir_x_m=nx, nadir_y_m=ny))
    key = "descent_tracks"
    fig = plot_track_panels(panels, title="Descent trajectories: site selected at each step")
    caption = (f"Continuous retargeting during the descent: the landing site selected at each "
               f"step (dots coloured by the altitude of that step, joined in step order), the "
               f"initial target (blue cross) and the final site with the lander footprint ring "
               f"(green circle: truly safe over the whole footprint; vermillion cross: not). The "
               f"background is the sample's final F-hazard map (the last step's fused.exr; "
               f"UNKNOWN in dark red, pale blue outside the map), zoomed onto the track. "
               f"{n_safe} of "
               f"{len(idx)} descents ended on a truly safe site ({n_found} found a site at the "
               f"last step). Shown: {len(shown)} of {len(idx)} descents"
               + (f", taken in turn from each {', '.join(split)}" if split else "")
               + "; the CSV holds every step of every descent.")
    return write_figure(fig, rows, out_dir, key, "Descent trajectories", caption)
