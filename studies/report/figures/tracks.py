"""Descent trajectories: the site selected at every step over a map (paper Fig. 9 with
continuous retargeting), as small multiples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from landsight.studies.report.figures.maps import MapPanel, masked_map
from landsight.studies.report.figures.style import (
    OUTSIDE_MAP_COLOR,
    SAFE_SITE_COLOR,
    SITE_COLOR,
    STYLE,
    TARGET_COLOR,
    UNKNOWN_COLOR,
    UNSAFE_SITE_COLOR,
    grid_shape,
    new_figure,
    panel_axes,
)


@dataclass(frozen=True)
class TrackPanel:
    """One descent drawn over a map: the selected site at every step.

    :func:`plot_track_panels` joins the sites in step order, colours them by altitude and
    draws them over ``background``, zoomed to ``view``.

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
    if ncols is None:  # rows of 3, but 2 x 2 rather than 3 + 1
        ncols = 2 if len(panels) == 4 else min(3, max(1, len(panels)))
    nrows, ncols = grid_shape(len(panels), ncols)
    alts = np.concatenate([np.asarray(p.altitude_m, float) for p in panels])
    alts = alts[np.isfinite(alts)]
    vmin, vmax = (float(alts.min()), float(alts.max())) if alts.size else (0.0, 1.0)
    if vmax <= vmin:
        vmax = vmin + 1.0
    norm = mcolors.Normalize(vmin, vmax)
    with matplotlib.rc_context(STYLE):
        # at least wide enough for the legend below a single panel
        fig = new_figure(max(panel_in * ncols + 1.2, 6.6), panel_in * nrows + 0.8)
        axes = panel_axes(fig, nrows, ncols, len(panels))
        hazard_im = None
        drift = False
        for ax, p in zip(axes, panels, strict=True):
            bg = p.background
            ax.set_facecolor(OUTSIDE_MAP_COLOR)
            if bg is not None and bg.extent is not None:
                cmap = matplotlib.colormaps["gray"].with_extremes(bad=UNKNOWN_COLOR)
                hazard_im = ax.imshow(masked_map(bg.data, bg.unknown), cmap=cmap, vmin=0,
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
        cb = fig.colorbar(sm, ax=list(axes), shrink=0.7, pad=0.02)
        cb.set_label("altitude of the step (m)")
        if hazard_im is not None:
            cb2 = fig.colorbar(hazard_im, ax=list(axes), shrink=0.7, pad=0.01)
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
