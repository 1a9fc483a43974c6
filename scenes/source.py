"""Where a terrain comes from: a procedural kind with its seed, or a real DEM file.

The one entry point the CLI commands and the study pipeline share.
"""

from __future__ import annotations

import os

from landsight.core.errors import InputError
from landsight.scenes.terrain import Terrain


def load_terrain(kind: str = "default", dem: str | os.PathLike | None = None, seed: int = 0,
                 size_cells: int = 256, cell_size_m: float = 0.5, *, window=None,
                 **overrides) -> Terrain:
    """A real DEM when ``dem`` is given (:func:`landsight.scenes.dem.load_dem`), else the procedural
    terrain ``kind`` (:func:`landsight.scenes.procedural.generate`, deterministic from ``seed``;
    ``overrides``: its ``rocks=``, ``craters=``, ... component overrides). ``window``: a
    :class:`landsight.scenes.dem_window.DemWindow` of the DEM to read instead of all of it."""
    if dem is not None and overrides:
        raise InputError(sorted(overrides)[0], "overrides a procedural terrain's component, "
                                               "not a DEM's (see landsight.scenes.detail)")
    if dem is not None:
        from landsight.scenes.dem import load_dem

        if window is not None:
            from landsight.scenes.dem_window import load_window

            return load_window(dem, window)
        return load_dem(dem)
    from landsight.scenes.procedural import generate

    return generate(kind, seed=seed, size_cells=size_cells, cell_size_m=cell_size_m, **overrides)
