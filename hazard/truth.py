"""Ground-truth hazard from the true terrain (Howard & Seraji 2004, section III).

The paper scores each sensor suite against ground truth. Here truth comes from the
terrain itself at full resolution: for every cell, with the lander footprint centred
on it,

* ``slope_deg``: slope of the least-squares plane over the footprint (the same fit
  as :mod:`hazard.terrain_features`, window = footprint, square);
* ``obstacle_m``: the highest obstacle under the footprint, the larger of
  - the tallest rock of the terrain's rock table whose disc intersects the footprint
    square (catches rocks too small for the DEM), and
  - the DEM's relief about that plane (largest absolute residual, catches relief
    that has no table entry - crater rims, rocks of a real DEM).

``binary`` truth is 255 (safe) where ``slope_deg <= slope_limit_deg`` and
``obstacle_m <= obstacle_limit_m``, else 0; ``graded`` truth applies the T-hazard
rule base (Table I, scaled by the lander) to ``(slope_deg, obstacle_m)``.
The square footprint is a project default (the fit's window is square); a disc
footprint would differ only in the corners.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hazard.fuzzy.rules import RuleBase
from hazard.lander import LanderSpec
from hazard.maps import HazardMap
from hazard.rulebases import load_rule_base
from hazard.terrain_features import terrain_features, window_cells
from scenes.errors import InputError
from scenes.grid import GeoGrid
from scenes.terrain import Terrain


@dataclass(frozen=True, eq=False)
class TruthMaps:
    """Ground truth on the terrain's grid.

    Attributes
    ----------
    binary : HazardMap
        255 safe / 0 unsafe (sensor ``"truth"``), layers ``slope_deg``, ``obstacle_m``.
    graded : HazardMap
        The rule base on the true characteristics (sensor ``"truth"``).
    slope_deg, obstacle_m, rock_height_m, relief_m : ndarray float64
        True characteristics per cell (0 under ``unknown``).
    unknown : ndarray bool
        Cells whose footprint has too little valid DEM.
    grid : GeoGrid
    lander : LanderSpec
    """

    binary: HazardMap
    graded: HazardMap
    slope_deg: np.ndarray
    obstacle_m: np.ndarray
    rock_height_m: np.ndarray
    relief_m: np.ndarray
    unknown: np.ndarray
    grid: GeoGrid
    lander: LanderSpec

    @property
    def safe(self) -> np.ndarray:
        """Boolean: known and safe."""
        return (self.binary.value > 127.5) & ~self.unknown


def max_rock_height_under_footprint(rocks: np.ndarray, grid: GeoGrid,
                                    footprint_m: float) -> np.ndarray:
    """Tallest rock whose disc intersects the square footprint centred on each cell.

    Parameters
    ----------
    rocks : structured ndarray with ``x_m, y_m, diameter_m, height_m``
    grid : GeoGrid
    footprint_m : float
        Side of the square footprint (m).

    Returns
    -------
    ndarray float64 (rows, cols)
        Height (m); 0 where no rock intersects.
    """
    out = np.zeros(grid.shape)
    half = 0.5 * float(footprint_m)
    xs, ys = grid.x_centers_m, grid.y_centers_m
    s = grid.cell_size_m
    for rock in np.asarray(rocks):
        r = 0.5 * float(rock["diameter_m"])
        reach = half + r
        x0, y0 = float(rock["x_m"]), float(rock["y_m"])
        # candidate columns/rows (cell centres within reach), then the exact test
        c_lo = max(0, int(np.floor((x0 - reach - grid.origin_x_m) / s)))
        c_hi = min(grid.cols, int(np.ceil((x0 + reach - grid.origin_x_m) / s)) + 1)
        r_lo = max(0, int(np.floor((grid.origin_y_m - (y0 + reach)) / s)))
        r_hi = min(grid.rows, int(np.ceil((grid.origin_y_m - (y0 - reach)) / s)) + 1)
        if c_lo >= c_hi or r_lo >= r_hi:
            continue
        dx = np.maximum(np.abs(xs[c_lo:c_hi] - x0) - half, 0.0)
        dy = np.maximum(np.abs(ys[r_lo:r_hi] - y0) - half, 0.0)
        hit = dy[:, None] ** 2 + dx[None, :] ** 2 <= r * r
        block = out[r_lo:r_hi, c_lo:c_hi]
        np.maximum(block, np.where(hit, float(rock["height_m"]), 0.0), out=block)
    return out


def ground_truth(terrain: Terrain, lander: LanderSpec | None = None,
                 rule_base: RuleBase | None = None, relief: str = "max") -> TruthMaps:
    """Binary and graded ground-truth hazard of a terrain for a lander.

    Parameters
    ----------
    terrain : Terrain
        True DEM (full resolution) with its rock table.
    lander : LanderSpec, optional
        Footprint and limits (default ``LanderSpec()``).
    rule_base : RuleBase, optional
        For the graded truth; inputs ``slope_deg`` and ``roughness_m`` (fed with
        ``obstacle_m``). Default: the shipped ``table1`` scaled by ``lander``.
    relief : {"max", "max_exact"}
        DEM relief method (see :mod:`hazard.terrain_features`); ``"max"`` is O(N) and,
        for an isolated spike, an upper bound of the exact value.

    Returns
    -------
    TruthMaps
    """
    if not isinstance(terrain, Terrain):
        raise InputError("terrain", f"must be a scenes.terrain.Terrain, got {type(terrain)}")
    if relief not in ("max", "max_exact"):
        raise InputError("relief", f"must be 'max' or 'max_exact', got {relief!r}")
    lander = lander or LanderSpec()
    grid = terrain.grid
    n = window_cells(lander.footprint_m, grid.cell_size_m)
    f = terrain_features(terrain.elevation_m, grid.cell_size_m, window=n,
                         unknown=terrain.nodata_mask, roughness=relief)
    rock_h = max_rock_height_under_footprint(terrain.rocks, grid, lander.footprint_m)
    obstacle = np.maximum(rock_h, f.roughness_m)
    unknown = f.unknown
    obstacle[unknown] = 0.0
    rock_h[unknown] = 0.0
    safe = (f.slope_deg <= lander.slope_limit_deg) & (obstacle <= lander.obstacle_limit_m)
    layers = {"slope_deg": f.slope_deg.astype(np.float32),
              "obstacle_m": obstacle.astype(np.float32)}
    meta = {"lander": lander.to_dict(), "window_cells": n, "relief": relief,
            "terrain": terrain.name}
    binary = HazardMap(value=np.where(safe, 255.0, 0.0).astype(np.float32), unknown=unknown,
                       grid=grid, sensor="truth", layers=dict(layers),
                       metadata=dict(meta, kind="binary"))
    rb = rule_base or load_rule_base("table1", lander=lander)
    inf = rb.infer({"slope_deg": f.slope_deg, "roughness_m": obstacle}, unknown=unknown,
                   keep_strengths=False)
    graded = HazardMap(value=inf.output.astype(np.float32), unknown=inf.unknown, grid=grid,
                       sensor="truth", layers=dict(layers),
                       metadata=dict(meta, kind="graded", rule_base=rb.name))
    return TruthMaps(binary=binary, graded=graded, slope_deg=f.slope_deg, obstacle_m=obstacle,
                     rock_height_m=rock_h, relief_m=f.roughness_m, unknown=unknown, grid=grid,
                     lander=lander)
