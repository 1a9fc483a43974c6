"""The report's figures of outcomes counted over samples: site safety and confusion.

* :func:`figure_site_safety`: the share of samples whose selected site is truly safe,
  per sensor suite (or per group), with 95 % Wilson intervals: the paper's suite
  comparison (section III);
* :func:`figure_site_safety_vs`: the shares of samples whose site is truly safe and
  whose site meets the thresholds against a swept parameter, with 95 % Wilson
  intervals, a series per suite (or group), small multiples over the rest;
* :func:`figure_confusion`: a confusion matrix per sensor (and fused per suite), summed
  over samples.

A descent sample's record holds its final step, so both score the final step (the
final site).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from landsight.hazard.classes import CLASS_EDGES, CLASS_NAMES
from landsight.studies.report.aggregate import add_wilson, order_of, ordered
from landsight.studies.report.figures.counts import plot_confusion_matrices, plot_proportions
from landsight.studies.report.figures.curves import Curve, CurvePanel, plot_curve_panels
from landsight.studies.report.figures.facets import (
    MAX_FACET_ROWS,
    facet_note,
    row_titles,
    series_and_facets,
    split_by,
)
from landsight.studies.report.figures.item import FigureItem, write_figure
from landsight.studies.report.figures.style import (
    GROUP_COLORS,
    GROUP_LINESTYLES,
    GROUP_MARKERS,
    SENSOR_COLORS,
)
from landsight.studies.report.results import (
    StudyResults,
    group_label,
    param_label,
    sensor_order,
    sweep_roles,
)

#: The site outcomes drawn against a swept parameter: column, panel title.
SITE_SHARES = (("truly_safe", "Selected site truly safe"),
               ("meets_threshold", "Site meets the thresholds"))


def figure_site_safety(res: StudyResults, out_dir: Path) -> FigureItem:
    """Share of samples whose selected site is truly safe, per suite or group."""
    groups = ["suite"] if "suite" in res.params else list(sweep_roles(res.params).groups)
    ranks, distinct = order_of(res.group_keys(groups))
    sites = res.sites.assign(_g=ranks, _divert=res.sites["final_divert_m"].where(
        np.isfinite(res.sites["final_divert_m"])))
    t = sites.groupby("_g").agg(n_samples=("sample", "size"), n_site_found=("found", "sum"),
                                n_meets_threshold=("meets_threshold", "sum"),
                                n_truly_safe=("truly_safe", "sum"),
                                median_final_divert_from_initial_target_m=("_divert", "median"))
    suite = "+".join(res.study.get("config", {}).get("suite", [])) or "all samples"
    labels = [group_label(groups, g) if groups else suite for g in distinct]
    t = add_wilson(t.assign(group=labels, share_truly_safe=t["n_truly_safe"] / t["n_samples"]),
                   "n_truly_safe", "n_samples")
    cols = ["group", "n_samples", "n_site_found", "n_meets_threshold", "n_truly_safe",
            "share_truly_safe", "ci_low", "ci_high", "n"]
    # descents: how far continuous retargeting moved the site in all
    if t["median_final_divert_from_initial_target_m"].notna().any():
        cols.append("median_final_divert_from_initial_target_m")
    if groups == ["suite"]:
        colors = [SENSOR_COLORS["camera"] if "camera" in lab else SENSOR_COLORS["lidar"]
                  for lab in labels]
    else:
        colors = ["#8C8C8C"] * len(labels)
    descent = bool(res.descents)
    key = "site_safety"
    pooled = sweep_roles(res.params).others(*groups)
    fig = plot_proportions(labels, t["n_truly_safe"].tolist(), t["n_samples"].tolist(),
                           ylabel="share of samples with a truly safe site",
                           title="Selected site truly safe" + (
                               "\n(final site of each descent)" if descent else ""),
                           colors=colors)
    by = "sensor suite" if groups == ["suite"] else (", ".join(groups) if groups else
                                                     "study (no suite or group swept)")
    caption = (f"Share of samples whose selected landing site is truly safe for the lander "
               f"(ground truth), per {by}, with 95 % Wilson score intervals; "
               f"labels give safe/total. "
               + ("For a descent the site is the final one, chosen at the last step after "
                  "continuous retargeting. " if descent else "")
               + f"Where no site met the thresholds the best reachable one was chosen "
               f"({t['n_meets_threshold'].sum()} of {t['n_samples'].sum()} samples had a site "
               f"that met them); a sample with no site at all counts as not safe "
               f"({t['n_site_found'].sum()} found one). "
               + (f"Pooled here: {', '.join(pooled)} (the figures of site safety against "
                  f"each swept parameter split them)." if pooled else ""))
    return write_figure(fig, t[cols], out_dir, key, "Selected site truly safe, per "
                        + ("suite" if groups == ["suite"] else "group"), caption)


def figure_confusion(res: StudyResults, out_dir: Path) -> FigureItem | None:
    """Confusion matrices ``C[true, pred]`` per sensor, summed over samples."""
    conf = res.confusion
    if conf.empty:
        return None
    by_suite = "suite" in res.params and len(set(res.params["suite"])) > 1
    names = conf["map"]
    if by_suite:
        fused = names == "fused"
        names = names.where(~fused, "fused (" + conf["suite"].astype(str) + ")")
    summed = conf.assign(name=names).groupby(["name", "true", "pred"], sort=False)["count"].sum()
    present = set(summed.index.get_level_values("name"))
    order = sensor_order(k for k in present if not k.startswith("fused")) + sorted(
        k for k in present if k.startswith("fused"))
    mats = {name: summed.loc[name].unstack("pred").to_numpy(np.int64) for name in order}
    fig = plot_confusion_matrices(mats, CLASS_NAMES,
                                  title="Confusion matrices (summed over samples)")
    key = "confusion"
    k = len(CLASS_NAMES)
    rows = pd.DataFrame([{"map": name, "true_class": CLASS_NAMES[t], "pred_class": CLASS_NAMES[p],
                          "count": int(m[t, p])} for name, m in mats.items()
                         for t in range(k) for p in range(k)])
    caption = ("Cell counts by true class (graded ground-truth hazard) and predicted class "
               "(largest output-set membership: UNSAFE < {:g} <= VERY-RISKY < {:g} <= RISKY "
               "< {:g} <= SAFE), over known cells, summed over all samples; colour is the "
               "share of the true class (each row sums to 100 %).".format(*CLASS_EDGES)
               + (" The fused map is shown per sensor suite." if by_suite else ""))
    return write_figure(fig, rows, out_dir, key, "Confusion matrices per sensor", caption)


def figure_site_safety_vs(res: StudyResults, x_key: str, out_dir: Path) -> FigureItem:
    """Shares of samples whose site is truly safe and meets the thresholds vs ``x_key``,
    with 95 % Wilson intervals: a series per suite (or group), a row per the rest."""
    series_keys, facet_keys = series_and_facets(res, sweep_roles(res.params).others(x_key))
    series, facets = split_by(res, series_keys), split_by(res, facet_keys)
    sites = res.sites.assign(_s=series.ranks, _f=facets.ranks,
                             _x=[res.params[x_key][i] for i in res.sites["sample"]])
    counts = sites.groupby(["_f", "_s", "_x"], sort=False).agg(
        n_samples=("sample", "size"), truly_safe=("truly_safe", "sum"),
        meets_threshold=("meets_threshold", "sum")).reset_index()
    rows = []
    for col, _ in SITE_SHARES:
        t = add_wilson(counts.assign(outcome=col, successes=counts[col]), "successes",
                       "n_samples")
        rows.append(t.assign(share=t["successes"] / t["n_samples"]))
    t = ordered(pd.concat(rows, ignore_index=True),
                {"_f": None, "outcome": [c for c, _ in SITE_SHARES], "_s": None, "_x": None})
    panels = []
    for f in range(min(len(facets), MAX_FACET_ROWS)):
        for col, title in SITE_SHARES:
            curves = []
            for s, part in t[(t["_f"] == f) & (t["outcome"] == col)].groupby("_s", sort=False):
                curves.append(Curve(
                    label=series.label(s, "all samples"), x=part["_x"].to_numpy(float),
                    y=part["share"].to_numpy(float), lo=part["ci_low"].to_numpy(float),
                    hi=part["ci_high"].to_numpy(float), n=part["n"].to_numpy(np.int64),
                    color=GROUP_COLORS[s % len(GROUP_COLORS)], interval="bars",
                    linestyle=GROUP_LINESTYLES[s % len(GROUP_LINESTYLES)],
                    marker=GROUP_MARKERS[s % len(GROUP_MARKERS)]))
            panels.append(CurvePanel(title, "share of samples", curves, ylim=(-0.02, 1.02)))
    label = param_label(x_key)
    fig = plot_curve_panels(panels, xlabel=label, ncols=2, row_titles=row_titles(facets),
                            interval_label="error bars: 95 % Wilson interval; n = samples",
                            title=f"Site safety vs {label.split(' (')[0].lower()}"
                                  + (" (final site of each descent)" if res.descents else ""))
    table = t.assign(**{x_key: t["_x"]},
                     **{k: [series.combos[s][j] for s in t["_s"]]
                        for j, k in enumerate(series.keys)},
                     **{k: [facets.combos[f][j] for f in t["_f"]]
                        for j, k in enumerate(facets.keys)})[
        [x_key, *series.keys, *facets.keys, "outcome", "successes", "n", "share", "ci_low",
         "ci_high"]]
    key = f"site_safety_vs_{x_key.replace('.', '_')}"
    caption = (f"Share of samples whose selected site is truly safe for the lander (left) "
               f"and whose site meets the selection thresholds (right), per value of "
               f"{x_key}, with 95 % Wilson score intervals over the samples at each point "
               f"(n above each x; the CSV gives the counts)."
               + (f" One series per {', '.join(series.keys)}." if series.keys else "")
               + facet_note(facets)
               + " A sample with no site at all counts as neither.")
    return write_figure(fig, table, out_dir, key, f"Site safety vs {label}", caption)
