"""The report's heat maps of a two-parameter sweep (e.g. sun elevation x altitude).

:func:`figure_heatmaps` draws, for two swept x parameters, the fused map's
missed-hazard and false-alarm rates (mean over the samples of a cell with its 95 %
bootstrap interval) and the share of truly safe sites (95 % Wilson interval) as tables
of coloured cells, one row of panels per combination of the other swept parameters.
Each cell gives its value, interval and ``n``; an empty cell says why it is empty.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from landsight.studies.report.aggregate import add_wilson
from landsight.studies.report.figures.errors import pooled_scores
from landsight.studies.report.figures.facets import MAX_FACET_ROWS, facet_note, split_by
from landsight.studies.report.figures.grids import HeatmapPanel, plot_heatmap_panels
from landsight.studies.report.figures.item import FigureItem, write_figure
from landsight.studies.report.results import StudyResults, param_label, sweep_roles

#: The fused-map rates drawn: metric, panel title, what an empty cell lacks.
_RATES = (("missed_hazard_rate", "Fused missed-hazard rate", "n=0: no known,\ntruly unsafe cell"),
          ("false_alarm_rate", "Fused false-alarm rate", "n=0: no known,\ntruly safe cell"))
_SITE = "site_truly_safe"
#: The x parameter preferred along the columns.
SUN_KEY = "sun.elevation_deg"


def _cell_text(value: float, lo: float, hi: float, count: str) -> str:
    ci = f"\n[{lo:.2f}, {hi:.2f}]" if math.isfinite(lo) and math.isfinite(hi) else ""
    return f"{value:.2f}{ci}\n{count}"


def _tables(res: StudyResults, xk: str, yk: str, facets) -> pd.DataFrame:
    """One row per facet x (x, y) value x quantity: ``value``, ``ci_low``, ``ci_high``,
    ``n`` (and ``successes`` for site safety)."""
    p = pooled_scores(res, facets, [xk, yk, "map", "metric"], {"_f": None})
    p = p[(p["map"] == "fused") & p["metric"].isin([m for m, _, _ in _RATES])]
    rates = p.rename(columns={"metric": "quantity"})[
        ["_f", xk, yk, "quantity", "value", "ci_low", "ci_high", "n"]]
    sites = res.sites.assign(_f=facets.ranks, **{k: [res.params[k][i] for i in res.sites["sample"]]
                                                  for k in (xk, yk)})
    t = sites.groupby(["_f", xk, yk], sort=False).agg(
        successes=("truly_safe", "sum"), trials=("sample", "size")).reset_index()
    t = add_wilson(t, "successes", "trials")
    t = t.assign(quantity=_SITE, value=t["successes"] / t["trials"]).drop(columns="trials")
    return pd.concat([rates, t], ignore_index=True)


def figure_heatmaps(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Fused rates and site safety over two swept x parameters (sun elevation along x
    where it is swept, else the first two), as heat maps; None for a study with fewer
    than two."""
    roles = sweep_roles(res.params)
    if len(roles.x) < 2:
        return None
    xk, yk = (SUN_KEY, next(k for k in roles.x if k != SUN_KEY)) if SUN_KEY in roles.x \
        else roles.x[:2]
    facets = split_by(res, roles.others(xk, yk))
    xs, ys = sorted(set(res.params[xk])), sorted(set(res.params[yk]))
    t = _tables(res, xk, yk, facets)
    panels = []
    for f in range(min(len(facets), MAX_FACET_ROWS)):
        mine = t[t["_f"] == f]
        for q, title, why in (*_RATES, (_SITE, "Site truly safe", "")):
            value = np.full((len(ys), len(xs)), np.nan)
            text = [["no sample"] * len(xs) for _ in ys]
            for _, row in mine[mine["quantity"] == q].iterrows():
                r, c = ys.index(row[yk]), xs.index(row[xk])
                if row["n"] == 0 or not math.isfinite(row["value"]):
                    text[r][c] = why or "no sample"
                    continue
                value[r, c] = row["value"]
                count = (f"{int(row['successes'])}/{int(row['n'])} safe" if q == _SITE
                         else f"n={int(row['n'])}")
                text[r][c] = _cell_text(row["value"], row["ci_low"], row["ci_high"], count)
            label = "share of samples" if q == _SITE else "mean rate"
            panels.append(HeatmapPanel(f"{title}\n{facets.label(f)}" if facets.keys else title,
                                       value, text, label,
                                       cmap="viridis" if q == _SITE else "magma_r"))
    fig = plot_heatmap_panels(panels, [f"{v:g}" for v in xs], [f"{v:g}" for v in ys],
                              param_label(xk), param_label(yk), ncols=3,
                              title=f"{param_label(xk).split(' (')[0]} x "
                                    f"{param_label(yk).split(' (')[0].lower()}: per cell "
                                    f"the mean [95 % CI] and n")
    table = t.assign(**{k: [facets.combos[f][j] for f in t["_f"]]
                        for j, k in enumerate(facets.keys)})[
        [xk, yk, *facets.keys, "quantity", "value", "ci_low", "ci_high", "n", "successes"]]
    key = f"heatmap_{xk.replace('.', '_')}_x_{yk.replace('.', '_')}"
    caption = (f"The two-parameter sweep {xk} x {yk} as tables: per pair of values, the "
               f"fused map's missed-hazard and false-alarm rates (mean of the per-sample "
               f"rates with its 95 % percentile-bootstrap interval in brackets, none where "
               f"n = 1) and the share of samples whose site is truly safe (safe/n with its "
               f"95 % Wilson interval); n = samples in the cell. Gray cells are empty: no "
               f"sample there, or no known truly unsafe (safe) cell to score the rate on."
               + facet_note(facets))
    return write_figure(fig, table, out_dir, key,
                        f"{param_label(xk)} x {param_label(yk)}", caption)
