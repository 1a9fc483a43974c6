"""Procedural terrains with exact ground truth, composed from the paper's testbed types.

Howard & Seraji (2004) tested on DEMs of Mars terrain with rock fields,
craters, cliff walls and flat surfaces (paper section III; docs/method.md section
9). This module composes those building blocks (issue 2, section 2) on a
georeferenced grid, deterministically from a seed:

* base relief: spectral fractal noise at a requested RMS slope
  (:mod:`landsight.scenes.relief`);
* a cliff wall: a straight scarp (:mod:`landsight.scenes.cliff`);
* craters: power-law size-frequency distribution, fresh simple profile
  (:mod:`landsight.scenes.craters`);
* rocks: the Golombek-Rapp model, half-buried ellipsoids (:mod:`landsight.scenes.rocks`).

They are applied in that order: relief, cliff and craters add up; rocks are
draped on the result. The label raster follows :mod:`landsight.scenes.terrain`
(ground 0, crater ``CRATER_LABEL_BASE + j``, rock ``ROCK_LABEL_BASE + i``,
rocks drawn over craters). Each component draws from its own named random stream
(``terrain.relief``, ``terrain.craters``, ``terrain.rocks`` of :mod:`landsight.core.rng`),
so switching one component off or changing its parameters leaves the others' draws
unchanged.

The terrain kinds of :func:`generate` and all their numbers are this
project's choice (the paper gives none); see :func:`kind_components`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from landsight.core.errors import Bounds, InputError, require_range
from landsight.core.rng import rng_stream
from landsight.scenes.cliff import CliffWall, cliff_elevation
from landsight.scenes.craters import CraterPopulation, add_craters, sample_craters
from landsight.scenes.grid import GeoGrid
from landsight.scenes.relief import FractalRelief, fractal_relief
from landsight.scenes.rocks import RockPopulation, add_rocks, sample_rocks
from landsight.scenes.terrain import GROUND_LABEL, Terrain, empty_craters, empty_rocks

__all__ = [
    "TERRAIN_KINDS", "CliffWall", "CraterPopulation", "FractalRelief", "RockPopulation",
    "compose", "generate", "kind_components",
]

#: The terrain kinds :func:`generate` knows ("default" plus the paper's testbed types).
TERRAIN_KINDS = ("default", "rockfield", "craters", "cliff", "flat")

#: Cells per side a procedural terrain may have, inclusive: the study config, the CLI
#: and :func:`generate` all check against this (memory is checked separately).
SIZE_CELLS_RANGE = Bounds(2, 16384)

#: Smallest crater diameter, in cells, that a kind's default population keeps.
MIN_CRATER_CELLS = 4.0

_COMPONENTS = {"relief": FractalRelief, "craters": CraterPopulation, "rocks": RockPopulation,
               "cliff": CliffWall}


def _check_seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError("--seed", f"must be an integer >= 0, got {seed!r}")
    return int(seed)


def compose(grid: GeoGrid, seed: int = 0, relief: FractalRelief | None = None,
            craters: CraterPopulation | None = None, rocks: RockPopulation | None = None,
            cliff: CliffWall | None = None, name: str | None = None) -> Terrain:
    """Build a terrain on ``grid`` from building blocks (any may be ``None``, i.e. absent).

    Parameters
    ----------
    grid : GeoGrid
        Cells of the terrain, at least 2 x 2.
    seed : int
        Non-negative seed; the same seed and parameters give identical arrays.
    relief : FractalRelief or None
        Base relief; ``None`` gives a plane at 0 m.
    craters : CraterPopulation or None
        Crater population.
    rocks : RockPopulation or None
        Rock population.
    cliff : CliffWall or None
        Scarp; its offset is measured from the grid centre.
    name : str or None
        ``Terrain.name``; default ``"procedural seed=<seed>"``.

    Returns
    -------
    Terrain
        Elevation (float32, m), labels, rock and crater tables; ``metadata``
        holds the seed and every component's parameters (JSON-ready).
    """
    seed = _check_seed(seed)
    for key, value in (("relief", relief), ("craters", craters), ("rocks", rocks),
                       ("cliff", cliff)):
        if value is not None and not isinstance(value, _COMPONENTS[key]):
            raise InputError(key, f"must be a {_COMPONENTS[key].__name__} or None, "
                                  f"got {type(value).__name__}")
    if grid.rows < 2 or grid.cols < 2:
        raise InputError("shape", f"terrain must be at least 2 x 2 cells, got {grid.shape}")
    z = (np.zeros(grid.shape) if relief is None
         else fractal_relief(grid.shape, grid.cell_size_m, relief,
                             rng_stream(seed, "terrain.relief")))
    labels = np.full(grid.shape, GROUND_LABEL, dtype=np.int32)
    if cliff is not None:
        x, y = grid.meshgrid()
        z = z + cliff_elevation(x, y, cliff, grid.center_m)
    crater_table = empty_craters()
    if craters is not None:
        crater_table = sample_craters(grid, craters, rng_stream(seed, "terrain.craters"))
        z, labels = add_craters(z, labels, grid, crater_table, craters)
    rock_table = empty_rocks()
    if rocks is not None:
        rock_table = sample_rocks(grid, rocks, rng_stream(seed, "terrain.rocks"))
        z, labels = add_rocks(z, labels, grid, rock_table)
    metadata = {
        "generator": "landsight.scenes.procedural",
        "seed": seed,
        "relief": None if relief is None else dataclasses.asdict(relief),
        "craters": None if craters is None else dataclasses.asdict(craters),
        "rocks": None if rocks is None else dataclasses.asdict(rocks),
        "cliff": None if cliff is None else dataclasses.asdict(cliff),
    }
    return Terrain(elevation_m=z.astype(np.float32), grid=grid, labels=labels,
                   rocks=rock_table, craters=crater_table,
                   name=name or f"procedural seed={seed}", metadata=metadata)


def kind_components(kind: str, grid: GeoGrid) -> dict[str, Any]:
    """The building blocks of a terrain kind on a grid (this project's choices).

    =========== ==========================================================================
    kind        components
    =========== ==========================================================================
    default     relief 4 deg RMS slope (H 0.8); craters 600 per km^2 >= 2 m, 2-50 m;
                rocks k = 0.12; a 2 m scarp (3 m wide, rising to the south-east,
                azimuth 135) at 0.3 x the grid width from the centre
    rockfield   relief 3 deg; rocks k = 0.20 (a very rocky site, like Viking Lander 2)
    craters     relief 3 deg; craters 2000 per km^2 >= 2 m, 2-60 m
    cliff       relief 3 deg; an 8 m scarp 3 m wide through the centre, rising to the east
    flat        relief 1 deg RMS slope only (smooth, hazard-free)
    =========== ==========================================================================

    Crater populations are restricted to diameters of at least
    ``MIN_CRATER_CELLS`` cells (density carried along the power law), and
    rocks default to diameters of at least two cells, so coarse grids only
    get the hazards they can show. At 0.5 m cells "default" has about 76 rocks
    of 1 m or more (all taller than 0.5 m) per 128 m x 128 m.

    Returns
    -------
    dict
        Keys ``relief``, ``craters``, ``rocks``, ``cliff``; values are the
        parameter dataclasses or ``None``.
    """
    if kind not in TERRAIN_KINDS:
        raise InputError("--terrain", f"must be one of {', '.join(TERRAIN_KINDS)}, got {kind!r}")
    d_crater = MIN_CRATER_CELLS * grid.cell_size_m
    parts: dict[str, Any] = dict.fromkeys(_COMPONENTS)
    if kind == "default":
        parts["relief"] = FractalRelief(rms_slope_deg=4.0, hurst=0.8)
        parts["craters"] = CraterPopulation(density_per_km2=600.0, d_min_m=2.0,
                                            d_max_m=50.0).with_min_diameter(d_crater)
        parts["rocks"] = RockPopulation(k=0.12)
        parts["cliff"] = CliffWall(height_m=2.0, azimuth_deg=135.0,
                                   offset_m=0.3 * grid.width_m, width_m=3.0)
    elif kind == "rockfield":
        parts["relief"] = FractalRelief(rms_slope_deg=3.0)
        parts["rocks"] = RockPopulation(k=0.20)
    elif kind == "craters":
        parts["relief"] = FractalRelief(rms_slope_deg=3.0)
        parts["craters"] = CraterPopulation(density_per_km2=2000.0, d_min_m=2.0,
                                            d_max_m=60.0).with_min_diameter(d_crater)
    elif kind == "cliff":
        parts["relief"] = FractalRelief(rms_slope_deg=3.0)
        parts["cliff"] = CliffWall(height_m=8.0, azimuth_deg=90.0, offset_m=0.0, width_m=3.0)
    else:  # flat
        parts["relief"] = FractalRelief(rms_slope_deg=1.0)
    return parts


def _apply_override(key: str, base: Any, value: Any) -> Any:
    cls = _COMPONENTS[key]
    if value is None or isinstance(value, cls):
        return value
    if not isinstance(value, dict):
        raise InputError(key, f"must be a {cls.__name__}, a dict of its fields or None, "
                              f"got {type(value).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(value) - names)
    if unknown:
        raise InputError(f"{key}.{unknown[0]}",
                         f"unknown field; allowed: {', '.join(sorted(names))}")
    return dataclasses.replace(base, **value) if base is not None else cls(**value)


def generate(kind: str = "default", seed: int = 0, size_cells: int = 256,
             cell_size_m: float = 0.5, **overrides: Any) -> Terrain:
    """A procedural square terrain of a named kind, centred on world ``(0, 0)``.

    Parameters
    ----------
    kind : str
        One of :data:`TERRAIN_KINDS` (see :func:`kind_components`).
    seed : int
        Non-negative seed; same seed, same arrays.
    size_cells : int
        Cells per side, in :data:`SIZE_CELLS_RANGE`. Default 256 (128 m at 0.5 m cells).
    cell_size_m : float
        Cell edge, metres, > 0. Default 0.5.
    **overrides
        ``relief=``, ``craters=``, ``rocks=``, ``cliff=``: ``None`` removes
        the component, a parameter dataclass replaces it, a dict replaces
        some of its fields (e.g. ``rocks={"k": 0.3}``).

    Returns
    -------
    Terrain
        ``name`` is ``"procedural:<kind> seed=<seed>"``; ``metadata`` adds
        ``kind``, ``size_cells`` and ``cell_size_m``. Elevations are near 0 m
        (zero-mean relief, symmetric scarp).

    Raises
    ------
    InputError
        Unknown kind (field ``--terrain``), bad size, cell size, seed or override.
    """
    if not isinstance(kind, str) or kind not in TERRAIN_KINDS:
        raise InputError("--terrain", f"must be one of {', '.join(TERRAIN_KINDS)}, got {kind!r}")
    if (isinstance(size_cells, bool) or not isinstance(size_cells, int | np.integer)
            or not SIZE_CELLS_RANGE.low <= size_cells <= SIZE_CELLS_RANGE.high):
        raise InputError("size_cells", f"must be an integer in {SIZE_CELLS_RANGE.describe()}, "
                                       f"got {size_cells!r}")
    cell_size_m = require_range("cell_size_m", cell_size_m, 0.0, None, low_inclusive=False)
    seed = _check_seed(seed)
    unknown = sorted(set(overrides) - set(_COMPONENTS))
    if unknown:
        raise InputError(unknown[0], f"unknown override; allowed: {', '.join(_COMPONENTS)}")
    grid = GeoGrid.centered(int(size_cells), int(size_cells), cell_size_m)
    parts = kind_components(kind, grid)
    for key, value in overrides.items():
        parts[key] = _apply_override(key, parts[key], value)
    terrain = compose(grid, seed, **parts, name=f"procedural:{kind} seed={seed}")
    terrain.metadata.update({"kind": kind, "size_cells": int(size_cells),
                             "cell_size_m": cell_size_m})
    return terrain
