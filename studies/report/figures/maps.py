"""Map panels in the style of Howard & Seraji 2004, Figs. 3 and 11-13.

T-hazard and F-hazard maps in the paper's gray scale (0 = black = unsafe, 255 = light =
safe), the fused certainty, the ground truth and sensor images, north-up in world metres
with the selected site (lander-footprint ring) and the target marked. UNKNOWN cells are
drawn in :data:`landsight.studies.report.figures.style.UNKNOWN_COLOR`, never as a gray level.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from landsight.core.errors import InputError
from landsight.studies.report.figures.style import (
    SITE_COLOR,
    STYLE,
    TARGET_COLOR,
    UNKNOWN_COLOR,
    grid_shape,
    new_figure,
    panel_axes,
)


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

    UNKNOWN cells and non-finite values are drawn in :data:`UNKNOWN_COLOR`.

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


def masked_map(data: np.ndarray, unknown: np.ndarray | None = None) -> np.ma.MaskedArray:
    """``data`` as float, masked where it is not finite or ``unknown`` (drawn in the
    colour map's "bad" colour)."""
    a = np.asarray(data).astype(float)
    mask = ~np.isfinite(a)
    if unknown is not None:
        mask |= np.asarray(unknown, bool)
    return np.ma.MaskedArray(a, mask=mask)


def _draw_panel(fig: Figure, ax, panel: MapPanel) -> None:
    data = np.asarray(panel.data)
    unknown = panel.unknown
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
        im = ax.imshow(masked_map(data, unknown), cmap=cmap.with_extremes(bad=UNKNOWN_COLOR),
                       vmin=vmin, vmax=vmax, **kw)
        cb = fig.colorbar(im, ax=ax, shrink=0.8, pad=0.02)
        cb.set_label(cbar_label, fontsize=7)
        cb.ax.tick_params(labelsize=7)
        if panel.kind == "safe":
            cb.set_ticks([0.25, 0.75], labels=["unsafe", "safe"])
    ax.grid(False)
    if panel.extent is not None:
        _metre_axes(ax, panel.view if panel.view is not None else panel.extent)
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


def _metre_axes(ax, lim: tuple[float, float, float, float]) -> None:
    """East/north axes in metres; projected coordinates of a real DEM (millions of metres)
    are shown from a round reference named in the label, not with Matplotlib's
    scientific offset."""
    from matplotlib.ticker import FuncFormatter

    for axis, (lo, hi), name in ((ax.xaxis, lim[:2], "east"), (ax.yaxis, lim[2:], "north")):
        ref = 0.0
        if max(abs(lo), abs(hi)) >= 1e4:
            ref = float(np.floor(min(lo, hi) / 1e3) * 1e3)
        if ref:
            axis.set_major_formatter(FuncFormatter(lambda v, _, r=ref: f"{v - r:g}"))
            axis.set_label_text(f"{name} {'-' if ref > 0 else '+'} {abs(ref):.0f} (m)")
        else:
            axis.set_label_text(f"{name} (m)")


def plot_map_panels(panels: Sequence[MapPanel], ncols: int = 4, title: str | None = None,
                    panel_in: float = 2.9) -> Figure:
    """A grid of map panels (sensor image, T-hazard maps, F-hazard, certainty, truth).

    UNKNOWN cells of every panel are drawn in :data:`UNKNOWN_COLOR`; a legend below
    the figure names it and the site/target markers.
    """
    nrows, ncols = grid_shape(len(panels), ncols)
    with matplotlib.rc_context(STYLE):
        fig = new_figure(panel_in * ncols + 0.6, panel_in * nrows + 0.7)
        for ax, panel in zip(panel_axes(fig, nrows, ncols, len(panels)), panels, strict=True):
            _draw_panel(fig, ax, panel)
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
