"""Figures of a study: matplotlib (Agg) plots on plain arrays, one figure per function.

These are the figures of a study report (:mod:`landsight.studies.report`): error curves of
hazard maps against ground truth over a swept parameter or over altitude during a
descent, shadow misclassification against sun elevation, the share of truly safe
sites per sensor suite with 95 % Wilson intervals (paper section III, the suite
comparison), error-rate bars per group with Wilson intervals, confusion matrices,
descent trajectories (the site chosen at each step, paper Fig. 9 with continuous
retargeting), and map panels in the style of Howard & Seraji 2004, Figs. 3 and 11-13
(T-hazard and F-hazard maps in the paper's gray scale: 0 = black = unsafe, 255 =
light = safe).

Every function takes arrays and returns a :class:`matplotlib.figure.Figure` built
without pyplot (no global state, safe off-screen); :func:`save_png` writes it.
Colours are fixed per sensor (Okabe-Ito, colour-blind safe) so that a sensor looks
the same in every figure; UNKNOWN cells are drawn in one distinct colour, never as
a gray level.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import colors as mcolors

# The Agg canvas is attached explicitly (no pyplot): no display, no global figure state.
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from landsight.core.errors import InputError
from landsight.hazard.classes import CLASS_NAMES
from landsight.studies.metrics import wilson_interval

#: One colour per sensor, the same in every figure (Okabe-Ito palette).
SENSOR_COLORS = {"camera": "#E69F00", "lidar": "#0072B2", "radar": "#009E73",
                 "fused": "#1A1A1A"}
#: Display order of sensors in legends and panels.
SENSOR_ORDER = ("camera", "lidar", "radar", "fused")
#: Colour of UNKNOWN cells (the dim red of :meth:`landsight.hazard.maps.HazardMap.to_png`).
UNKNOWN_COLOR = (120 / 255, 40 / 255, 40 / 255)
#: Line styles that tell groups (suites, rule sets) apart within one sensor colour.
GROUP_LINESTYLES = ("-", "--", ":", "-.")
GROUP_MARKERS = ("o", "s", "^", "D", "v", "P")
#: Site and target markers on maps.
SITE_COLOR = "#D55E00"
TARGET_COLOR = "#56B4E9"

_STYLE = {
    "font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.spines.top": False,
    "axes.spines.right": False, "axes.grid": True, "grid.color": "#DDDDDD",
    "grid.linewidth": 0.6, "lines.linewidth": 1.6, "lines.markersize": 4.5,
    "figure.dpi": 100, "savefig.dpi": 150, "image.interpolation": "nearest",
}


def sensor_color(name: str) -> str:
    """Colour of a sensor; labels such as ``"fused (lidar+radar)"`` use their sensor's."""
    base = name.split(" ", 1)[0].split("(", 1)[0]
    return SENSOR_COLORS.get(base, "#7F7F7F")


def _new_figure(width_in: float, height_in: float) -> Figure:
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Write ``fig`` as a PNG (white background) and return the path."""
    path = Path(path)
    with matplotlib.rc_context(_STYLE):
        fig.savefig(path, format="png", dpi=dpi, facecolor="white", bbox_inches="tight",
                    pad_inches=0.08)  # legends below wide panels never clipped
    return path


# --- curves ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Curve:
    """One line of a curve panel.

    Parameters
    ----------
    label : str
        Legend entry.
    x, y : ndarray (n,)
        Abscissa (units of the panel's x label) and value; NaN values leave gaps.
    sensor : str
        Sets the colour (see :data:`SENSOR_COLORS`).
    lo, hi : ndarray (n,), optional
        A band drawn around the line (e.g. the range over replicate samples).
    linestyle, marker : str
        Matplotlib line style and marker.
    linewidth, zorder : float, optional
        Line width (points) and drawing order; default the style's. A wide line drawn
        under the others keeps both visible where two curves coincide.
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    sensor: str = "fused"
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None
    linestyle: str = "-"
    marker: str = "o"
    linewidth: float | None = None
    zorder: float | None = None


@dataclass(frozen=True)
class CurvePanel:
    """One axes of curves sharing x; ``ylim`` None means automatic."""

    title: str
    ylabel: str
    curves: Sequence[Curve]
    ylim: tuple[float, float] | None = (0.0, 1.0)


def plot_curve_panels(panels: Sequence[CurvePanel], xlabel: str, title: str | None = None,
                      panel_width_in: float = 3.6, height_in: float = 3.2,
                      ncols: int | None = None, xscale: str = "linear",
                      invert_x: bool = False) -> Figure:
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
    """
    if not panels:
        raise InputError("panels", "need at least one panel")
    if xscale not in ("linear", "log"):
        raise InputError("xscale", f"must be 'linear' or 'log', got {xscale!r}")
    ncols = len(panels) if ncols is None else int(ncols)
    if ncols < 1:
        raise InputError("ncols", f"must be >= 1, got {ncols}")
    ncols = min(ncols, len(panels))
    nrows = int(np.ceil(len(panels) / ncols))
    with matplotlib.rc_context(_STYLE):
        fig = _new_figure(panel_width_in * ncols, height_in * nrows + 0.3 * (nrows > 1))
        axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
        for ax in axes[len(panels):]:
            ax.set_visible(False)
        handles: dict[str, object] = {}
        for ax, panel in zip(axes[:len(panels)], panels, strict=True):
            for c in panel.curves:
                x = np.asarray(c.x, dtype=float)
                y = np.asarray(c.y, dtype=float)
                order = np.argsort(x, kind="stable")
                color = sensor_color(c.sensor)
                extra = {k: v for k, v in (("linewidth", c.linewidth), ("zorder", c.zorder))
                         if v is not None}
                (line,) = ax.plot(x[order], y[order], color=color, linestyle=c.linestyle,
                                  marker=c.marker, label=c.label, **extra)
                if c.lo is not None and c.hi is not None:
                    ax.fill_between(x[order], np.asarray(c.lo, float)[order],
                                    np.asarray(c.hi, float)[order], color=color, alpha=0.15,
                                    linewidth=0)
                handles.setdefault(c.label, line)
            ax.set_title(panel.title)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(panel.ylabel)
            if panel.ylim is not None:
                ax.set_ylim(*panel.ylim)
            if xscale == "log":
                _plain_log_axis(ax.xaxis)
            if invert_x:
                ax.invert_xaxis()
        if handles:
            fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                       ncol=min(len(handles), 4), frameon=False)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig


def _plain_log_axis(axis) -> None:
    """A log axis with 1-2-5 ticks written as plain numbers (60, 100, 200, 500, 1000)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.axes.set_xscale("log")
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


# --- proportions with Wilson intervals --------------------------------------------------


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
    with matplotlib.rc_context(_STYLE):
        fig = _new_figure(max(3.2, 1.3 * len(labels) + 1.5), 3.4)
        ax = fig.subplots()
        xs = np.arange(len(labels))
        cols = list(colors) if colors is not None else ["#7F7F7F"] * len(labels)
        ax.bar(xs, np.nan_to_num(share), width=0.6, color=cols, alpha=0.85,
               edgecolor="#333333", linewidth=0.6)
        # clip: at 0/n or n/n the interval end equals the share up to rounding
        err = np.clip(np.vstack([share - ci[:, 0], ci[:, 1] - share]), 0, None)
        ax.errorbar(xs, share, yerr=err, fmt="none", ecolor="#000000", elinewidth=1.2,
                    capsize=5)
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


# --- confusion matrices -------------------------------------------------------------------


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
    with matplotlib.rc_context(_STYLE):
        fig = _new_figure(3.0 * len(matrices) + 0.8, 3.3)
        axes = fig.subplots(1, len(matrices), squeeze=False)[0]
        im = None
        for ax, (name, m) in zip(axes, matrices.items(), strict=True):
            m = np.asarray(m, dtype=np.int64)
            rows = m.sum(axis=1, keepdims=True)
            share = np.divide(m, rows, out=np.zeros(m.shape, float), where=rows > 0)
            im = ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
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


# --- map panels (paper Figs. 3, 11-13) ----------------------------------------------------


@dataclass(frozen=True)
class Marker:
    """A point on a map: the selected site (a footprint circle) or the target (a cross)."""

    x_m: float
    y_m: float
    kind: str = "site"  # "site" or "target"
    radius_m: float = 0.0
    label: str = ""


@dataclass(frozen=True)
class MapPanel:
    """One image panel.

    Parameters
    ----------
    title : str
        Panel title.
    data : ndarray (rows, cols) or (rows, cols, 3)
        The values; ``kind`` says how they are drawn.
    kind : str
        ``"hazard"`` (0..255 paper gray scale), ``"certainty"`` (0..1), ``"safe"``
        (boolean truth: 1 = safe), ``"image"`` (sensor image, gray or RGB, contrast
        stretched) or ``"image-rgb"`` (RGB already in 0..1).
    unknown : ndarray of bool (rows, cols), optional
        UNKNOWN cells, drawn in :data:`UNKNOWN_COLOR`.
    extent : (xmin, xmax, ymin, ymax), optional
        World extent in metres (north-up); None draws pixel axes.
    markers : sequence of Marker
        Drawn on georeferenced panels.
    view : (xmin, xmax, ymin, ymax), optional
        The part of a georeferenced panel shown (axes limits, metres); default the
        whole ``extent``. Used to zoom onto the known part of a mostly UNKNOWN map.
    """

    title: str
    data: np.ndarray
    kind: str = "hazard"
    unknown: np.ndarray | None = None
    extent: tuple[float, float, float, float] | None = None
    markers: Sequence[Marker] = field(default_factory=tuple)
    view: tuple[float, float, float, float] | None = None


def _stretch(img: np.ndarray, lo_pct: float = 1.0, hi_pct: float = 99.0) -> np.ndarray:
    """Percentile contrast stretch to 0..1 (NaN-safe); a flat image becomes mid gray."""
    a = np.asarray(img, dtype=float)
    finite = a[np.isfinite(a)]
    if finite.size == 0:
        return np.full(a.shape, 0.5)
    lo, hi = np.percentile(finite, [lo_pct, hi_pct])
    if hi <= lo:
        return np.full(a.shape, 0.5)
    return np.clip((np.nan_to_num(a, nan=lo) - lo) / (hi - lo), 0, 1)


def _draw_panel(fig: Figure, ax, panel: MapPanel) -> None:
    data = np.asarray(panel.data)
    unknown = None if panel.unknown is None else np.asarray(panel.unknown, bool)
    kw = {"origin": "upper", "extent": panel.extent, "interpolation": "nearest"}
    cbar_label = None
    if panel.kind in ("image", "image-rgb"):
        img = _stretch(data) if panel.kind == "image" else np.clip(data, 0, 1)
        if img.ndim == 2:
            ax.imshow(img, cmap="gray", vmin=0, vmax=1, **kw)
        else:
            ax.imshow(img, **kw)
    else:
        if panel.kind == "hazard":
            cmap, vmin, vmax = matplotlib.colormaps["gray"], 0.0, 255.0
            cbar_label = "hazard (0 unsafe, 255 safe)"
        elif panel.kind == "certainty":
            cmap, vmin, vmax = matplotlib.colormaps["viridis"], 0.0, 1.0
            cbar_label = "certainty B"
        elif panel.kind == "safe":
            cmap = mcolors.ListedColormap(["#000000", "#FFFFFF"])
            vmin, vmax = 0.0, 1.0
            cbar_label = "truth (black unsafe, white safe)"
        else:
            raise InputError("kind", f"must be hazard, certainty, safe, image or image-rgb, "
                                     f"got {panel.kind!r}")
        cmap = cmap.with_extremes(bad=UNKNOWN_COLOR)
        mask = ~np.isfinite(data.astype(float))
        if unknown is not None:
            mask |= unknown
        im = ax.imshow(np.ma.MaskedArray(data.astype(float), mask=mask), cmap=cmap, vmin=vmin,
                       vmax=vmax, **kw)
        cb = fig.colorbar(im, ax=ax, shrink=0.8, pad=0.02)
        cb.set_label(cbar_label, fontsize=7)
        cb.ax.tick_params(labelsize=7)
        if panel.kind == "safe":
            cb.set_ticks([0.25, 0.75], labels=["unsafe", "safe"])
    ax.grid(False)
    if panel.extent is not None:
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")
        for m in panel.markers:
            if m.kind == "site":
                if m.radius_m > 0:
                    ax.add_patch(Circle((m.x_m, m.y_m), m.radius_m, fill=False,
                                        edgecolor=SITE_COLOR, linewidth=1.8))
                ax.plot([m.x_m], [m.y_m], marker="+", color=SITE_COLOR, markersize=9,
                        markeredgewidth=1.8, linestyle="none", label=m.label or "selected site")
            else:
                ax.plot([m.x_m], [m.y_m], marker="x", color=TARGET_COLOR, markersize=8,
                        markeredgewidth=1.8, linestyle="none", label=m.label or "target")
        lim = panel.view if panel.view is not None else panel.extent
        ax.set_xlim(lim[0], lim[1])
        ax.set_ylim(lim[2], lim[3])
    else:
        ax.set_xlabel("column (px)")
        ax.set_ylabel("row (px)")
    ax.set_title(panel.title)


def plot_map_panels(panels: Sequence[MapPanel], ncols: int = 4, title: str | None = None,
                    panel_in: float = 2.9) -> Figure:
    """A grid of map panels (sensor image, T-hazard maps, F-hazard, certainty, truth).

    UNKNOWN cells of every panel are drawn in :data:`UNKNOWN_COLOR`; a legend below
    the figure names it and the site/target markers.
    """
    if not panels:
        raise InputError("panels", "need at least one panel")
    if ncols < 1:
        raise InputError("ncols", f"must be >= 1, got {ncols}")
    ncols = min(ncols, len(panels))
    nrows = int(np.ceil(len(panels) / ncols))
    with matplotlib.rc_context(_STYLE):
        fig = _new_figure(panel_in * ncols + 0.6, panel_in * nrows + 0.7)
        axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
        for ax, panel in zip(axes, panels, strict=False):
            _draw_panel(fig, ax, panel)
        for ax in axes[len(panels):]:
            ax.set_visible(False)
        legend = [Patch(facecolor=UNKNOWN_COLOR, label="UNKNOWN")]
        if any(m.kind == "site" for p in panels for m in p.markers):
            legend.append(Line2D([], [], color=SITE_COLOR, marker="o", markerfacecolor="none",
                                 linestyle="none", markersize=9,
                                 label="selected site (lander footprint)"))
        if any(m.kind == "target" for p in panels for m in p.markers):
            legend.append(Line2D([], [], color=TARGET_COLOR, marker="x", linestyle="none",
                                 markersize=8, label="original target"))
        fig.legend(handles=legend, loc="outside lower center", ncol=len(legend), frameon=False)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig


# --- error-rate bars per group (pooled cell counts, Wilson intervals) ----------------------


@dataclass(frozen=True)
class RateBarPanel:
    """One axes of error-rate bars: groups along x, one bar per series within a group.

    Parameters
    ----------
    title, ylabel : str
        Axes title and y label.
    errors, cells : ndarray (n_groups, n_series) of int
        Pooled counts: cells in error and cells at risk of the error; a series with
        ``cells == 0`` in a group (e.g. a sensor not in that suite) gets no bar.
    """

    title: str
    ylabel: str
    errors: np.ndarray
    cells: np.ndarray


def plot_rate_bars(panels: Sequence[RateBarPanel], group_labels: Sequence[str],
                   series: Sequence[str], title: str | None = None) -> Figure:
    """Grouped bars of error rates (errors / cells) with 95 % Wilson score intervals.

    Parameters
    ----------
    panels : sequence of RateBarPanel
        One axes each (e.g. missed-hazard rate, false-alarm rate), side by side.
    group_labels : sequence of str
        The n_groups group names (e.g. sensor suites) along x.
    series : sequence of str
        The n_series names within a group (sensors and "fused"); each keeps its
        sensor colour (:data:`SENSOR_COLORS`).
    """
    if not panels:
        raise InputError("panels", "need at least one panel")
    ng, ns = len(group_labels), len(series)
    if ng == 0 or ns == 0:
        raise InputError("group_labels", "need at least one group and one series")
    for p in panels:
        k = np.asarray(p.errors)
        n = np.asarray(p.cells)
        if k.shape != (ng, ns) or n.shape != (ng, ns):
            raise InputError("errors", f"panel {p.title!r}: errors and cells must be "
                                       f"(n_groups, n_series) = {(ng, ns)}, got {k.shape}, "
                                       f"{n.shape}")
        if np.any(k < 0) or np.any(k > n):
            raise InputError("errors", f"panel {p.title!r}: must satisfy 0 <= errors <= cells")
    width = 0.8 / ns
    with matplotlib.rc_context(_STYLE):
        fig = _new_figure(max(3.4, 0.45 * ng * ns + 1.4) * len(panels), 3.5)
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        for ax, p in zip(axes, panels, strict=True):
            k = np.asarray(p.errors, dtype=np.int64)
            n = np.asarray(p.cells, dtype=np.int64)
            top = 0.0
            for gi in range(ng):
                present = [si for si in range(ns) if n[gi, si] > 0]
                # the bars of a group sit centred on its tick, without gaps for absent series
                offs = (np.arange(len(present)) - 0.5 * (len(present) - 1)) * width
                for off, si in zip(offs, present, strict=True):
                    rate = k[gi, si] / n[gi, si]
                    lo, hi = wilson_interval(int(k[gi, si]), int(n[gi, si]))
                    x = gi + off
                    ax.bar(x, rate, width=0.92 * width, color=sensor_color(series[si]),
                           alpha=0.85, edgecolor="#333333", linewidth=0.5)
                    ax.errorbar([x], [rate], yerr=[[max(rate - lo, 0.0)], [max(hi - rate, 0.0)]],
                                fmt="none", ecolor="#000000", elinewidth=1.0, capsize=3)
                    ax.annotate(f"{100 * rate:.0f}" if rate >= 0.095 else f"{100 * rate:.1f}",
                                (x, hi), xytext=(0, 2), textcoords="offset points",
                                ha="center", va="bottom", fontsize=6.5)
                    top = max(top, hi)
            ax.set_xticks(np.arange(ng), list(group_labels))
            ax.set_xlim(-0.6, ng - 0.4)
            ax.set_ylim(0, min(1.08, max(0.05, 1.18 * top)))
            ax.set_ylabel(p.ylabel)
            ax.set_title(p.title)
            ax.grid(axis="x", visible=False)
            ax.text(0.99, 0.995, "labels: rate in %; bars: 95 % Wilson interval",
                    transform=ax.transAxes, ha="right", va="top", fontsize=6.5,
                    color="#444444")
        drawn = [s for si, s in enumerate(series)
                 if any(np.asarray(p.cells)[:, si].any() for p in panels)]
        fig.legend(handles=[Patch(facecolor=sensor_color(s), edgecolor="#333333", label=s)
                            for s in drawn], loc="outside lower center", ncol=max(1, len(drawn)),
                   frameon=False)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig


# --- descent trajectories -----------------------------------------------------------------


#: Final site of a descent: truly safe / not truly safe (colour and marker both differ).
SAFE_SITE_COLOR = "#009E73"
UNSAFE_SITE_COLOR = "#D55E00"
#: Axes background where a track panel's view reaches past its map.
OUTSIDE_MAP_COLOR = "#E3EBF3"


@dataclass(frozen=True)
class TrackPanel:
    """One descent drawn over a map: the selected site at every step.

    Parameters
    ----------
    title : str
        Panel title.
    site_x_m, site_y_m, altitude_m : ndarray (n_steps,)
        Selected site (world m) and spacecraft altitude (m) per step; NaN site
        coordinates where no site was found at that step.
    target_xy_m : (float, float)
        The initial landing target.
    final_truly_safe : bool or None
        Whether the final site is truly safe; None when the last step found none.
    footprint_m : float
        Lander footprint diameter (m), drawn as a ring at the final site.
    background : MapPanel, optional
        A georeferenced ``"hazard"`` map drawn under the track (no colour bar).
    view : (xmin, xmax, ymin, ymax), optional
        Axes limits (m); default the track and the background's extent.
    nadir_x_m, nadir_y_m : ndarray (n_steps,), optional
        Spacecraft ground track, drawn when it moves.
    """

    title: str
    site_x_m: np.ndarray
    site_y_m: np.ndarray
    altitude_m: np.ndarray
    target_xy_m: tuple[float, float]
    final_truly_safe: bool | None
    footprint_m: float = 4.0
    background: MapPanel | None = None
    view: tuple[float, float, float, float] | None = None
    nadir_x_m: np.ndarray | None = None
    nadir_y_m: np.ndarray | None = None


#: Step markers: viridis without its light end, so they read on white and black alike.
_TRACK_CMAP = mcolors.ListedColormap(matplotlib.colormaps["viridis"](np.linspace(0, 0.8, 256)))


def plot_track_panels(panels: Sequence[TrackPanel], ncols: int | None = None,
                      title: str | None = None, panel_in: float = 3.1) -> Figure:
    """Small multiples of descent trajectories (paper Fig. 9, one site per step).

    Every step's selected site is a dot coloured by altitude (shared colour bar),
    joined in step order; the initial target is a blue cross; the final site carries
    the lander-footprint ring and a filled circle (truly safe) or a cross (not).
    ``ncols`` defaults to 3 per row (2 for four panels).
    """
    if not panels:
        raise InputError("panels", "need at least one panel")
    if ncols is None:  # rows of 3, but 2 x 2 rather than 3 + 1
        ncols = 2 if len(panels) == 4 else min(3, len(panels))
    if ncols < 1:
        raise InputError("ncols", f"must be >= 1, got {ncols}")
    ncols = min(ncols, len(panels))
    nrows = int(np.ceil(len(panels) / ncols))
    alts = np.concatenate([np.asarray(p.altitude_m, float) for p in panels])
    alts = alts[np.isfinite(alts)]
    vmin, vmax = (float(alts.min()), float(alts.max())) if alts.size else (0.0, 1.0)
    if vmax <= vmin:
        vmax = vmin + 1.0
    norm = mcolors.Normalize(vmin, vmax)
    with matplotlib.rc_context(_STYLE):
        # at least wide enough for the legend below a single panel
        fig = _new_figure(max(panel_in * ncols + 1.2, 6.6), panel_in * nrows + 0.8)
        axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
        for ax in axes[len(panels):]:
            ax.set_visible(False)
        hazard_im = None
        drift = False
        for ax, p in zip(axes, panels, strict=False):
            bg = p.background
            ax.set_facecolor(OUTSIDE_MAP_COLOR)
            if bg is not None and bg.extent is not None:
                data = np.asarray(bg.data, float)
                mask = ~np.isfinite(data)
                if bg.unknown is not None:
                    mask |= np.asarray(bg.unknown, bool)
                cmap = matplotlib.colormaps["gray"].with_extremes(bad=UNKNOWN_COLOR)
                hazard_im = ax.imshow(np.ma.MaskedArray(data, mask=mask), cmap=cmap, vmin=0,
                                      vmax=255, origin="upper", extent=bg.extent,
                                      interpolation="nearest", alpha=0.85)
            x = np.asarray(p.site_x_m, float)
            y = np.asarray(p.site_y_m, float)
            a = np.asarray(p.altitude_m, float)
            ok = np.isfinite(x) & np.isfinite(y)
            if p.nadir_x_m is not None and p.nadir_y_m is not None:
                nx, ny = np.asarray(p.nadir_x_m, float), np.asarray(p.nadir_y_m, float)
                if np.nanmax(np.hypot(nx - nx[0], ny - ny[0])) > 0:
                    ax.plot(nx, ny, color="#555555", linestyle=":", linewidth=1.4, zorder=3)
                    ax.plot(nx[-1:], ny[-1:], color="#555555", marker="^", markersize=6,
                            linestyle="none", zorder=3)
                    drift = True
            ax.plot(x[ok], y[ok], color=SITE_COLOR, linewidth=1.0, alpha=0.9, zorder=3)
            ax.scatter(x[ok], y[ok], c=a[ok], cmap=_TRACK_CMAP, norm=norm, s=22,
                       edgecolors="white", linewidths=0.6, zorder=4)
            tx, ty = p.target_xy_m
            ax.plot([tx], [ty], marker="x", color=TARGET_COLOR, markersize=9,
                    markeredgewidth=2.0, linestyle="none", zorder=5)
            if p.final_truly_safe is not None and ok.any():
                fx, fy = x[ok][-1], y[ok][-1]
                col = SAFE_SITE_COLOR if p.final_truly_safe else UNSAFE_SITE_COLOR
                ax.add_patch(Circle((fx, fy), 0.5 * p.footprint_m, fill=False, edgecolor=col,
                                    linewidth=1.8, zorder=6))
                ax.plot([fx], [fy], marker="o" if p.final_truly_safe else "X", color=col,
                        markersize=8, markeredgecolor="white", markeredgewidth=0.8,
                        linestyle="none", zorder=7)
            if p.view is not None:
                ax.set_xlim(p.view[0], p.view[1])
                ax.set_ylim(p.view[2], p.view[3])
            ax.set_aspect("equal", adjustable="box")
            ax.grid(False)
            ax.set_xlabel("east (m)")
            ax.set_ylabel("north (m)")
            ax.set_title(p.title, fontsize=9)
        sm = ScalarMappable(norm=norm, cmap=_TRACK_CMAP)
        cb = fig.colorbar(sm, ax=list(axes[:len(panels)]), shrink=0.7, pad=0.02)
        cb.set_label("altitude of the step (m)")
        if hazard_im is not None:
            cb2 = fig.colorbar(hazard_im, ax=list(axes[:len(panels)]), shrink=0.7, pad=0.01)
            cb2.set_label("final F-hazard (0 unsafe, 255 safe)")
        legend = [Line2D([], [], color=SITE_COLOR, marker="o", markerfacecolor="#3B528B",
                         markeredgecolor="white", label="selected site per step"),
                  Line2D([], [], color=TARGET_COLOR, marker="x", linestyle="none",
                         markersize=8, markeredgewidth=2.0, label="initial target"),
                  Line2D([], [], color=SAFE_SITE_COLOR, marker="o", linestyle="none",
                         markersize=8, label="final site, truly safe"),
                  Line2D([], [], color=UNSAFE_SITE_COLOR, marker="X", linestyle="none",
                         markersize=8, label="final site, NOT truly safe")]
        if drift:
            legend.append(Line2D([], [], color="#555555", linestyle=":", marker="^",
                                 markevery=[1], label="spacecraft nadir track (end)"))
        if any(p.background is not None for p in panels):
            legend.append(Patch(facecolor=UNKNOWN_COLOR, label="UNKNOWN"))
        fig.legend(handles=legend, loc="outside lower center",
                   ncol=min(len(legend), 3 if ncols > 1 else 2), frameon=False)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig
