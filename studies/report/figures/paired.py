"""The report's paired comparisons: one figure per swept paired key, one panel per
endpoint, the mean paired difference ``a - b`` with its interval.

For every swept key whose samples share their random numbers (the suite, the rules, the
site policy: :data:`landsight.studies.experiment.pipeline.PAIRED_KEYS`) and that takes two or more
values, :func:`landsight.studies.report.paired.paired_comparison` compares its first two values
(within each sun elevation when that is swept, :func:`landsight.studies.report.paired.stratified`).
Each endpoint gets a panel (safe landing, the fused map's landable precision and recall,
divert, missed-hazard and false-alarm rates): a filled marker with its 95 % interval
(Newcombe or the cluster bootstrap), or a hollow one with the range of the cluster means
where there are fewer than ten clusters (no 95 % interval is claimed). The caption gives
pairs, clusters and every warning of the comparison.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np

from landsight.core.errors import InputError
from landsight.studies.report.figures.item import FigureItem, write_figure
from landsight.studies.report.figures.style import STYLE, grid_shape, new_figure, panel_axes
from landsight.studies.report.paired import ENDPOINTS, paired_comparison, stratified, values_of
from landsight.studies.report.results import StudyResults

#: Panel titles of the endpoints.
TITLES = {"safe_landing": "Safe landing (share of targets)",
          "landable_precision": "Landable precision (fused)",
          "landable_recall": "Landable recall (fused)", "divert_m": "Divert (m)",
          "missed_hazard_rate": "Missed-hazard rate (fused, SAFE class)",
          "false_alarm_rate": "False-alarm rate (fused, SAFE class)"}
STRATIFY_BY = "sun.elevation_deg"


def paired_keys(res: StudyResults) -> list[str]:
    """Swept keys with two or more values whose samples share random numbers."""
    from landsight.studies.experiment.pipeline import PAIRED_KEYS

    return [k for k in res.params if k.startswith(PAIRED_KEYS) and len(
        values_of(res.records, k)) >= 2]


def figure_paired(res: StudyResults, key: str, out_dir: Path) -> FigureItem | None:
    """The paired-difference figure of ``key`` (module docstring); None without pairs."""
    by = STRATIFY_BY if STRATIFY_BY in res.params and len(
        values_of(res.records, STRATIFY_BY)) >= 2 else None
    try:
        comps = (stratified(res.records, key, by) if by
                 else [paired_comparison(res.records, key)])
    except InputError:
        return None
    comps = [c for c in comps if c.n_pairs]
    if not comps:
        return None
    labels = [("all" if c.stratum is None else f"{c.stratum[by]}") for c in comps]
    rows = []
    with matplotlib.rc_context(STYLE):
        nrows, ncols = grid_shape(len(ENDPOINTS), 3)
        fig = new_figure(3.1 * ncols, 2.4 * nrows)
        axes = panel_axes(fig, nrows, ncols, len(ENDPOINTS))
        x = np.arange(len(comps))
        for ax, name in zip(axes, ENDPOINTS, strict=True):
            for i, c in enumerate(comps):
                d = c.differences[name]
                rows.append({"key": key, "a": c.a, "b": c.b, "stratum": labels[i],
                             "endpoint": name, "mean": d.mean, "ci_low": d.ci_low,
                             "ci_high": d.ci_high, "method": d.method, "n_pairs": d.n,
                             "n_clusters": d.n_clusters})
                if math.isnan(d.mean):
                    continue
                filled = d.method != "range"
                ax.errorbar([x[i]], [d.mean], yerr=[[d.mean - d.ci_low], [d.ci_high - d.mean]],
                            fmt="o", color="#1F4E79", mfc="#1F4E79" if filled else "white",
                            capsize=3, label="95 % interval" if filled else
                            "range (< 10 clusters)")
            ax.axhline(0.0, color="#888888", linewidth=0.8)
            ax.set_xticks(x, labels)
            ax.set_title(TITLES[name])
            if by:
                ax.set_xlabel("Sun elevation (deg)")
            handles, names = ax.get_legend_handles_labels()
            seen = dict(zip(names, handles, strict=True))
            if seen:
                ax.legend(seen.values(), seen.keys(), loc="best")
        fig.suptitle(f"Paired differences, {key}: {comps[0].a} - {comps[0].b}")
    warnings = sorted({w for c in comps for w in c.warnings})
    n_pairs = sum(c.n_pairs for c in comps)
    n_clusters = sum(c.n_clusters for c in comps)
    caption = (f"{comps[0].a} minus {comps[0].b} ({key}), pair by pair (common random "
               f"numbers): {n_pairs} pairs in {n_clusters} clusters (samples that share a "
               "world and sensor draws are one cluster)"
               + (f", per {by} = {', '.join(labels)}" if by else "") + ". Filled markers: "
               "the mean difference with its 95 % interval (Newcombe's paired interval for "
               "safe landing from one target per sample, else a cluster bootstrap); hollow "
               "markers: the range of the cluster means where there are fewer than ten "
               "clusters. "
               + (" ".join(f"Note: {w}." for w in warnings) if warnings else ""))
    safe_key = key.replace(".", "_")
    return write_figure(fig, rows, out_dir, f"paired_{safe_key}",
                        f"Paired comparison: {key}", caption)


def figures_paired(res: StudyResults, out_dir: Path) -> list[FigureItem]:
    """:func:`figure_paired` of every swept paired key."""
    out = []
    for key in paired_keys(res):
        item = figure_paired(res, key, out_dir)
        if item is not None:
            out.append(item)
    return out
