"""Memory estimates of the products a command or a study sample builds, and the check
that refuses what would not fit, up front, saying the estimate.

The CLI (:mod:`landsight.studies.cli`) checks its options with them; a study checks
every sample's sizes with the same numbers when it loads
(:mod:`landsight.studies.config.checks`), so that neither dies half-way with nothing
written.
"""

from __future__ import annotations

from landsight.core.errors import InputError

#: Bytes per terrain cell of a built scene (DEM, labels, mesh vertices and faces, BVH):
#: the measured 1024^2 scene's peak of about 0.5 GB, rounded up.
SCENE_BYTES_PER_CELL = 256
#: Bytes per cell of the lander-contact truth (surface, pad maxima, tilt, protrusion,
#: masks, the terrain itself).
TRUTH_BYTES_PER_CELL = 120
#: Bytes per DEM cell of ``landsight hazard`` (the DEM, plane-fit sums, slope, roughness,
#: T and the written channels): 2000^2 cells peaked at 0.45 GB here, rounded up.
HAZARD_BYTES_PER_CELL = 100
#: Bytes per cell of an elevation map gridded from a scan (sums, counts, the map, its
#: masks and the written channels).
ELEVATION_MAP_BYTES_PER_CELL = 48


def elevation_map_bytes(side_m: float, cell_m: float) -> float:
    """An elevation map of ``side_m`` x ``side_m`` metres at ``cell_m`` metre cells."""
    return ELEVATION_MAP_BYTES_PER_CELL * (side_m / cell_m + 1) ** 2


def fused_grid_bytes(width_m: float, height_m: float, cell_m: float, n_sensors: int) -> float:
    """The common grid of ``n_sensors`` maps fused over ``width_m`` x ``height_m`` metres
    at ``cell_m`` metre cells (float64: the fused H, B, masks and each sensor's resampled
    hazard, certainty and unknown)."""
    return 8 * (4 + 3 * n_sensors) * (width_m / cell_m + 1) * (height_m / cell_m + 1)


def require_memory(option: str, needed_bytes: float, what: str) -> None:
    """Refuse up front what would not fit in the memory available now, saying the
    estimate (instead of dying half-way with nothing written).

    Parameters
    ----------
    option : str
        The option or study key named in the error.
    needed_bytes : float
        The estimate, bytes.
    what : str
        What needs it, for the message.
    """
    import psutil

    available = psutil.virtual_memory().available
    if needed_bytes > 0.9 * available:
        raise InputError(option, f"{what} needs about {needed_bytes / 2**30:.3g} GiB, and "
                                 f"{available / 2**30:.3g} GiB of memory are available")
