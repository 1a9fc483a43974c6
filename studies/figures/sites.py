"""The report's figures of outcomes counted over samples: site safety and confusion.

* :func:`figure_site_safety`: the share of samples whose selected site is truly safe,
  per sensor suite (or per group), with 95 % Wilson intervals: the paper's suite
  comparison (section III);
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
from landsight.studies.aggregate import add_wilson, order_of
from landsight.studies.figures.counts import plot_confusion_matrices, plot_proportions
from landsight.studies.figures.item import FigureItem, write_figure
from landsight.studies.figures.style import SENSOR_COLORS
from landsight.studies.results import SENSORS, StudyResults, group_label, sweep_roles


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
            "share_truly_safe", "wilson95_lo", "wilson95_hi"]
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
    fig = plot_proportions(labels, t["n_truly_safe"].tolist(), t["n_samples"].tolist(),
                           ylabel="share of samples with a truly safe site",
                           title="Selected site truly safe" + (
                               "\n(final site of each descent)" if descent else ""),
                           colors=colors)
    png, csv = write_figure(fig, t[cols], out_dir, key)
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
               f"Other swept parameters are pooled.")
    return FigureItem(key, "Selected site truly safe, per "
                      + ("suite" if groups == ["suite"] else "group"), caption, png, csv)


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
    order = [s for s in SENSORS if s in present] + sorted(k for k in present
                                                          if k.startswith("fused"))
    mats = {name: summed.loc[name].unstack("pred").to_numpy(np.int64) for name in order}
    fig = plot_confusion_matrices(mats, CLASS_NAMES,
                                  title="Confusion matrices (summed over samples)")
    key = "confusion"
    k = len(CLASS_NAMES)
    rows = pd.DataFrame([{"map": name, "true_class": CLASS_NAMES[t], "pred_class": CLASS_NAMES[p],
                          "count": int(m[t, p])} for name, m in mats.items()
                         for t in range(k) for p in range(k)])
    png, csv = write_figure(fig, rows, out_dir, key)
    caption = ("Cell counts by true class (graded ground-truth hazard) and predicted class "
               "(largest output-set membership: UNSAFE < {:g} <= VERY-RISKY < {:g} <= RISKY "
               "< {:g} <= SAFE), over known cells, summed over all samples; colour is the "
               "share of the true class (each row sums to 100 %).".format(*CLASS_EDGES)
               + (" The fused map is shown per sensor suite." if by_suite else ""))
    return FigureItem(key, "Confusion matrices per sensor", caption, png, csv)
