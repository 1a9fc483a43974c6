"""The report's 3-D view of a sample: the terrain coloured by the F-hazard, with the site.

:func:`figure_view3d` rebuilds the sample's terrain DEM from its config (else reads its
lidar elevation map), cuts it to the known part of the fused map when that is small, and
renders it with :mod:`landsight.studies.report.view3d` in a child process; when it cannot
render here, the figure says why instead of an image.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.studies.report.figures.item import FigureItem, write_csv
from landsight.studies.report.figures.windows import known_bounds
from landsight.studies.report.results import (
    StudyResults,
    lander_footprint_m,
    target_world_m,
    to_float,
)


def _terrain_elevation(rec: dict, sdir: Path):
    """The terrain DEM of a sample: regenerated from its config, else the lidar elevation map."""
    from pydantic import ValidationError

    from landsight.studies.config.build import terrain as make_terrain
    from landsight.studies.config.study import TerrainConfig

    try:
        t = make_terrain(TerrainConfig.model_validate(rec.get("config", {}).get("terrain", {})))
        z = np.where(t.nodata_mask, np.nan, t.elevation_m) if t.nodata_mask is not None \
            else t.elevation_m
        return z, t.grid, "ground-truth terrain DEM"
    except (InputError, ValidationError, OSError):
        pass  # e.g. a DEM file that has moved since the study ran
    tif = sdir / "lidar_elevation.tif"
    if tif.is_file():
        from landsight.scenes.dem import load_dem

        t = load_dem(tif)
        return (np.where(t.nodata_mask, np.nan, t.elevation_m), t.grid,
                "lidar elevation map (the terrain DEM could not be rebuilt)")
    raise InputError("terrain", "no terrain DEM and no lidar_elevation.tif for the 3-D view")


def _crop_dem_to_known(z: np.ndarray, zgrid, hgrid, unknown: np.ndarray, points: Sequence,
                       context: float = 1.0):
    """Cut the DEM to a square window around the known fused cells (and ``points``),
    ``context`` times their extent on each side, when that is less than half the DEM.

    Returns ``(z, grid, cropped)``.
    """
    from landsight.scenes.grid import GeoGrid

    kb = known_bounds(hgrid, unknown)
    if kb is None:
        return z, zgrid, False
    xs = [kb[0], kb[2], *[p[0] for p in points]]
    ys = [kb[1], kb[3], *[p[1] for p in points]]
    side = max(max(xs) - min(xs), max(ys) - min(ys)) * (1 + 2 * context)
    if side >= 0.5 * min(zgrid.width_m, zgrid.height_m):
        return z, zgrid, False
    cx, cy = 0.5 * (min(xs) + max(xs)), 0.5 * (min(ys) + max(ys))
    cs = zgrid.cell_size_m
    c0 = max(0, int(np.floor((cx - side / 2 - zgrid.origin_x_m) / cs)))
    c1 = min(zgrid.cols, int(np.ceil((cx + side / 2 - zgrid.origin_x_m) / cs)))
    r0 = max(0, int(np.floor((zgrid.origin_y_m - (cy + side / 2)) / cs)))
    r1 = min(zgrid.rows, int(np.ceil((zgrid.origin_y_m - (cy - side / 2)) / cs)))
    if r1 - r0 < 2 or c1 - c0 < 2:
        return z, zgrid, False
    g = GeoGrid(zgrid.origin_x_m + c0 * cs, zgrid.origin_y_m - r0 * cs, cs, r1 - r0, c1 - c0)
    return np.asarray(z)[r0:r1, c0:c1], g, True


def figure_view3d(res: StudyResults, i: int, out_dir: Path) -> FigureItem:
    """The terrain in 3-D, coloured by the F-hazard, with the selected site and target."""
    from landsight.core.exr import read_exr
    from landsight.scenes.grid import GeoGrid
    from landsight.studies.report.view3d import render_in_subprocess, terrain_view_data

    rec = res.records[i]
    sid = rec["sample_id"]
    sdir = res.sample_dir(sid)
    key = f"view3d_{sid}"
    title = f"3-D view of {sid}: terrain coloured by F-hazard"
    try:
        z, zgrid, source = _terrain_elevation(rec, sdir)
        ch, meta = read_exr(sdir / "fused.exr")
        hgrid = GeoGrid.from_dict(meta["grid"])
    except InputError as exc:
        return FigureItem(key, title, "", note=f"The 3-D view is missing: {exc}")
    site = rec["metrics"].get("site", {})
    site_xy = ((to_float(site["x_m"]), to_float(site["y_m"])) if site.get("found")
               and math.isfinite(to_float(site.get("x_m"))) else None)
    target_xy = target_world_m(rec)
    foot = lander_footprint_m(rec.get("config", {}))
    unknown = ch.get("unknown", np.zeros_like(ch["H"])) > 0.5
    z, zgrid, cropped = _crop_dem_to_known(z, zgrid, hgrid, unknown,
                                           [p for p in (site_xy, target_xy) if p is not None])
    view = terrain_view_data(z, zgrid, ch["H"], unknown, hgrid, site_xy_m=site_xy,
                             target_xy_m=target_xy, footprint_m=foot)
    rows = {"x_m": view.x_m.ravel(), "y_m": view.y_m.ravel(), "z_m": view.z_m.ravel(),
            "f_hazard": view.hazard.ravel()}
    csv = write_csv(out_dir / f"{key}.csv", rows)
    png = out_dir / f"{key}.png"
    ok, why = render_in_subprocess(view, png)
    caption = (f"The {source} ({view.x_m.shape[1]} x {view.x_m.shape[0]} vertices drawn; "
               f"elevation {np.nanmin(view.z_m):.1f} to {np.nanmax(view.z_m):.1f} m, drawn "
               f"with vertical exaggeration {view.z_exaggeration:g}x) seen from the south-east, "
               f"coloured by the F-hazard in the paper's gray scale (black unsafe, light safe); "
               f"dark red where the fused map is UNKNOWN or does not reach. Orange: the "
               f"selected site (ring = {foot:g} m lander footprint); blue: the original target. "
               + ("The terrain is cut to a window around the known part of the F-hazard map "
                  "(a small part of the terrain at the final step of a low descent). "
                  if cropped else "")
               + "The CSV holds the drawn vertices and their F-hazard.")
    if not ok:
        return FigureItem(key, title, caption, None, csv, note=why)
    return FigureItem(key, title, caption, png, csv)
