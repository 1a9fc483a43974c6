"""The terrain a command's sensor sees: whole, or the window of a large DEM and its skirt.

Issue 17, point 5, for ``render`` and ``scan`` (:mod:`landsight.scenes.dem_window`): a DEM
of more than 4096^2 posts (or any with ``--dem-read window``) is read as the window
around the sensor's ground footprint plus a margin, with the whole DEM at low resolution
as a skirt around it for the far field. Positions and altitudes are measured from the
whole DEM (its centre, its median elevation) either way. Where a view runs past the DEM
itself there is nothing to show, and :func:`crop_warnings` says how much of its
footprint falls off (a stated crop).
"""

from __future__ import annotations

from collections.abc import Callable

from landsight.core.errors import InputError
from landsight.scenes.dem_window import (
    TerrainSite,
    View,
    large_dem,
    off_terrain_fraction,
    terrain_site,
)
from landsight.scenes.terrain import Terrain
from landsight.studies.cli.sections import load_terrain
from landsight.studies.config import TerrainConfig

#: A view with more than this share of its footprint off the terrain gets a warning.
CROP_WARNING_FRACTION = 0.01


def terrain_for_views(cfg: TerrainConfig, views_at: Callable[[TerrainSite], list[View]],
                      margin_m: float = 0.0, field: str = "--altitude"
                      ) -> tuple[Terrain, Terrain | None, list[View], TerrainSite]:
    """Read what the views see.

    Parameters
    ----------
    cfg : TerrainConfig
        The command's ``terrain`` section.
    views_at : callable
        The sensors' views, given the :class:`~landsight.scenes.dem_window.TerrainSite`
        (the whole terrain's centre and median elevation) they are placed on.
    margin_m : float
        Metres more around the footprints (e.g. a lander's footprint).
    field : str
        The option an error about footprints that miss the DEM names.

    Returns
    -------
    terrain, skirt, views, site
        The terrain read (whole, or the window), the skirt for the scene (None unless
        windowed), the views, and the site they were placed on.
    """
    big = None
    if cfg.dem is not None:
        try:
            big = large_dem(cfg.dem, read=cfg.dem_read)
        except InputError as exc:
            raise InputError("--dem" if exc.field == "band" else exc.field.replace(
                "terrain.dem_read", "--dem-read"), exc.message) from None
    if big is None:
        terrain = load_terrain(cfg)
        site = terrain_site(terrain)
        return terrain, None, views_at(site), site
    views = views_at(big.site)
    window = big.window(views, margin_m=margin_m, field=field)
    return load_terrain(cfg, window=window), window.skirt, views, big.site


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


def camera_terrain(req, pose_at: Callable[[TerrainSite], object], margin_m: float = 0.0
                   ) -> tuple[Terrain, Terrain | None, object]:
    """``landsight render``'s terrain, skirt and camera pose (:func:`terrain_for_views`
    with the camera of ``req``, a :class:`landsight.studies.cli.render.SceneRequest`, at
    ``pose_at(site)``); a footprint that runs off the DEM is said on stderr (a stated
    crop), the window read with ``-v``."""
    import math

    from landsight.studies.cli.logs import get_logger

    log = get_logger(__name__)
    cam = req.camera
    fov_y = math.degrees(2 * math.atan(cam.tan_half_fov_x * cam.height_px / cam.width_px))
    terrain, skirt, views, site = terrain_for_views(
        req.terrain, lambda s: [View(pose_at(s), cam.fov_x_deg, fov_y, "camera")],
        margin_m=margin_m)
    if skirt is not None:
        w = terrain.metadata["window"]
        log.info("DEM window of %d x %d posts at 1/%d resolution, skirt of %d x %d cells "
                 "of %g m", w["rows"], w["cols"], w["decimation"], skirt.grid.rows,
                 skirt.grid.cols, skirt.grid.cell_size_m)
    for line in crop_warnings(views, site):
        log.warning("%s", line)
    return terrain, skirt, views[0].pose
