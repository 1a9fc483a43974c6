"""Checks of command-line option values, shared by the sub-commands.

Each returns the parsed value or raises :class:`landsight.core.errors.InputError` naming the
option and the allowed range (the CLI prints it as one line and exits with code 2).
"""

from __future__ import annotations

from landsight.core.errors import InputError


def add_terrain_options(group, default_size: int = 512, default_cell_m: float = 0.5,
                        seed_option: str = "--seed") -> None:
    """``--terrain``/``--dem`` and the procedural terrain's size, cell size (shared by
    ``render``, ``demo``, ``scan`` and ``truth``; ``--cell-size`` is the old spelling of
    ``--terrain-cell-size`` in ``render``)."""
    from landsight.scenes.procedural import SIZE_CELLS_RANGE, TERRAIN_KINDS

    group.add_argument("--terrain", default=None, metavar="KIND",
                       help=f"procedural terrain: {', '.join(TERRAIN_KINDS)}")
    group.add_argument("--dem", default=None, metavar="PATH",
                       help="real DEM file (GeoTIFF, PDS3 IMG, ISIS3 cube) instead of --terrain")
    group.add_argument("--terrain-size", default=str(default_size), metavar="CELLS",
                       help="procedural terrain cells per side, "
                            f"{SIZE_CELLS_RANGE.describe()} "
                            f"(default {default_size})")
    group.add_argument("--terrain-cell-size", default=str(default_cell_m), metavar="M",
                       dest="terrain_cell_size",
                       help=f"procedural terrain cell size, metres, (0, 100] "
                            f"(default {default_cell_m:g})")
    add_detail_options(group)
    if seed_option != "--seed":
        group.add_argument(seed_option, default=None, metavar="N",
                           help="seed of the procedural terrain, >= 0 (default: --seed)")


def add_dem_read_option(group) -> None:
    """``--dem-read auto|whole|window`` (``render``, ``scan``): the ``terrain.dem_read`` key
    (:mod:`landsight.scenes.dem_window`)."""
    from landsight.scenes.dem_window import DEM_READS

    group.add_argument("--dem-read", default=None, choices=DEM_READS,
                       help="how the --dem is read: auto (default: whole up to 4096^2 posts, "
                            "else the window the sensor sees plus a low-resolution skirt of "
                            "the rest), whole, or window")


def add_detail_options(group) -> None:
    """Sub-DEM detail on any terrain (:mod:`landsight.scenes.detail`), drawn from the
    terrain's seed: the ``terrain.rock_abundance``, ``terrain.crater_density_per_km2`` and
    ``terrain.detail_cell_size_m`` keys."""
    from landsight.scenes.detail import CRATER_DENSITY_RANGE, ROCK_ABUNDANCE_RANGE
    from landsight.scenes.rocks import K_RANGE

    group.add_argument("--rock-abundance", default=None, metavar="K",
                       help="Golombek-Rapp rock abundance k (area fraction covered by rocks), "
                            f"0 (none) or [{K_RANGE[0]:g}, {ROCK_ABUNDANCE_RANGE.high:g}]: "
                            "replaces a procedural kind's rocks, adds rocks to a DEM "
                            "(default: the kind's own, none on a DEM)")
    group.add_argument("--crater-density", default=None, metavar="PER_KM2",
                       help="craters of at least 2 m per km^2, "
                            f"{CRATER_DENSITY_RANGE.describe()}: replaces a procedural kind's "
                            "craters, adds craters to a DEM (default: the kind's own, none "
                            "on a DEM)")
    group.add_argument("--detail-cell-size", default=None, metavar="M",
                       help="refine the --dem to this cell first (cubic spline), metres, a "
                            "whole divisor of the DEM's cell, e.g. 0.25 for 1 m posts "
                            "(default: the DEM's cells)")


def add_body_option(group) -> None:
    """``--body`` (``render``, ``demo``, ``scan``): the body the terrain lies on
    (:mod:`landsight.studies.body_defaults`; checked there, naming ``--body``)."""
    from landsight.scenes.body import BODY_NAMES, DEFAULT_BODY

    group.add_argument("--body", default=None, metavar="BODY",
                       help=f"body the terrain lies on: {', '.join(BODY_NAMES)} (default: "
                            f"from the DEM's CRS radius, else {DEFAULT_BODY}); sets the sun's "
                            "distance and irradiance and the default reflectance")


def integer(value, option: str, low: int, high: int | None = None) -> int:
    """An integer option in ``[low, high]``."""
    allowed = f"[{low}, {high}]" if high is not None else f">= {low}"
    try:
        v = int(str(value), 10)
    except ValueError:
        raise InputError(option, f"must be an integer {allowed}, got {value!r}") from None
    if v < low or (high is not None and v > high):
        raise InputError(option, f"must be an integer {allowed}, got {value!r}")
    return v


def add_lander_options(parser, headings: bool = True) -> None:
    """The lander options shared by ``truth`` and ``hazard`` (see
    :mod:`landsight.hazard.lander`)."""
    from landsight.hazard.lander import available_landers

    g = parser.add_argument_group("lander (a preset, then any value given here)")
    g.add_argument("--lander", default=None, metavar="PRESET|TOML",
                   help=f"lander preset ({', '.join(available_landers())}) or a lander TOML "
                        "file (default: a 4 m plate on 4 pads, 15 deg, 0.5 m)")
    g.add_argument("--plate-diameter", "--lander-footprint", dest="plate_diameter",
                   default=None, metavar="M", help="base plate diameter, metres, > 0")
    g.add_argument("--pads", default=None, metavar="N",
                   help="number of footpads, [3, 12], evenly spaced on the plate's rim")
    g.add_argument("--pad-diameter", default=None, metavar="M",
                   help="footpad diameter, metres, in (0, plate diameter) (default: 1/8 of "
                        "the plate)")
    g.add_argument("--clearance", "--obstacle-limit", dest="clearance", default=None,
                   metavar="M", help="belly clearance (largest obstacle), metres, > 0")
    g.add_argument("--tilt-limit", "--slope-limit", dest="tilt_limit", default=None,
                   metavar="DEG", help="tilt (slope) limit, degrees in (0, 90)")
    if headings:
        y = g.add_mutually_exclusive_group()
        y.add_argument("--yaws", default=None, metavar="N",
                       help="headings sampled when the lander's heading is unknown, [1, 360] "
                            "(default: a pad moves at most half a cell between headings)")
        y.add_argument("--yaw", default=None, metavar="DEG",
                       help="one known heading, degrees counter-clockwise from east")


#: Bytes per terrain cell of a built scene (DEM, labels, mesh vertices and faces, BVH):
#: the measured 1024^2 scene's peak of about 0.5 GB, rounded up.
SCENE_BYTES_PER_CELL = 256
#: Bytes per cell of the lander-contact truth (surface, pad maxima, tilt, protrusion,
#: masks, the terrain itself).
TRUTH_BYTES_PER_CELL = 120
#: Bytes per DEM cell of ``landsight hazard`` (the DEM, plane-fit sums, slope, roughness,
#: T and the written channels): 2000^2 cells peaked at 0.45 GB here, rounded up.
HAZARD_BYTES_PER_CELL = 100


def require_memory(option: str, needed_bytes: float, what: str) -> None:
    """Refuse up front what would not fit in the memory available now, saying the
    estimate (instead of dying half-way with nothing written)."""
    import psutil

    available = psutil.virtual_memory().available
    if needed_bytes > 0.9 * available:
        raise InputError(option, f"{what} needs about {needed_bytes / 2**30:.3g} GiB, and "
                                 f"{available / 2**30:.3g} GiB of memory are available")
