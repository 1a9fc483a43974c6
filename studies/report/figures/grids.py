"""Heat maps over two swept parameters: one coloured cell per pair of values, with text.

For a two-parameter sweep (sun elevation x altitude) a rate is a table, not a curve:
:func:`plot_heatmap_panels` draws one such table per panel, each cell coloured by its
value and labelled with the value, its interval and ``n``; an empty cell is drawn in
gray with the reason it is empty.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from landsight.core.errors import InputError
from landsight.studies.report.figures.style import STYLE, grid_shape, new_figure, panel_axes

#: Colour of cells without a value.
EMPTY_CELL_COLOR = "#E6E6E6"


@dataclass(frozen=True)
class HeatmapPanel:
    """One table of values over (y value, x value).

    Parameters
    ----------
    title : str
        Panel title.
    value : ndarray (ny, nx)
        The coloured values; NaN cells are empty.
    text : sequence of sequence of str, (ny, nx)
        The text written in each cell (for an empty cell, why it is empty).
    label : str
        What the values are: colour-bar label and the series' name.
    vmin, vmax : float
        Colour scale limits.
    cmap : str
        Matplotlib colour map.
    """

    title: str
    value: np.ndarray
    text: Sequence[Sequence[str]]
    label: str
    vmin: float = 0.0
    vmax: float = 1.0
    cmap: str = "viridis"


def _dark(im, value) -> bool:
    """Whether the cell colour of ``value`` is dark (white text reads on it)."""
    if np.ma.is_masked(value):
        return False
    r, g, b, _ = im.cmap(im.norm(value))
    return 0.2126 * r + 0.7152 * g + 0.0722 * b < 0.45


def plot_heatmap_panels(panels: Sequence[HeatmapPanel], x_values: Sequence[str],
                        y_values: Sequence[str], xlabel: str, ylabel: str,
                        ncols: int | None = None, title: str | None = None,
                        cell_in: float = 0.9) -> Figure:
    """Heat maps sharing their axes: x values along columns, y values along rows (the
    first y value at the bottom).

    Parameters
    ----------
    panels : sequence of HeatmapPanel
        At least one, each of shape ``(len(y_values), len(x_values))``.
    x_values, y_values : sequence of str
        Tick labels of the columns and rows.
    xlabel, ylabel : str
        Axis labels with units.
    ncols : int, optional
        Panels per row (default all in one row).
    cell_in : float
        Size of one cell (inches).
    """
    shape = (len(y_values), len(x_values))
    for p in panels:
        if np.shape(p.value) != shape or np.shape(np.asarray(p.text, dtype=object)) != shape:
            raise InputError("value", f"panel {p.title!r}: value and text must be "
                                      f"(len(y_values), len(x_values)) = {shape}")
    nrows, ncols = grid_shape(len(panels), len(panels) if ncols is None else int(ncols))
    w = max(2.6, cell_in * shape[1] + 1.6)
    h = max(2.2, cell_in * shape[0] + 1.2)
    with matplotlib.rc_context(STYLE):
        fig = new_figure(w * ncols, h * nrows)
        axes = panel_axes(fig, nrows, ncols, len(panels))
        for ax, p in zip(axes, panels, strict=True):
            v = np.ma.masked_invalid(np.asarray(p.value, dtype=float))
            cmap = matplotlib.colormaps[p.cmap].with_extremes(bad=EMPTY_CELL_COLOR)
            im = ax.imshow(v, cmap=cmap, vmin=p.vmin, vmax=p.vmax, origin="lower",
                           aspect="auto", label=p.label)
            for r in range(shape[0]):
                for c in range(shape[1]):
                    ax.text(c, r, p.text[r][c], ha="center", va="center", fontsize=6.5,
                            color="white" if _dark(im, v[r, c]) else "black")
            ax.set_xticks(range(shape[1]), list(x_values))
            ax.set_yticks(range(shape[0]), list(y_values))
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(False)
            ax.set_title(p.title, fontsize=9)
            fig.colorbar(im, ax=ax, shrink=0.85, pad=0.02).set_label(p.label, fontsize=7)
        if title:
            fig.suptitle(title, fontsize=11)
    return fig
