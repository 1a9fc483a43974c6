"""Ground-truth hazard from the true terrain: what every study number is scored against.

Howard & Seraji 2004 (section III) score each sensor suite against ground truth. Here
truth comes from the terrain itself at full resolution, with every cell taken as the
lander's centre. Two models (``model``, study key ``truth``):

``"contact"`` (default)
    Lander-contact safety (:mod:`landsight.hazard.contact`): the lander stands on its footpads,
    tilts by the plane through the pads that carry it, and fails where tilt exceeds
    its limit or terrain under the base plate rises above the belly clearance, for
    every sampled heading. The terrain is the DEM with each rock of the terrain's rock
    table raised to its true peak (:func:`surface_with_rock_peaks`): a DEM samples a
    rock at cell centres and misses its top. Layers ``tilt_deg``, ``protrusion_m``.
``"plane-fit"``
    The earlier reading of section III, kept for comparison: the least-squares plane
    over the square footprint window (:mod:`landsight.hazard.terrain_features`) gives
    ``slope_deg``; ``obstacle_m`` is the larger of the tallest rock of the rock table
    whose disc meets the footprint square and the DEM's largest residual about the
    plane. Layers ``slope_deg``, ``obstacle_m``, ``rock_height_m``, ``relief_m``.

``binary`` truth is 255 (safe) / 0 (unsafe); ``graded`` truth applies the T-hazard rule
base (Table I, input sets scaled by the lander's limits) to the model's two
characteristics: (tilt, protrusion) or (slope, obstacle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.contact import lander_contact
from landsight.hazard.fuzzy.rules import RuleBase
from landsight.hazard.lander import LanderSpec
from landsight.hazard.maps import HazardMap
from landsight.hazard.rulebases import load_rule_base
from landsight.hazard.terrain_features import terrain_features, window_cells
from landsight.scenes.grid import GeoGrid
from landsight.scenes.terrain import ROCK_LABEL_BASE, Terrain

#: Ground-truth models (study key ``truth``); the first is the default.
TRUTH_MODELS = ("contact", "plane-fit")
#: The two characteristics each model scores, in rule-base input order.
TRUTH_LAYERS = {"contact": ("tilt_deg", "protrusion_m"),
                "plane-fit": ("slope_deg", "obstacle_m")}


@dataclass(frozen=True, eq=False)
class TruthMaps:
    """Ground truth on the terrain's grid.

    Attributes
    ----------
    binary : HazardMap
        255 safe / 0 unsafe (sensor ``"truth"``), with the model's layers.
    graded : HazardMap
        The rule base on the model's two characteristics (sensor ``"truth"``).
    layers : dict of str to ndarray float64 (rows, cols)
        The model's characteristics (:data:`TRUTH_LAYERS` and, for ``plane-fit``,
        ``rock_height_m`` and ``relief_m``); 0 under ``unknown``.
    unknown : ndarray bool
        Cells the model cannot judge (UNKNOWN DEM under the lander, or off the map).
    grid : GeoGrid
    lander : LanderSpec
    model : str
        One of :data:`TRUTH_MODELS`.
    """

    binary: HazardMap
    graded: HazardMap
    layers: dict
    unknown: np.ndarray
    grid: GeoGrid
    lander: LanderSpec
    model: str

    @property
    def safe(self) -> np.ndarray:
        """Boolean: known and safe."""
        return (self.binary.value > 127.5) & ~self.unknown


def surface_with_rock_peaks(terrain: Terrain) -> np.ndarray:
    """The DEM with each rock's true peak in the cell that holds the rock's centre (m).

    :func:`landsight.scenes.rocks.add_rocks` drapes a rock over the cells whose centres it covers,
    so the cell holding the rock's centre has ``ground + h sqrt(1 - (d / R)^2)`` at its
    own centre, not the peak ``ground + h`` (and a rock narrower than a cell may cover
    no cell centre at all). Where that cell's label is this rock or plain ground, its
    height is raised by the difference; rocks centred off the grid, or under a taller
    rock at that cell, leave the DEM as it is.

    Returns
    -------
    ndarray float64 (rows, cols)
    """
    z = np.asarray(terrain.elevation_m, dtype=np.float64).copy()
    rocks = np.asarray(terrain.rocks)
    if rocks.size == 0:
        return z
    grid = terrain.grid
    r, c = grid.rc_of(rocks["x_m"], rocks["y_m"])
    r, c = np.asarray(r), np.asarray(c)
    inside = (r >= 0) & (r < grid.rows) & (c >= 0) & (c < grid.cols)
    idx = np.flatnonzero(inside)
    r, c = r[idx], c[idx]
    lab = terrain.labels[r, c]
    own = (lab == ROCK_LABEL_BASE + idx) | (lab < ROCK_LABEL_BASE)  # this rock, or no rock
    idx, r, c = idx[own], r[own], c[own]
    xc, yc = grid.xy_of(r, c)
    radius = 0.5 * rocks["diameter_m"][idx]
    height = rocks["height_m"][idx]
    s2 = ((xc - rocks["x_m"][idx]) ** 2 + (yc - rocks["y_m"][idx]) ** 2) / (radius * radius)
    sampled = height * np.sqrt(np.clip(1.0 - s2, 0.0, None))
    np.maximum.at(z, (r, c), z[r, c] + (height - sampled))
    return z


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
                 rule_base: RuleBase | None = None, model: str = "contact",
                 relief: str = "max") -> TruthMaps:
    """Binary and graded ground-truth hazard of a terrain for a lander.

    Parameters
    ----------
    terrain : Terrain
        True DEM (full resolution) with its rock table.
    lander : LanderSpec, optional
        Geometry and limits (default ``LanderSpec()``).
    rule_base : RuleBase, optional
        For the graded truth; inputs ``slope_deg`` and ``roughness_m`` (fed with tilt and
        protrusion, or slope and obstacle). Default: the shipped ``table1`` scaled by
        ``lander``.
    model : {"contact", "plane-fit"}
        Truth model (module docstring).
    relief : {"max", "max_exact"}
        ``plane-fit`` only: DEM relief method (see :mod:`landsight.hazard.terrain_features`).

    Returns
    -------
    TruthMaps
    """
    if not isinstance(terrain, Terrain):
        raise InputError("terrain", f"must be a scenes.terrain.Terrain, got {type(terrain)}")
    if model not in TRUTH_MODELS:
        raise InputError("truth", f"must be one of {', '.join(TRUTH_MODELS)}, got {model!r}")
    if relief not in ("max", "max_exact"):
        raise InputError("relief", f"must be 'max' or 'max_exact', got {relief!r}")
    lander = lander or LanderSpec()
    grid = terrain.grid
    meta = {"lander": lander.to_dict(), "terrain": terrain.name, "truth_model": model}
    if model == "contact":
        cm = lander_contact(surface_with_rock_peaks(terrain), grid.cell_size_m, lander,
                            unknown=terrain.nodata_mask)
        unknown = cm.unknown
        layers = {"tilt_deg": np.where(unknown, 0.0, cm.tilt_deg),
                  "protrusion_m": np.where(unknown, 0.0, cm.protrusion_m)}
        safe = cm.safe
        meta["yaws_deg"] = list(cm.geometry.yaws_deg)
    else:
        n = window_cells(lander.footprint_m, grid.cell_size_m)
        f = terrain_features(terrain.elevation_m, grid.cell_size_m, window=n,
                             unknown=terrain.nodata_mask, roughness=relief)
        rock_h = max_rock_height_under_footprint(terrain.rocks, grid, lander.footprint_m)
        unknown = f.unknown
        obstacle = np.where(unknown, 0.0, np.maximum(rock_h, f.roughness_m))
        layers = {"slope_deg": f.slope_deg, "obstacle_m": obstacle,
                  "rock_height_m": np.where(unknown, 0.0, rock_h), "relief_m": f.roughness_m}
        safe = ((f.slope_deg <= lander.slope_limit_deg)
                & (obstacle <= lander.obstacle_limit_m) & ~unknown)
        meta.update(window_cells=n, relief=relief)
    first, second = TRUTH_LAYERS[model]
    map_layers = {k: layers[k].astype(np.float32) for k in (first, second)}
    binary = HazardMap(value=np.where(safe, 255.0, 0.0).astype(np.float32), unknown=unknown,
                       grid=grid, sensor="truth", layers=dict(map_layers),
                       metadata=dict(meta, kind="binary"))
    rb = rule_base or load_rule_base("table1", lander=lander)
    inf = rb.infer({"slope_deg": layers[first], "roughness_m": layers[second]},
                   unknown=unknown, keep_strengths=False)
    graded = HazardMap(value=inf.output.astype(np.float32), unknown=inf.unknown, grid=grid,
                       sensor="truth", layers=dict(map_layers),
                       metadata=dict(meta, kind="graded", rule_base=rb.name))
    return TruthMaps(binary=binary, graded=graded, layers=layers, unknown=unknown, grid=grid,
                     lander=lander, model=model)
