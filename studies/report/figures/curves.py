"""Curves against a swept parameter: one axes per panel, one line per series with its
interval (a band or error bars) and, above each x, what the points there are over (n).

The curves of a study report: hazard-map errors against ground truth over a swept
parameter or over altitude during a descent (:mod:`landsight.studies.report.figures.errors`,
:mod:`~landsight.studies.report.figures.descent`), shadow misclassification against sun
elevation, site safety against a swept parameter and paired differences. Each line keeps
its sensor's colour (:data:`landsight.studies.report.figures.style.SENSOR_COLORS`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from landsight.core.errors import InputError
from landsight.studies.report.figures.style import (
    STYLE,
    grid_shape,
    new_figure,
    panel_axes,
    sensor_color,
)


@dataclass(frozen=True)
class Curve:
    """One line of a curve panel, in its sensor's colour, with an optional interval.

    Parameters
    ----------
    label : str
        Legend entry (and the label of every artist of the series).
    x, y : ndarray (n,)
        Abscissa (units of the panel's x label) and value; NaN values leave gaps.
    sensor : str
        Sets the colour (see :data:`SENSOR_COLORS`); a name that is not a sensor's
        takes ``color``.
    lo, hi : ndarray (n,), optional
        The interval of each point (e.g. a 95 % bootstrap interval of the mean), drawn
        as a band (``interval="band"``) or error bars (``"bars"``); NaN where there is
        none (a point over a single sample).
    n : ndarray (n,) of int, optional
        What each point is over (samples, trials); the panel writes it above each x.
    point_labels : sequence of str, optional
        A text per point drawn beside it (under the row of ``n`` where ``y`` is NaN, so
        that an empty point says why).
    linestyle, marker : str
        Matplotlib line style and marker.
    linewidth, zorder : float, optional
        Line width (points) and drawing order; default the style's. A wide line drawn
        under the others keeps both visible where two curves coincide.
    color : str, optional
        Overrides the sensor colour.
    interval : {"band", "bars"}
        How ``lo``/``hi`` are drawn.
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    sensor: str = "fused"
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None
    n: np.ndarray | None = None
    point_labels: Sequence[str] | None = None
    linestyle: str = "-"
    marker: str = "o"
    linewidth: float | None = None
    zorder: float | None = None
    color: str | None = None
    interval: str = "band"


@dataclass(frozen=True)
class CurvePanel:
    """One axes of curves sharing x; ``ylim`` None means automatic; ``zero_line`` draws
    y = 0 (for differences); ``note`` is written across an axes (e.g. why it is empty)."""

    title: str
    ylabel: str
    curves: Sequence[Curve]
    ylim: tuple[float, float] | None = (0.0, 1.0)
    zero_line: bool = False
    note: str = ""


def _n_text(values: set[int]) -> str:
    """``"n=3"`` for one count, ``"n=2-3"`` for several; a series without a point there
    (n = 0) counts only when no series has one."""
    values = {v for v in values if v > 0} or {0}
    return f"n={min(values)}" if len(values) == 1 else f"n={min(values)}-{max(values)}"


def _x_limits(panels: Sequence[CurvePanel], xscale: str) -> tuple[float, float] | None:
    """One x range for every panel, from every curve's x (a panel whose curves are all
    NaN then keeps the others' axis), with a margin."""
    xs = np.concatenate([np.asarray(c.x, float) for p in panels for c in p.curves] or [[]])
    xs = xs[np.isfinite(xs) & ((xs > 0) if xscale == "log" else True)]
    if not xs.size:
        return None
    lo, hi = float(xs.min()), float(xs.max())
    if xscale == "log":
        f = (hi / lo) ** 0.08 if hi > lo else 1.5
        return lo / f, hi * f
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(lo) * 0.1, 0.5)
    return lo - pad, hi + pad


def _draw_n_row(ax, panel: CurvePanel) -> None:
    """What each x is over, written just inside the top of the axes."""
    per_x: dict[float, set[int]] = {}
    for c in panel.curves:
        if c.n is None:
            continue
        for xv, nv in zip(np.asarray(c.x, float), np.asarray(c.n), strict=True):
            per_x.setdefault(float(xv), set()).add(int(nv))
    for xv, ns in per_x.items():
        ax.annotate(_n_text(ns), (xv, 1.0), xycoords=("data", "axes fraction"),
                    xytext=(0, -2), textcoords="offset points", ha="center", va="top",
                    fontsize=6.5, color="#444444")


def _dodge(x, k: float, xlim: tuple[float, float] | None, xscale: str) -> np.ndarray:
    """``x`` moved by ``k`` steps of 1.5 % of the x range (a factor on a log axis)."""
    x = np.asarray(x, dtype=float)
    if not k or xlim is None:
        return x
    if xscale == "log":
        return x * (xlim[1] / xlim[0]) ** (0.015 * k)
    return x + 0.015 * k * (xlim[1] - xlim[0])


def _draw_curve(ax, c: Curve, x: np.ndarray):
    """One curve at abscissae ``x`` (its own, perhaps dodged) with its interval and
    point labels; returns its line."""
    y = np.asarray(c.y, dtype=float)
    order = np.argsort(x, kind="stable")
    color = c.color or sensor_color(c.sensor)
    extra = {k: v for k, v in (("linewidth", c.linewidth), ("zorder", c.zorder))
             if v is not None}
    (line,) = ax.plot(x[order], y[order], color=color, linestyle=c.linestyle,
                      marker=c.marker, label=c.label, **extra)
    if c.lo is not None and c.hi is not None:
        lo, hi = np.asarray(c.lo, float)[order], np.asarray(c.hi, float)[order]
        if c.interval == "bars":
            ok = np.isfinite(lo) & np.isfinite(hi) & np.isfinite(y[order])
            err = np.clip(np.vstack([y[order] - lo, hi - y[order]]), 0, None)[:, ok]
            ax.errorbar(x[order][ok], y[order][ok], yerr=err, fmt="none", ecolor=color,
                        elinewidth=1.0, capsize=3, alpha=0.9, label=c.label)
        else:  # NaN ends leave gaps: no band at a point over a single sample
            ax.fill_between(x[order], lo, hi, color=color, alpha=0.15, linewidth=0,
                            label=c.label)
    for xv, yv, text in zip(x, y, c.point_labels or (), strict=False):
        if np.isfinite(yv):
            ax.annotate(text, (xv, yv), xytext=(4, 3), textcoords="offset points",
                        fontsize=6.5, color=color)
        else:  # an empty point: why, under the row of n
            ax.annotate(text, (xv, 1.0), xycoords=("data", "axes fraction"), xytext=(0, -11),
                        textcoords="offset points", ha="center", va="top", fontsize=6.5,
                        color=color)
    return line


def plot_curve_panels(panels: Sequence[CurvePanel], xlabel: str, title: str | None = None,
                      panel_width_in: float = 3.6, height_in: float = 3.2,
                      ncols: int | None = None, xscale: str = "linear",
                      invert_x: bool = False, interval_label: str | None = None,
                      row_titles: Sequence[str] | None = None) -> Figure:
    """Panels of curves against one swept parameter, in a row (or rows of ``ncols``).

    Parameters
    ----------
    panels : sequence of CurvePanel
        At least one; each gets its own axes and y label.
    xlabel : str
        Label of the shared x axis, with units (e.g. ``"Sun elevation (deg)"``).
    title : str, optional
        Figure title.
    panel_width_in, height_in : float
        Size of one panel (inches); ``height_in`` is per row.
    ncols : int, optional
        Panels per row (default: all in one row); more panels wrap onto new rows.
    xscale : {"linear", "log"}
        Scale of the x axes; log axes are labelled with plain numbers (1-2-5 ticks).
    invert_x : bool
        Draw x decreasing to the right (e.g. altitude during a descent).
    interval_label : str, optional
        What the intervals are (e.g. ``"shaded: 95 % CI of the mean"``), written above
        the legend.
    row_titles : sequence of str, optional
        One title per row of panels (small multiples: what the row holds fixed).
    """
    nrows, ncols = grid_shape(len(panels), len(panels) if ncols is None else int(ncols))
    if xscale not in ("linear", "log"):
        raise InputError("xscale", f"must be 'linear' or 'log', got {xscale!r}")
    if row_titles is not None and len(row_titles) != nrows:
        raise InputError("row_titles", f"need one per row ({nrows}), got {len(row_titles)}")
    with matplotlib.rc_context(STYLE):
        fig = new_figure(panel_width_in * ncols, height_in * nrows + 0.3 * (nrows > 1)
                         + 0.25 * nrows * (row_titles is not None))
        if row_titles is None:
            axes = panel_axes(fig, nrows, ncols, len(panels))
        else:
            axes = _titled_rows(fig, row_titles, ncols, len(panels))
        handles: dict[str, object] = {}
        xlim = _x_limits(panels, xscale)
        for ax, panel in zip(axes, panels, strict=True):
            if panel.zero_line:
                ax.axhline(0.0, color="#888888", linewidth=0.8, zorder=0.5)
            bars = [c for c in panel.curves if c.interval == "bars"]
            for c in panel.curves:
                # curves with error bars side by side, so that equal points stay apart
                k = bars.index(c) - 0.5 * (len(bars) - 1) if c in bars else 0.0
                handles.setdefault(c.label, _draw_curve(ax, c, _dodge(c.x, k, xlim, xscale)))
            _draw_n_row(ax, panel)
            note = panel.note or ("" if any(np.isfinite(np.asarray(c.y, float)).any()
                                            for c in panel.curves)
                                  else "no point: nothing scored here (n = 0)")
            if note:
                ax.text(0.5, 0.5, note, transform=ax.transAxes, ha="center",
                        va="center", fontsize=8, color="#444444", wrap=True)
            ax.set_title("\n".join(textwrap.fill(t, int(11 * panel_width_in))
                                   for t in panel.title.split("\n")))
            ax.set_xlabel(xlabel)
            ax.set_ylabel(panel.ylabel)
            lo, hi = panel.ylim if panel.ylim is not None else ax.get_ylim()
            ax.set_ylim(lo, hi + 0.08 * (hi - lo))  # room above the data for the row of n
            if xscale == "log":
                _plain_log_axis(ax.xaxis)
            if xlim is not None:
                ax.set_xlim(*xlim)
            if invert_x:
                ax.invert_xaxis()
        if handles:
            leg = fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                             ncol=min(len(handles), 4), frameon=False,
                             title=interval_label)
            if interval_label:
                leg.get_title().set_fontsize(7)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig


def _titled_rows(fig: Figure, titles: Sequence[str], ncols: int, n_panels: int) -> list:
    """The first ``n_panels`` axes of rows of ``ncols``, each row a subfigure titled by
    its entry of ``titles``; the axes left over are hidden."""
    axes = []
    for r, sub in enumerate(fig.subfigures(len(titles), 1, squeeze=False).ravel()):
        row = sub.subplots(1, ncols, squeeze=False)[0]
        k = min(ncols, n_panels - r * ncols)
        for ax in row[k:]:
            ax.set_visible(False)
        axes += list(row[:k])
        sub.suptitle(titles[r], fontsize=9.5, fontweight="bold")
    return axes


def _plain_log_axis(axis) -> None:
    """A log axis with 1-2-5 ticks written as plain numbers (60, 100, 200, 500, 1000)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.axes.set_xscale("log")
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())

