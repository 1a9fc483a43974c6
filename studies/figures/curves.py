"""Curves against a swept parameter: one axes per panel, one line (and band) per series.

The error curves of a study report (:mod:`landsight.studies.figures.errors`): hazard-map
errors against ground truth over a swept parameter or over altitude during a descent,
and shadow misclassification against sun elevation. Each line keeps its sensor's colour
(:data:`landsight.studies.figures.style.SENSOR_COLORS`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from landsight.core.errors import InputError
from landsight.studies.figures.style import STYLE, grid_shape, new_figure, panel_axes, sensor_color


@dataclass(frozen=True)
class Curve:
    """One line of a curve panel, in its sensor's colour, with an optional band.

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
    nrows, ncols = grid_shape(len(panels), len(panels) if ncols is None else int(ncols))
    if xscale not in ("linear", "log"):
        raise InputError("xscale", f"must be 'linear' or 'log', got {xscale!r}")
    with matplotlib.rc_context(STYLE):
        fig = new_figure(panel_width_in * ncols, height_in * nrows + 0.3 * (nrows > 1))
        axes = panel_axes(fig, nrows, ncols, len(panels))
        handles: dict[str, object] = {}
        for ax, panel in zip(axes, panels, strict=True):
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

