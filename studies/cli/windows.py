"""What a command's sensors see of the terrain, said on stderr: a stated crop.

Issue 17, point 5, for ``render`` and ``scan``: a DEM of more than 4096^2 posts (or any
with ``--dem-read window``) is read as a study sample reads it
(:mod:`landsight.studies.experiment.windowing`): the window around the sensors' footprints plus a
margin, with the whole DEM at low resolution as a skirt for the far field. Where a view
runs past the DEM itself there is nothing to show, and :func:`crop_warnings` says how
much of its footprint falls off.
"""

from __future__ import annotations

from landsight.scenes.dem_window import (
    TerrainSite,
    View,
    off_terrain_fraction,
)

#: A view with more than this share of its footprint off the terrain gets a warning.
CROP_WARNING_FRACTION = 0.01


def crop_warnings(views: list[View], site: TerrainSite) -> list[str]:
    """One line per view whose footprint (out to 10 sensor heights) falls off the whole
    terrain by more than :data:`CROP_WARNING_FRACTION`: those pixels or beams see none."""
    lines = []
    b = site.bounds
    for v in views:
        f = off_terrain_fraction(v, site.reference_elevation_m, b)
        if f > CROP_WARNING_FRACTION:
            lines.append(f"{f:.0%} of the {v.name}'s ground footprint falls off the terrain "
                         f"(x {b[0]:.6g}..{b[2]:.6g} m, y {b[1]:.6g}..{b[3]:.6g} m): there is "
                         "no terrain to show there")
    return lines
