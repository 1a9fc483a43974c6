"""Figures of counts: shares and rates as bars with their intervals, confusion matrices.

The share of truly safe sites per sensor suite (paper section III, the suite
comparison) with 95 % Wilson score intervals
(:func:`landsight.studies.experiment.metrics.wilson_interval`), bars of per-group rates with the
intervals the caller computed (e.g. bootstrap intervals of the mean over samples), and
confusion matrices ``C[true, pred]`` per sensor.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from landsight.core.errors import InputError
from landsight.hazard.classes import CLASS_NAMES
from landsight.studies.experiment.metrics import wilson_interval
from landsight.studies.report.figures.style import STYLE, new_figure, sensor_color


def plot_proportions(labels: Sequence[str], successes: Sequence[int], totals: Sequence[int],
                     ylabel: str, title: str | None = None,
                     colors: Sequence[str] | None = None) -> Figure:
    """Share of successes per group with 95 % Wilson score intervals as error bars.

    Parameters
    ----------
    labels : sequence of str
        Group names (e.g. sensor suites), one bar each.
    successes, totals : sequence of int
        Counts per group; ``0 <= successes <= totals``. A group with ``totals == 0``
        is drawn without a bar and marked "n = 0".
    ylabel : str
        What the share is of.
    """
    k = np.asarray(successes, dtype=np.int64)
    n = np.asarray(totals, dtype=np.int64)
    if not (len(labels) == k.size == n.size) or k.size == 0:
        raise InputError("labels", "labels, successes and totals need the same non-zero length")
    if np.any(k < 0) or np.any(k > n):
        raise InputError("successes", "must satisfy 0 <= successes <= totals")
    share = np.where(n > 0, k / np.maximum(n, 1), np.nan)
    ci = np.array([wilson_interval(int(a), int(b)) for a, b in zip(k, n, strict=True)])
    with matplotlib.rc_context(STYLE):
        fig = new_figure(max(3.2, 1.3 * len(labels) + 1.5), 3.4)
        ax = fig.subplots()
        xs = np.arange(len(labels))
        cols = list(colors) if colors is not None else ["#7F7F7F"] * len(labels)
        ax.bar(xs, np.nan_to_num(share), width=0.6, color=cols, alpha=0.85,
               edgecolor="#333333", linewidth=0.6, label="share")
        # clip: at 0/n or n/n the interval end equals the share up to rounding
        err = np.clip(np.vstack([share - ci[:, 0], ci[:, 1] - share]), 0, None)
        ax.errorbar(xs, share, yerr=err, fmt="none", ecolor="#000000", elinewidth=1.2,
                    capsize=5, label="share")
        for xi, a, b, top in zip(xs, k, n, ci[:, 1], strict=True):
            text = f"{a}/{b}" if b else "n = 0"
            ax.annotate(text, (xi, 0 if np.isnan(top) else top), xytext=(0, 4),
                        textcoords="offset points", ha="center", va="bottom", fontsize=8)
        ax.set_xticks(xs, list(labels))
        ax.set_ylim(0, 1.15)
        ax.set_yticks(np.linspace(0, 1, 6))
        ax.set_ylabel(ylabel)
        ax.grid(axis="x", visible=False)
        ax.text(0.99, 0.995, "error bars: 95 % Wilson interval", transform=ax.transAxes,
                ha="right", va="top", fontsize=7, color="#444444")
        if title:
            ax.set_title(title)
    return fig



def plot_confusion_matrices(matrices: dict[str, np.ndarray],
                            class_names: Sequence[str] = CLASS_NAMES,
                            title: str | None = None) -> Figure:
    """One heat map per sensor: counts ``C[true, pred]``, coloured by row share.

    Parameters
    ----------
    matrices : dict of str to ndarray (k, k) of int
        Confusion counts per sensor label (rows: true class, columns: predicted).
    class_names : sequence of str
        The k class names, in index order.
    """
    if not matrices:
        raise InputError("matrices", "need at least one confusion matrix")
    k = len(class_names)
    for name, m in matrices.items():
        if np.shape(m) != (k, k):
            raise InputError(f"matrices[{name!r}]", f"must be {k} x {k}, got {np.shape(m)}")
    with matplotlib.rc_context(STYLE):
        fig = new_figure(3.0 * len(matrices) + 0.8, 3.3)
        axes = fig.subplots(1, len(matrices), squeeze=False)[0]
        im = None
        for ax, (name, m) in zip(axes, matrices.items(), strict=True):
            m = np.asarray(m, dtype=np.int64)
            rows = m.sum(axis=1, keepdims=True)
            share = np.divide(m, rows, out=np.zeros(m.shape, float), where=rows > 0)
            im = ax.imshow(share, cmap="Blues", vmin=0, vmax=1, label=name)
            for i in range(k):
                for j in range(k):
                    ax.text(j, i, f"{m[i, j]}\n{100 * share[i, j]:.0f} %", ha="center",
                            va="center", fontsize=7,
                            color="white" if share[i, j] > 0.6 else "black")
            ax.set_xticks(range(k), [c.replace("VERY-", "V-") for c in class_names],
                          rotation=30, ha="right")
            ax.set_yticks(range(k), [c.replace("VERY-", "V-") for c in class_names])
            ax.set_xlabel("predicted class")
            ax.set_ylabel("true class")
            ax.grid(False)
            for s in ax.spines.values():
                s.set_visible(True)
            ax.set_title(name if m.sum() else f"{name}\n(no known cells)",
                         color=sensor_color(name))
        fig.colorbar(im, ax=list(axes), shrink=0.8, label="share of true class")
        if title:
            fig.suptitle(title, fontsize=11)
    return fig



@dataclass(frozen=True)
class RateBarPanel:
    """One axes of bars: groups along x, one bar per series within a group.

    Parameters
    ----------
    title, ylabel : str
        Axes title and y label.
    value, ci_low, ci_high : ndarray (n_groups, n_series) of float
        Bar heights (e.g. a mean of per-sample rates) and their interval; a NaN
        interval (a single sample) draws no error bar.
    n : ndarray (n_groups, n_series) of int
        What each bar is over (samples, pairs); a series with ``n == 0`` in a group (e.g.
        a sensor not in that suite) gets no bar.
    """

    title: str
    ylabel: str
    value: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    n: np.ndarray


def _check_bars(p: RateBarPanel, shape: tuple[int, int]) -> None:
    for name in ("value", "ci_low", "ci_high", "n"):
        if np.shape(getattr(p, name)) != shape:
            raise InputError("value", f"panel {p.title!r}: {name} must be (n_groups, "
                                      f"n_series) = {shape}, got {np.shape(getattr(p, name))}")
    if np.any(np.asarray(p.n) < 0):
        raise InputError("n", f"panel {p.title!r}: counts must be >= 0")


def plot_rate_bars(panels: Sequence[RateBarPanel], group_labels: Sequence[str],
                   series: Sequence[str], title: str | None = None,
                   interval_label: str = "bars: 95 % CI") -> Figure:
    """Grouped bars with their intervals and the ``n`` of each bar.

    Parameters
    ----------
    panels : sequence of RateBarPanel
        One axes each (e.g. missed-hazard rate, false-alarm rate), side by side. Values
        may be negative (differences): the y axis then spans them and draws zero.
    group_labels : sequence of str
        The n_groups group names (e.g. sensor suites) along x.
    series : sequence of str
        The n_series names within a group (sensors and "fused"); each keeps its
        sensor colour (:data:`SENSOR_COLORS`).
    interval_label : str
        What the error bars are, written in each axes.
    """
    if not panels:
        raise InputError("panels", "need at least one panel")
    ng, ns = len(group_labels), len(series)
    if ng == 0 or ns == 0:
        raise InputError("group_labels", "need at least one group and one series")
    for p in panels:
        _check_bars(p, (ng, ns))
    width = 0.8 / ns
    with matplotlib.rc_context(STYLE):
        fig = new_figure(max(3.4, 0.45 * ng * ns + 1.4) * len(panels), 3.6)
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        for ax, p in zip(axes, panels, strict=True):
            v, lo, hi = (np.asarray(a, dtype=float) for a in (p.value, p.ci_low, p.ci_high))
            n = np.asarray(p.n, dtype=np.int64)
            tops, bottoms = [0.0], [0.0]
            for gi in range(ng):
                present = [si for si in range(ns) if n[gi, si] > 0 and np.isfinite(v[gi, si])]
                # the bars of a group sit centred on its tick, without gaps for absent series
                offs = (np.arange(len(present)) - 0.5 * (len(present) - 1)) * width
                for off, si in zip(offs, present, strict=True):
                    x, y = gi + off, v[gi, si]
                    ax.bar(x, y, width=0.92 * width, color=sensor_color(series[si]),
                           alpha=0.85, edgecolor="#333333", linewidth=0.5, label=series[si])
                    top, bottom = max(y, 0.0), min(y, 0.0)
                    if np.isfinite(lo[gi, si]) and np.isfinite(hi[gi, si]):
                        ax.errorbar([x], [y], yerr=[[max(y - lo[gi, si], 0.0)],
                                                    [max(hi[gi, si] - y, 0.0)]],
                                    fmt="none", ecolor="#000000", elinewidth=1.0, capsize=3,
                                    label=series[si])
                        top, bottom = max(top, hi[gi, si]), min(bottom, lo[gi, si])
                    pct = f"{100 * y:.0f}" if abs(y) >= 0.095 else f"{100 * y:.1f}"
                    ax.annotate(f"{pct}\nn={n[gi, si]}", (x, top), xytext=(0, 2),
                                textcoords="offset points", ha="center", va="bottom",
                                fontsize=6)
                    tops.append(top)
                    bottoms.append(bottom)
            ax.set_xticks(np.arange(ng), list(group_labels))
            ax.set_xlim(-0.6, ng - 0.4)
            if min(bottoms) < 0:  # differences: both signs, zero drawn
                span = max(tops) - min(bottoms) or 0.05
                ax.set_ylim(min(bottoms) - 0.08 * span, max(tops) + 0.25 * span)
                ax.axhline(0.0, color="#888888", linewidth=0.8)
            else:
                ax.set_ylim(0, min(1.12, max(0.05, 1.25 * max(tops))))
            ax.set_ylabel(p.ylabel)
            ax.set_title(p.title)
            ax.grid(axis="x", visible=False)
            ax.text(0.99, 0.995, f"labels: value in %, n; {interval_label}",
                    transform=ax.transAxes, ha="right", va="top", fontsize=6.5,
                    color="#444444")
        drawn = [s for si, s in enumerate(series)
                 if any((np.asarray(p.n)[:, si] > 0).any() for p in panels)]
        fig.legend(handles=[Patch(facecolor=sensor_color(s), edgecolor="#333333", label=s)
                            for s in drawn], loc="outside lower center", ncol=max(1, len(drawn)),
                   frameon=False)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig
