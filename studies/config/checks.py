"""Checks of a whole study at load time, over every sample's sizes and positions.

A sample's config is valid key by key (:mod:`landsight.studies.config.study`), yet its terrain
may not fit in memory or its landing target may lie far off its map. The CLI refuses
those from its estimates (:mod:`landsight.studies.config.sizes`) and
:func:`landsight.fusion.site.check_target_near`; a study is refused by the same
numbers when it loads, before any sample runs, instead of a worker dying half-way.

The sweep is a cartesian product, so the worst case of each swept key (the largest
terrain, the finest fusion cell, the farthest target) is itself a sample: the checks run
over the extremes of every numeric key and over every DEM, not over every sample.
"""

from __future__ import annotations

import itertools
from typing import Any

from landsight.studies.config.sensors import beam_grid
from landsight.studies.config.study import RangeSpec, StudyConfig


def _values(study: StudyConfig, key: str, base: Any, numeric: bool = True) -> list:
    """The values ``key`` takes over the sweep (its base value where it is not swept);
    for a numeric key only its extremes."""
    spec = study.sweep.get(key)
    if isinstance(spec, RangeSpec):
        vals = [spec.start, spec.stop] if spec.count() > 1 else [spec.start]
    elif isinstance(spec, list) and spec:
        vals = list(spec)
    else:
        return [base]
    nums = [v for v in vals if isinstance(v, int | float) and not isinstance(v, bool)]
    if numeric and nums:  # a non-number is the sample's own error, when it is built
        return sorted({min(nums), max(nums)})
    return list(dict.fromkeys(vals))


def _terrain_extent(study: StudyConfig, dem: str | None, size: int, cell: float):
    """``(cells held in memory, (x0, y0, x1, y1) of the whole terrain, key)``."""
    from landsight.scenes import dem_window as dw
    from landsight.scenes.grid import GeoGrid

    if dem is None:
        return size * size, GeoGrid.centered(size, size, cell).bounds, "terrain.size_cells"
    from landsight.scenes.dem import dem_info

    info = dem_info(dem)
    mode = study.terrain.dem_read
    whole = mode == "whole" or (mode == "auto" and info.cells <= dw.WHOLE_DEM_MAX_CELLS)
    cells = info.cells if whole else dw.WINDOW_MAX_CELLS + dw.SKIRT_MAX_SIDE ** 2
    return cells, info.grid.bounds, "terrain.dem"


def check_samples(study: StudyConfig) -> None:
    """Refuse a study one of whose samples would not fit in memory (its terrain's scene
    and truth, the fused grid, a beam sensor's rays) or lands from a target farther from
    its terrain than the terrain's diagonal (as ``landsight select`` refuses).

    Raises
    ------
    InputError
        Naming the study key (``terrain.size_cells``, ``terrain.dem``,
        ``fusion.cell_size_m``, ``sensors.<sensor>.subrays``, ``site.target_x_m``).
    """
    from landsight.fusion.site import check_target_near
    from landsight.renderers.ray_budget import BEAM_RAY_BYTES
    from landsight.studies.config.sizes import (
        SCENE_BYTES_PER_CELL,
        TRUTH_BYTES_PER_CELL,
        fused_grid_bytes,
        require_memory,
    )

    t, site, fusion = study.terrain, study.site, study.fusion
    terrains = itertools.product(
        _values(study, "terrain.dem", t.dem, numeric=False),
        _values(study, "terrain.size_cells", t.size_cells),
        _values(study, "terrain.cell_size_m", t.cell_size_m))
    for dem, size, cell in terrains:
        if dem is not None and not isinstance(dem, str) or not isinstance(size, int) or \
                not isinstance(cell, int | float):
            continue  # not a value the schema takes: the sample's own error says so
        cells, bounds, key = _terrain_extent(study, dem, size, cell)
        # every sample builds the scene and computes the truth of its terrain
        require_memory(key, (SCENE_BYTES_PER_CELL + TRUTH_BYTES_PER_CELL) * cells,
                       f"the scene and truth of a sample's {cells:.4g}-cell terrain")
        x0, y0, x1, y1 = bounds
        for fcell in _values(study, "fusion.cell_size_m", fusion.cell_size_m):
            if isinstance(fcell, int | float) and fcell > 0:
                require_memory("fusion.cell_size_m",
                               fused_grid_bytes(x1 - x0, y1 - y0, fcell, len(study.suite)),
                               f"a fused grid of {x1 - x0:.4g} x {y1 - y0:.4g} m at "
                               f"{fcell:g} m")
        cx, cy = (0.0, 0.0) if study.coordinates == "world" else ((x0 + x1) / 2,
                                                                    (y0 + y1) / 2)
        for tx, ty in itertools.product(_values(study, "site.target_x_m", site.target_x_m),
                                        _values(study, "site.target_y_m", site.target_y_m)):
            if isinstance(tx, int | float) and isinstance(ty, int | float):
                check_target_near("site.target_x_m", cx + tx, cy + ty, bounds,
                                  f" of a sample's terrain ({study.coordinates} "
                                  "coordinates)")
    for sensor in ("lidar", "radar"):
        if sensor not in study.suite and "suite" not in study.sweep:
            continue
        sc = getattr(study.sensors, sensor)
        beams = _values(study, f"sensors.{sensor}.beams", sc.beams)
        subrays = _values(study, f"sensors.{sensor}.subrays", sc.subrays)
        grids = [(b, b) if isinstance(b, int) else tuple(b) for b in beams
                 if isinstance(b, int) or (isinstance(b, list | tuple) and len(b) == 2
                                           and all(isinstance(v, int) for v in b))]
        rows, cols = max(grids, key=lambda g: g[0] * g[1], default=beam_grid(sc))
        k = max((s for s in subrays if isinstance(s, int)), default=sc.subrays)
        require_memory(f"sensors.{sensor}.subrays", BEAM_RAY_BYTES * rows * cols * k,
                       f"casting {rows} x {cols} {sensor} beams of {k} sub-rays")
