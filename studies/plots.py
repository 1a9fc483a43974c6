"""Figures of a study: matplotlib (Agg) plots on plain arrays, one figure per function.

These are the figures of a study report (:mod:`studies.report`): error curves of
hazard maps against ground truth over a swept parameter, shadow misclassification
against sun elevation, the share of truly safe sites per sensor suite with 95 %
Wilson intervals (paper section III, the suite comparison), confusion matrices, and
map panels in the style of Howard & Seraji 2004, Figs. 3 and 11-13 (T-hazard and
F-hazard maps in the paper's gray scale: 0 = black = unsafe, 255 = light = safe).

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
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from scenes.errors import InputError
from studies.metrics import CLASS_NAMES, wilson_interval

#: One colour per sensor, the same in every figure (Okabe-Ito palette).
SENSOR_COLORS = {"camera": "#E69F00", "lidar": "#0072B2", "radar": "#009E73",
                 "fused": "#1A1A1A"}
#: Display order of sensors in legends and panels.
SENSOR_ORDER = ("camera", "lidar", "radar", "fused")
#: Colour of UNKNOWN cells (the dim red of :meth:`hazard.maps.HazardMap.to_png`).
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
        fig.savefig(path, format="png", dpi=dpi, facecolor="white")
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
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    sensor: str = "fused"
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None
    linestyle: str = "-"
    marker: str = "o"


@dataclass(frozen=True)
class CurvePanel:
    """One axes of curves sharing x; ``ylim`` None means automatic."""

    title: str
    ylabel: str
    curves: Sequence[Curve]
    ylim: tuple[float, float] | None = (0.0, 1.0)


def plot_curve_panels(panels: Sequence[CurvePanel], xlabel: str, title: str | None = None,
                      panel_width_in: float = 3.6, height_in: float = 3.2) -> Figure:
    """Side-by-side panels of curves against one swept parameter.

    Parameters
    ----------
    panels : sequence of CurvePanel
        At least one; each gets its own axes and y label.
    xlabel : str
        Label of the shared x axis, with units (e.g. ``"Sun elevation (deg)"``).
    title : str, optional
        Figure title.
    """
    if not panels:
        raise InputError("panels", "need at least one panel")
    with matplotlib.rc_context(_STYLE):
        fig = _new_figure(panel_width_in * len(panels), height_in)
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        handles: dict[str, object] = {}
        for ax, panel in zip(axes, panels, strict=True):
            for c in panel.curves:
                x = np.asarray(c.x, dtype=float)
                y = np.asarray(c.y, dtype=float)
                order = np.argsort(x, kind="stable")
                color = sensor_color(c.sensor)
                (line,) = ax.plot(x[order], y[order], color=color, linestyle=c.linestyle,
                                  marker=c.marker, label=c.label)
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
        if handles:
            fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                       ncol=min(len(handles), 4), frameon=False)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig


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
    """

    title: str
    data: np.ndarray
    kind: str = "hazard"
    unknown: np.ndarray | None = None
    extent: tuple[float, float, float, float] | None = None
    markers: Sequence[Marker] = field(default_factory=tuple)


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
        ax.set_xlim(panel.extent[0], panel.extent[1])
        ax.set_ylim(panel.extent[2], panel.extent[3])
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
