"""The report's figure style: fixed colours, matplotlib rc settings, figures without pyplot.

Colours are fixed per sensor (Okabe-Ito, colour-blind safe) so that a sensor looks the
same in every figure; UNKNOWN cells are drawn in one distinct colour, never as a gray
level. Figures are built without pyplot (no global state, safe off-screen) on an
explicit Agg canvas; :func:`save_png` writes one.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

# The Agg canvas is attached explicitly (no pyplot): no display, no global figure state.
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from landsight.core.errors import InputError

#: One colour per sensor, the same in every figure (Okabe-Ito palette).
SENSOR_COLORS = {"camera": "#E69F00", "lidar": "#0072B2", "radar": "#009E73",
                 "fused": "#1A1A1A"}
#: Colour of UNKNOWN cells (the dim red of :data:`landsight.hazard.maps.UNKNOWN_BGR`).
UNKNOWN_COLOR = (120 / 255, 40 / 255, 40 / 255)
#: Line styles that tell groups (suites, rule sets) apart within one sensor colour.
GROUP_LINESTYLES = ("-", "--", ":", "-.")
GROUP_MARKERS = ("o", "s", "^", "D", "v", "P")
#: Colours of series that are not sensors (suites, rule sets), Okabe-Ito colours apart
#: from the sensors' own.
GROUP_COLORS = ("#1A1A1A", "#CC79A7", "#56B4E9", "#D55E00")
#: Site and target markers on maps (and in the 3-D view).
SITE_COLOR = "#D55E00"
TARGET_COLOR = "#56B4E9"
#: Final site of a descent: truly safe / not truly safe (colour and marker both differ).
SAFE_SITE_COLOR = "#009E73"
UNSAFE_SITE_COLOR = "#D55E00"
#: Axes background where a track panel's view reaches past its map.
OUTSIDE_MAP_COLOR = "#E3EBF3"

STYLE = {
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


def new_figure(width_in: float, height_in: float) -> Figure:
    """A constrained-layout figure of ``width_in`` x ``height_in`` inches on an Agg canvas."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Write ``fig`` as a PNG (white background) and return the path."""
    path = Path(path)
    with matplotlib.rc_context(STYLE):
        fig.savefig(path, format="png", dpi=dpi, facecolor="white", bbox_inches="tight",
                    pad_inches=0.08)  # legends below wide panels never clipped
    return path


def count_series(fig: Figure) -> tuple[int, ...]:
    """Per axes of ``fig`` (colour bars included, with 0), the number of series drawn:
    distinct labels of its lines, bars, bands, images and error bars. Drawing functions
    label every artist of a series with the series' name (matplotlib names unlabelled
    artists ``_child...``, which do not count)."""
    counts = []
    for ax in fig.axes:
        artists = [*ax.lines, *ax.collections, *ax.patches, *ax.images, *ax.containers]
        labels = {a.get_label() for a in artists}
        counts.append(sum(1 for lab in labels if lab and not lab.startswith("_")))
    return tuple(counts)


def grid_shape(n_panels: int, ncols: int) -> tuple[int, int]:
    """``(nrows, ncols)`` of a grid of ``n_panels`` (>= 1) with at most ``ncols`` (>= 1)
    per row; ``ncols`` shrinks to ``n_panels``."""
    if n_panels < 1:
        raise InputError("panels", "need at least one panel")
    if ncols < 1:
        raise InputError("ncols", f"must be >= 1, got {ncols}")
    ncols = min(ncols, n_panels)
    return int(np.ceil(n_panels / ncols)), ncols


def panel_axes(fig: Figure, nrows: int, ncols: int, n_panels: int) -> np.ndarray:
    """The first ``n_panels`` axes of an ``nrows`` x ``ncols`` grid, row by row; the
    axes left over are hidden. Call it inside ``matplotlib.rc_context(STYLE)``."""
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return axes[:n_panels]
