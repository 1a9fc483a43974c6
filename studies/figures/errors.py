"""The report's figures of hazard-map error against ground truth (paper section III).

* :func:`figure_error_curves`: missed-hazard and false-alarm rates and mean certainty
  per sensor and fused against a swept physical parameter (sun elevation, altitude, ...);
* :func:`figure_shadow`: truly safe cells called not safe, in shadow and lit, against
  sun elevation (camera and fused), the weakness named in paper II-C;
* :func:`figure_error_bars`: for a study without such a parameter (suite x targets x
  seeds), the same rates per group as bars with 95 % Wilson intervals.

Rates at one x value (or in one group) are pooled over samples by cell counts (sum of
errors / sum of cells, :func:`landsight.studies.aggregate.pool`); the band of a curve
shows the range of the per-sample rates. Groups (non-numeric swept keys) get their own
line style.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from landsight.studies.aggregate import add_wilson, order_of, ordered, pool
from landsight.studies.figures.counts import RateBarPanel, plot_rate_bars
from landsight.studies.figures.curves import Curve, CurvePanel, plot_curve_panels
from landsight.studies.figures.item import FigureItem, write_figure
from landsight.studies.figures.style import GROUP_LINESTYLES, GROUP_MARKERS
from landsight.studies.results import StudyResults, group_label, param_label, sweep_roles

#: The error scores of a map: record key, panel title and y label.
ERROR_METRICS = (("missed_hazard_rate", "Missed-hazard rate", "truly unsafe cells called SAFE"),
                 ("false_alarm_rate", "False-alarm rate", "truly safe cells called not SAFE"),
                 ("certainty", "Mean certainty", "certainty factor (0..1)"))
#: Lighting of truly safe cells in the shadow figure: line style and marker.
_LIGHTING = (("shadowed", "-", "o"), ("lit", "--", "s"))


def _pooled_by_group(res: StudyResults, groups: list[str], by: list[str],
                     orders: dict) -> tuple[pd.DataFrame, list[tuple]]:
    """``res.scores`` pooled per group of ``groups`` and ``by``, sorted by ``orders``.

    The group of a row is ``_g``, its rank among the study's groups (ordered by their
    text); the group's values are in its columns. ``value`` is the pooled rate (the mean
    for certainty) and ``n_cells`` the cells it is over (every known cell for certainty).
    Returns the rows and the distinct group tuples in rank order.
    """
    ranks, distinct = order_of(res.group_keys(groups))
    scores = res.scores.assign(_g=np.asarray(ranks, dtype=np.int64)[res.scores["sample"]])
    p = pool(scores, ["_g", *by])
    mean = p["metric"] == "certainty"
    p["value"] = p["mean"].where(mean, p["rate"])
    p["n_cells"] = p["count_total"].where(mean, p["cells"])
    for j, g in enumerate(groups):
        p[g] = pd.Series([distinct[r][j] for r in p["_g"]], index=p.index, dtype=object)
    return ordered(p, orders), distinct


def _curve(label: str, part: pd.DataFrame, x_key: str, sensor: str, **style) -> Curve:
    """One curve through the pooled points of ``part`` (in its row order), with the range
    of the per-sample values as a band where that range is not a point."""
    lo, hi = part["sample_min"].to_numpy(float), part["sample_max"].to_numpy(float)
    band = bool(np.any(hi != lo))
    return Curve(label=label, x=part[x_key].to_numpy(float), y=part["value"].to_numpy(float),
                 sensor=sensor, lo=lo if band else None, hi=hi if band else None, **style)


def figure_error_curves(res: StudyResults, x_key: str, out_dir: Path) -> FigureItem:
    """Missed-hazard rate, false-alarm rate and mean certainty per sensor vs ``x_key``."""
    groups = list(sweep_roles(res.params).groups)
    series = [*res.sensors, "fused"]
    metrics = [m for m, _, _ in ERROR_METRICS]
    p, distinct = _pooled_by_group(res, groups, [x_key, "map", "metric"],
                                   {"metric": metrics, "_g": None, "map": series, x_key: None})
    panels = []
    for metric, title, ylabel in ERROR_METRICS:
        curves = []
        for (gi, sensor), part in p[p["metric"] == metric].groupby(["_g", "map"], sort=False):
            label = sensor if not groups else f"{sensor}, {group_label(groups, distinct[gi])}"
            curves.append(_curve(label, part, x_key, sensor,
                                 linestyle=GROUP_LINESTYLES[gi % len(GROUP_LINESTYLES)],
                                 marker=GROUP_MARKERS[gi % len(GROUP_MARKERS)]))
        panels.append(CurvePanel(title=title, ylabel=ylabel, curves=curves,
                                 ylim=(-0.02, 1.02)))
    key = f"errors_vs_{x_key.replace('.', '_')}"
    label = param_label(x_key)
    fig = plot_curve_panels(panels, xlabel=label,
                            title=f"Hazard-map error against ground truth vs "
                                  f"{label.split(' (')[0].lower()}")
    table = p.rename(columns={"map": "sensor"})[
        [x_key, "sensor", "metric", "value", "sample_min", "sample_max", "n_samples", "n_cells",
         *groups]]
    png, csv = write_figure(fig, table, out_dir, key)
    n_per = len(res.records) / max(1, len(set(res.params[x_key])))
    caption = (f"Cell-level errors of each sensor's T-hazard map and of the F-hazard map "
               f"against ground truth, per value of {x_key}. Missed-hazard rate: share of "
               f"truly unsafe cells (lander tolerance) classified SAFE; false-alarm rate: share "
               f"of truly safe cells classified not SAFE (UNKNOWN cells excluded); right: mean "
               f"certainty factor over known cells (fused: mean B, eq. 7; no point where the "
               f"sensor saw nothing). Rates are pooled over the samples at each value by cell "
               f"counts (about {n_per:.1f} samples per value)"
               + ("; shaded bands span the per-sample rates" if n_per > 1 else "")
               + (f"; line styles tell {', '.join(groups)} apart" if groups else "") + "."
               + (" Descents are scored at their final step (the error during the descent "
                  "is the figure against altitude)." if res.descents else ""))
    return FigureItem(key, f"Errors against ground truth vs {label}", caption, png, csv)


def figure_shadow(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Truly safe cells called not safe, shadowed vs lit, against sun elevation."""
    x_key = "sun.elevation_deg"
    roles = sweep_roles(res.params)
    if x_key not in roles.x or not any("shadow" in r["metrics"] for r in res.records):
        return None
    groups = list(roles.groups)
    metrics = [f"{cond}_safe_called_unsafe" for cond, _, _ in _LIGHTING]
    p, distinct = _pooled_by_group(res, groups, [x_key, "map", "metric"],
                                   {"_g": None, "map": ["camera", "fused"], "metric": metrics,
                                    x_key: None})
    p["cells"] = p["metric"].str.split("_", n=1).str[0]
    panels = []
    for gi, g in enumerate(distinct):
        curves = []
        for (who, metric), part in p[p["_g"] == gi].groupby(["map", "metric"], sort=False):
            cond, ls, mk = _LIGHTING[metrics.index(metric)]
            curves.append(_curve(f"{who}, {cond} safe cells", part, x_key, who, linestyle=ls,
                                 marker=mk))
        if not curves:  # e.g. a suite without the camera has no shadow scores
            continue
        title = group_label(groups, g) if groups else "all samples"
        panels.append(CurvePanel(title=title, ylabel="share called not SAFE", curves=curves,
                                 ylim=(-0.02, 1.02)))
    if not panels:
        return None
    fig = plot_curve_panels(panels, xlabel=param_label(x_key),
                            title="Shadow misclassification vs sun elevation")
    key = "shadow_vs_sun_elevation"
    table = p.rename(columns={"value": "called_not_safe_rate"})[
        [x_key, "map", "cells", "called_not_safe_rate", "sample_min", "sample_max", "n_samples",
         "n_cells", *groups]]
    png, csv = write_figure(fig, table, out_dir, key)
    caption = ("Among truly safe cells, the share the camera T-hazard map and the F-hazard map "
               "classify as not SAFE, separately for cells in shadow (ground truth from the "
               "renderer's shadow channel) and lit cells. A gap between the solid (shadowed) "
               "and dashed (lit) curves is shadow misread as roughness (paper II-C); it should "
               "grow as the sun gets lower."
               + (f" One panel per {', '.join(groups)}." if groups else ""))
    return FigureItem(key, "Shadow misclassification vs sun elevation", caption, png, csv)


def figure_error_bars(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Missed-hazard and false-alarm rates per sensor and fused, per group, pooled over
    samples by cell counts, with 95 % Wilson intervals (studies without an x axis)."""
    roles = sweep_roles(res.params)
    if roles.x:
        return None
    groups = list(roles.groups)
    series = [*res.sensors, "fused"]
    defs = (("missed_hazard_rate", "Missed-hazard rate",
             "share of truly unsafe cells called SAFE"),
            ("false_alarm_rate", "False-alarm rate",
             "share of truly safe cells called not SAFE"))
    p, distinct = _pooled_by_group(res, groups, ["map", "metric"],
                                   {"metric": [m for m, _, _ in defs], "_g": None, "map": series})
    labels = [group_label(groups, g) if groups else
              ("+".join(res.study.get("config", {}).get("suite", [])) or "all samples")
              for g in distinct]
    panels = []
    for metric, title, ylabel in defs:
        mine = p[p["metric"] == metric]
        k = np.zeros((len(distinct), len(series)), np.int64)
        n = np.zeros_like(k)
        at = (mine["_g"].to_numpy(), [series.index(s) for s in mine["map"]])
        k[at] = mine["errors"].to_numpy()
        n[at] = mine["cells"].to_numpy()
        panels.append(RateBarPanel(title, ylabel, k, n))
    if p.empty or not any(pn.cells.any() for pn in panels):
        return None
    descent = bool(res.descents)
    key = "error_rates_per_group"
    what = "suite" if groups == ["suite"] else ("group" if groups else "")
    fig = plot_rate_bars(panels, labels, series,
                         title="Hazard-map error against ground truth, "
                         + (f"per {what}" if what else "all samples pooled")
                         + (" (final step of each descent)" if descent else ""))
    table = add_wilson(p, "errors", "cells").assign(
        group=[labels[g] for g in p["_g"]]).rename(
        columns={"map": "sensor", "n_scored": "n_samples_scored"})[
        ["group", "sensor", "metric", "errors", "cells", "rate", "wilson95_lo", "wilson95_hi",
         "n_samples", "n_samples_scored", "sample_min", "sample_max"]]
    png, csv = write_figure(fig, table, out_dir, key)
    caption = ("Cell-level errors of each sensor's T-hazard map and of the F-hazard map against "
               "ground truth" + (" at the final step of each descent" if descent else "")
               + (", per " + ", ".join(groups) if groups else
                  ", over the whole study (only replicates swept)")
               + ", pooled over its samples by cell counts (sum of errors / sum of cells; "
                 f"{len(res.records)} samples; other swept parameters "
                 f"({', '.join(roles.replicates) or 'none'}) are pooled). Error bars are 95 % "
                 "Wilson score intervals on those pooled counts: they treat cells as "
                 "independent, which neighbouring cells of one map are not, so they understate "
                 "the sample-to-sample spread (the CSV gives the per-sample range). A sensor "
                 "not in a suite, or that saw no scored cell, has no bar.")
    return FigureItem(key, f"Error rates per {what}" if what else "Error rates, all samples",
                      caption, png, csv)
