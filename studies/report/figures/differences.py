"""The report's paired difference of the sun-aware and the paper certainty rules.

With ``rules.certainty`` swept over ``"paper"`` and ``"sun-aware"``, two samples that
share every other swept value and the replicate number saw the very same frames
(common random numbers, :data:`landsight.studies.experiment.pipeline.PAIRED_KEYS`): the rules are
compared pair by pair. :func:`figure_rule_difference` draws the mean over pairs of
``sun-aware - paper`` of the fused map's missed-hazard and false-alarm rates, with a
95 % percentile bootstrap interval over the pairs, against sun elevation (or the first
swept x parameter; as bars per group without one).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from landsight.studies.report.aggregate import mean_ci, ordered
from landsight.studies.report.figures.counts import RateBarPanel, plot_rate_bars
from landsight.studies.report.figures.curves import Curve, CurvePanel, plot_curve_panels
from landsight.studies.report.figures.facets import (
    MAX_FACET_ROWS,
    facet_note,
    row_titles,
    series_and_facets,
    split_by,
)
from landsight.studies.report.figures.item import FigureItem, write_figure
from landsight.studies.report.figures.style import GROUP_COLORS, GROUP_LINESTYLES, GROUP_MARKERS
from landsight.studies.report.results import StudyResults, param_label, sweep_roles, to_float

RULE_KEY = "rules.certainty"
#: The difference drawn: ``A - B``.
A, B = "sun-aware", "paper"
#: The fused-map rates compared: metric and panel title.
RATES = (("missed_hazard_rate", "Missed-hazard rate"), ("false_alarm_rate", "False-alarm rate"))
#: The x parameter the sun-aware rules depend on, preferred as the axis.
SUN_KEY = "sun.elevation_deg"


def paired_differences(res: StudyResults) -> pd.DataFrame:
    """Per pair of samples (same swept values but ``rules.certainty``, same replicate)
    and fused rate: ``a_sample``, ``b_sample`` (record indices), ``metric`` and
    ``difference`` (A - B; pairs where either rate is NaN are dropped)."""
    others = [k for k in res.params if k != RULE_KEY]
    sides: dict[tuple[str, str], dict[str, tuple[int, float]]] = {}
    for i, rec in enumerate(res.records):
        pair = json.dumps([*(res.params[k][i] for k in others), res.replicates[i]], default=str)
        fused = rec["metrics"].get("fused", {})
        for metric, _ in RATES:
            sides.setdefault((pair, metric), {})[str(res.params[RULE_KEY][i])] = (
                i, to_float(fused.get(metric)))
    rows = [{"a_sample": s[A][0], "b_sample": s[B][0], "metric": metric,
             "difference": s[A][1] - s[B][1]}
            for (_, metric), s in sides.items() if A in s and B in s]
    out = pd.DataFrame(rows, columns=["a_sample", "b_sample", "metric", "difference"])
    return out[np.isfinite(out["difference"].astype(float))].reset_index(drop=True)


def figure_rule_difference(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Sun-aware minus paper fused rates per pair, mean with its bootstrap interval;
    None unless ``rules.certainty`` is swept over both."""
    if RULE_KEY not in res.params or not {A, B} <= set(map(str, res.params[RULE_KEY])):
        return None
    d = paired_differences(res)
    if d.empty:
        return None
    roles = sweep_roles(res.params)
    x_key = SUN_KEY if SUN_KEY in roles.x else (roles.x[0] if roles.x else None)
    rest = roles.others(RULE_KEY, *([x_key] if x_key else []))
    series_keys, facet_keys = series_and_facets(res, rest) if x_key else ([], rest)
    series, facets = split_by(res, series_keys), split_by(res, facet_keys)
    a = d["a_sample"].to_numpy(np.int64)
    d = d.assign(_s=series.ranks[a], _f=facets.ranks[a],
                 _x=[res.params[x_key][i] for i in a] if x_key else 0.0)
    p = ordered(mean_ci(d, ["_f", "metric", "_s", "_x"], value="difference"),
                {"_f": None, "metric": [m for m, _ in RATES], "_s": None, "_x": None})
    what = f"{A} - {B}"
    if x_key:
        fig = _curves(p, series, facets, x_key, what)
    else:
        fig = _bars(p, facets, what)
    table = p.rename(columns={"mean": "difference"}).assign(
        **({x_key: p["_x"]} if x_key else {}),
        **{k: [series.combos[s][j] for s in p["_s"]] for j, k in enumerate(series.keys)},
        **{k: [facets.combos[f][j] for f in p["_f"]] for j, k in enumerate(facets.keys)})[
        [*([x_key] if x_key else []), *series.keys, *facets.keys, "metric", "difference",
         "ci_low", "ci_high", "n", "sample_min", "sample_max"]]
    caption = (f"The certainty rules compared pair by pair: for every two samples that share "
               f"all other swept values and the replicate (the same frames, by common random "
               f"numbers), the {what} difference of the fused map's missed-hazard and "
               f"false-alarm rates; the mean over the pairs (n pairs) with its 95 % "
               f"percentile-bootstrap interval (none where n = 1). Below zero the sun-aware "
               f"rules do better. {len(d) // len(RATES) if len(d) else 0} pairs scored."
               + (f" One series per {', '.join(series.keys)}." if series.keys else "")
               + facet_note(facets, "row" if x_key else "bar group"))
    return write_figure(fig, table, out_dir, "certainty_rules_difference",
                        "Sun-aware vs paper certainty rules (paired difference)", caption)


def _curves(p: pd.DataFrame, series, facets, x_key: str, what: str):
    panels = []
    for f in range(min(len(facets), MAX_FACET_ROWS)):
        for metric, title in RATES:
            curves = [Curve(label=series.label(s, "all pairs"), x=part["_x"].to_numpy(float),
                            y=part["mean"].to_numpy(float), lo=part["ci_low"].to_numpy(float),
                            hi=part["ci_high"].to_numpy(float), n=part["n"].to_numpy(np.int64),
                            color=GROUP_COLORS[s % len(GROUP_COLORS)], interval="bars",
                            linestyle=GROUP_LINESTYLES[s % len(GROUP_LINESTYLES)],
                            marker=GROUP_MARKERS[s % len(GROUP_MARKERS)])
                      for s, part in p[(p["_f"] == f) & (p["metric"] == metric)]
                      .groupby("_s", sort=False)]
            panels.append(CurvePanel(title, f"difference ({what})", curves, ylim=None,
                                     zero_line=True))
    label = param_label(x_key)
    return plot_curve_panels(panels, xlabel=label, ncols=2, row_titles=row_titles(facets),
                             interval_label="error bars: 95 % bootstrap CI of the mean over "
                                            "pairs; n = pairs",
                             title=f"Certainty rules, {what}, fused map, vs "
                                   f"{label.split(' (')[0].lower()}")


def _bars(p: pd.DataFrame, groups, what: str):
    labels = [groups.label(g, "all pairs") for g in range(len(groups))]
    panels = []
    for metric, title in RATES:
        mine = p[p["metric"] == metric]
        arrays = {c: np.full((len(groups), 1), np.nan) for c in ("value", "ci_low", "ci_high")}
        n = np.zeros((len(groups), 1), np.int64)
        at = (mine["_f"].to_numpy(), np.zeros(len(mine), np.int64))
        for c, src in (("value", "mean"), ("ci_low", "ci_low"), ("ci_high", "ci_high")):
            arrays[c][at] = mine[src].to_numpy(float)
        n[at] = mine["n"].to_numpy()
        panels.append(RateBarPanel(title, f"difference ({what})", n=n, **arrays))
    return plot_rate_bars(panels, labels, ["fused"],
                          interval_label="bars: 95 % bootstrap CI over pairs",
                          title=f"Certainty rules, {what}, fused map")
