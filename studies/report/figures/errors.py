"""The report's figures of hazard-map error against ground truth (paper section III).

* :func:`figure_error_curves`: missed-hazard and false-alarm rates and mean certainty
  per sensor and fused against a swept physical parameter (sun elevation, altitude, ...);
* :func:`figure_shadow`: truly safe cells called not safe, in shadow and lit, against
  sun elevation (camera and fused), the weakness named in paper II-C;
* :func:`figure_error_bars`: for a study without such a parameter (suite x targets x
  seeds), the same rates per group as bars.

A point (or bar) is the mean of the per-sample scores of the samples that share its
swept values, i.e. its replicates (:func:`landsight.studies.report.aggregate.pool`), with a
95 % percentile bootstrap interval of that mean (NaN, no band, for a single sample) and
``n``, the samples it is over. Every other swept parameter that varies draws one row of
small multiples (:mod:`landsight.studies.report.figures.facets`); the series of an axes are
the sensors and the fused map, four at most.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from landsight.studies.experiment.metrics import MIN_FOR_INTERVAL
from landsight.studies.report.aggregate import N_RESAMPLES, interval_label, ordered, pool
from landsight.studies.report.figures.counts import RateBarPanel, plot_rate_bars
from landsight.studies.report.figures.curves import Curve, CurvePanel, plot_curve_panels
from landsight.studies.report.figures.facets import (
    MAX_FACET_ROWS,
    Split,
    facet_note,
    row_titles,
    split_by,
)
from landsight.studies.report.figures.item import FigureItem, write_figure
from landsight.studies.report.results import StudyResults, param_label, sweep_roles

#: The error scores of a map: record key, panel title and y label.
ERROR_METRICS = (("landable_precision", "Landable precision",
                  "landable calls truly safe (decision)"),
                 ("landable_recall", "Landable recall", "truly safe cells called landable"),
                 ("missed_hazard_rate", "Missed-hazard rate", "truly unsafe cells called SAFE"),
                 ("false_alarm_rate", "False-alarm rate", "truly safe cells called not SAFE"),
                 ("certainty", "Mean certainty", "certainty factor (0..1)"))
#: Lighting of truly safe cells in the shadow figure: line style and marker.
_LIGHTING = (("shadowed", "-", "o"), ("lit", "--", "s"))
#: What the bands of a curve of map scores are.
BAND_TEXT = (f"shaded: 95 % CI of the mean over the samples at each point (percentile "
             f"bootstrap, {N_RESAMPLES} resamples) where n >= {MIN_FOR_INTERVAL}, the range "
             "of the samples where fewer; n = samples; no band where n = 1")
#: The columns of a figure CSV of pooled map scores, after the swept keys.
SCORE_COLUMNS = ["sensor", "metric", "value", "ci_low", "ci_high", "n", "n_samples",
                 "pooled_rate", "n_cells", "sample_min", "sample_max"]


def pooled_scores(res: StudyResults, facets: Split, by: list[str], orders: dict
                  ) -> pd.DataFrame:
    """``res.scores`` pooled per facet (``_f``, its rank in ``facets``) and ``by``, sorted
    by ``orders``, with the facet's swept values in their columns.

    ``value`` is the mean of the per-sample scores, ``pooled_rate`` the rate over the
    pooled cells (errors / cells; the mean for certainty) and ``n_cells`` the cells
    (every known cell for certainty).
    """
    scores = res.scores.assign(_f=facets.ranks[res.scores["sample"].to_numpy()])
    p = pool(scores, ["_f", *by])
    mean = p["metric"] == "certainty"
    p["value"] = p["mean"]
    p["pooled_rate"] = p["mean"].where(mean, p["rate"])
    p["n_cells"] = p["count_total"].where(mean, p["cells"])
    for j, k in enumerate(facets.keys):
        p[k] = pd.Series([facets.combos[r][j] for r in p["_f"]], index=p.index, dtype=object)
    return ordered(p, orders)


def score_curve(label: str, part: pd.DataFrame, x_key: str, sensor: str, **style) -> Curve:
    """One curve through the pooled points of ``part`` (in its row order): the mean, its
    bootstrap interval as a band and the samples per point; the fused map wide and
    underneath (it often equals one sensor's curve)."""
    fused = sensor == "fused"
    style = {"linewidth": 2.8 if fused else None, "zorder": 1.8 if fused else None,
             "marker": "s" if fused else "o", **style}
    return Curve(label=label, x=part[x_key].to_numpy(float), y=part["value"].to_numpy(float),
                 sensor=sensor, lo=part["ci_low"].to_numpy(float),
                 hi=part["ci_high"].to_numpy(float), n=part["n"].to_numpy(np.int64), **style)


def figure_error_curves(res: StudyResults, x_key: str, out_dir: Path) -> FigureItem:
    """Missed-hazard rate, false-alarm rate and mean certainty per sensor vs ``x_key``,
    one row of panels per combination of the other swept parameters."""
    facets = split_by(res, sweep_roles(res.params).others(x_key))
    series = [*res.sensors, "fused"]
    metrics = [m for m, _, _ in ERROR_METRICS]
    p = pooled_scores(res, facets, [x_key, "map", "metric"],
                      {"_f": None, "metric": metrics, "map": series, x_key: None})
    panels = []
    for f in range(min(len(facets), MAX_FACET_ROWS)):
        for metric, title, ylabel in ERROR_METRICS:
            mine = p[(p["_f"] == f) & (p["metric"] == metric)]
            curves = [score_curve(s, part, x_key, s)
                      for s, part in mine.groupby("map", sort=False)]
            panels.append(CurvePanel(title=title, ylabel=ylabel, curves=curves,
                                     ylim=(-0.02, 1.02)))
    key = f"errors_vs_{x_key.replace('.', '_')}"
    label = param_label(x_key)
    fig = plot_curve_panels(panels, xlabel=label, ncols=len(ERROR_METRICS),
                            interval_label=BAND_TEXT,
                            row_titles=row_titles(facets),
                            title=f"Hazard-map error against ground truth vs "
                                  f"{label.split(' (')[0].lower()}")
    table = p.rename(columns={"map": "sensor"})[[x_key, *facets.keys, *SCORE_COLUMNS]]
    caption = (f"Cell-level errors of each sensor's T-hazard map and of the F-hazard map "
               f"against ground truth, per value of {x_key}. Missed-hazard rate: share of "
               f"truly unsafe cells (lander tolerance) classified SAFE; false-alarm rate: share "
               f"of truly safe cells classified not SAFE (UNKNOWN cells excluded); landable "
               f"precision and recall: of the map's landing decision (its landable cells, what "
               f"site selection qualifies on the fused map); last: mean "
               f"certainty factor over known cells (fused: mean B, eq. 7; no point where the "
               f"sensor saw nothing). Each point is the mean of the per-sample values of the "
               f"samples at that value (its replicates; n above each x), the band "
               + interval_label(p) + " (none where n = 1). The CSV also gives the "
               "rate pooled over the cells (pooled_rate)."
               + facet_note(facets)
               + (" Descents are scored at their final step (the error during the descent "
                  "is the figure against altitude)." if res.descents else ""))
    return write_figure(fig, table, out_dir, key, f"Errors against ground truth vs {label}",
                        caption)


def figure_shadow(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Truly safe cells called not safe, shadowed vs lit, against sun elevation, one
    panel per combination of the other swept parameters."""
    x_key = "sun.elevation_deg"
    roles = sweep_roles(res.params)
    if x_key not in roles.x or not any("shadow" in r["metrics"] for r in res.records):
        return None
    facets = split_by(res, roles.others(x_key))
    metrics = [f"{cond}_safe_called_unsafe" for cond, _, _ in _LIGHTING]
    p = pooled_scores(res, facets, [x_key, "map", "metric"],
                      {"_f": None, "map": ["camera", "fused"], "metric": metrics, x_key: None})
    p["cells"] = p["metric"].str.split("_", n=1).str[0]
    panels, without = [], []
    for f in range(min(len(facets), MAX_FACET_ROWS)):
        curves = []
        for (who, metric), part in p[p["_f"] == f].groupby(["map", "metric"], sort=False):
            cond, ls, mk = _LIGHTING[metrics.index(metric)]
            # the shadowed curve rests on few cells: say how many at each point
            labels = ([f"{int(c)} cells" if c else "no shadowed safe cell"
                       for c in part["count_total"]] if cond == "shadowed" else None)
            curves.append(score_curve(f"{who}, {cond} safe cells", part, x_key, who,
                                      linestyle=ls, marker=mk, point_labels=labels,
                                      linewidth=None, zorder=None))
        if curves:
            panels.append(CurvePanel(title=facets.label(f, "all samples"),
                                     ylabel="share called not SAFE", curves=curves,
                                     ylim=(-0.02, 1.02)))
        else:  # e.g. a suite without the camera
            without.append(facets.label(f))
    if not panels:
        return None
    fig = plot_curve_panels(panels, xlabel=param_label(x_key), ncols=3,
                            interval_label=BAND_TEXT,
                            title="Shadow misclassification vs sun elevation")
    table = p.rename(columns={"map": "sensor", "count_total": "n_safe_cells_in_condition"})[
        [x_key, *facets.keys, "sensor", "cells", "value", "ci_low", "ci_high", "n",
         "n_samples", "n_safe_cells_in_condition", "pooled_rate", "sample_min", "sample_max"]]
    caption = ("Among truly safe cells, the share the camera T-hazard map and the F-hazard map "
               "classify as not SAFE, separately for cells in shadow (ground truth from the "
               "renderer's shadow channel) and lit cells: mean over the samples at each sun "
               "elevation with its 95 % bootstrap interval. A gap between the solid "
               "(shadowed) and dashed (lit) curves is shadow misread as roughness (paper "
               "II-C); it should grow as the sun gets lower. The numbers beside the shadowed "
               "points are the truly safe cells in shadow, summed over those samples: few, "
               "because the shadows of rocks and crater rims fall mostly on cells the lander "
               "truth already calls unsafe (the rock and the ground within a lander footprint "
               "of it), and fewer as the sun rises and shadows shorten; where none is left "
               "the shadowed curve has no point (said at the top of the axes)."
               + facet_note(facets, "panel")
               + (f" Not drawn, without shadow scores (no camera): {'; '.join(without)}."
                  if without else ""))
    return write_figure(fig, table, out_dir, "shadow_vs_sun_elevation",
                        "Shadow misclassification vs sun elevation", caption)


def figure_error_bars(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Missed-hazard and false-alarm rates per sensor and fused, per group: the mean over
    the group's samples with its bootstrap interval (studies without an x axis)."""
    roles = sweep_roles(res.params)
    if roles.x:
        return None
    groups = split_by(res, roles.groups)
    series = [*res.sensors, "fused"]
    defs = (("missed_hazard_rate", "Missed-hazard rate",
             "share of truly unsafe cells called SAFE"),
            ("false_alarm_rate", "False-alarm rate",
             "share of truly safe cells called not SAFE"))
    p = pooled_scores(res, groups, ["map", "metric"],
                      {"metric": [m for m, _, _ in defs], "_f": None, "map": series})
    suite = "+".join(res.study.get("config", {}).get("suite", [])) or "all samples"
    labels = [groups.label(g, suite) for g in range(len(groups))]
    panels = []
    for metric, title, ylabel in defs:
        mine = p[p["metric"] == metric]
        arrays = {c: np.full((len(groups), len(series)), np.nan) for c in
                  ("value", "ci_low", "ci_high")}
        n = np.zeros((len(groups), len(series)), np.int64)
        at = (mine["_f"].to_numpy(), [series.index(s) for s in mine["map"]])
        for c, a in arrays.items():
            a[at] = mine[c].to_numpy(float)
        n[at] = mine["n"].to_numpy()
        panels.append(RateBarPanel(title, ylabel, n=n, **arrays))
    if p.empty or not any(pn.n.any() for pn in panels):
        return None
    descent = bool(res.descents)
    what = "suite" if roles.groups == ("suite",) else ("group" if roles.groups else "")
    fig = plot_rate_bars(panels, labels, series,
                         interval_label="bars: 95 % bootstrap CI of the mean",
                         title="Hazard-map error against ground truth, "
                         + (f"per {what}" if what else "all samples pooled")
                         + (" (final step of each descent)" if descent else ""))
    table = p.assign(group=[labels[g] for g in p["_f"]]).rename(
        columns={"map": "sensor", "rate": "pooled_rate"})[
        ["group", *groups.keys, "sensor", "metric", "value", "ci_low", "ci_high", "n",
         "n_samples", "errors", "cells", "pooled_rate", "sample_min", "sample_max"]]
    caption = ("Cell-level errors of each sensor's T-hazard map and of the F-hazard map against "
               "ground truth" + (" at the final step of each descent" if descent else "")
               + (", per " + ", ".join(groups.keys) if groups.keys else
                  ", over the whole study (only replicates swept)")
               + ": the mean of the per-sample rates over the samples of each "
                 f"{what or 'study'} (n on each bar; {len(res.records)} samples in all), with "
                 "its 95 % percentile-bootstrap interval over those samples (none where "
                 "n = 1). Pooled (replicates or constant): "
               + (", ".join(roles.replicates) or "none")
               + ". The CSV also gives the rate pooled over the cells (errors / cells). A "
                 "sensor not in a suite, or that saw no scored cell, has no bar.")
    return write_figure(fig, table, out_dir, "error_rates_per_group",
                        f"Error rates per {what}" if what else "Error rates, all samples",
                        caption)
