"""Checks of command-line option values, shared by the sub-commands.

Each returns the parsed value or raises :class:`landsight.core.errors.InputError` naming the
option and the allowed range (the CLI prints it as one line and exits with code 2).
"""

from __future__ import annotations

from landsight.renderers.backend import THREADS_RANGE  # noqa: F401  (the commands' help)

# the memory estimates are the study's own (one estimate for commands and studies)
from landsight.studies.config.sizes import (  # noqa: F401  (the commands import them from here)
    HAZARD_BYTES_PER_CELL,
    SCENE_BYTES_PER_CELL,
    TRUTH_BYTES_PER_CELL,
    require_memory,
)

#: Metavars of the options that take a number (or a number among other spellings: a
#: file, ``auto``, ``RxC``). Each such option states its range in its help as an interval
#: (``[0, 1]``, ``(0, 100]``); tests/hostile reads both to try absurd values on every one.
NUMERIC_METAVARS = frozenset({
    "M", "DEG", "N", "PX", "MRAD", "MRAD_S", "W_M2", "F", "CELLS", "K", "PER_KM2", "E",
    "E_S", "P", "HZ", "AU", "B", "H", "DB", "N|RxC", "A|PATH", "auto|SECONDS"})
#: Metavars of the options that take text (a file, a folder, a name); an option without
#: a metavar takes text or one of its choices.
TEXT_METAVARS = frozenset({
    "KIND", "PATH", "FILE", "DIR", "BODY", "PRESET|TOML", "smooth|faceted", "KEY=VALUE",
    "NAME=PATH", "VALUE", "KEY", "DEM"})


def add_terrain_options(group, seed_option: str = "--seed", old_cell_size: bool = True,
                        kind_default: str | None = None) -> None:
    """``--terrain``/``--dem`` and the procedural terrain's size, cell size (shared by
    ``render``, ``demo``, ``scan`` and ``truth``), with the study's ``terrain`` defaults.

    ``old_cell_size``: ``--cell-size``, the old spelling of ``--terrain-cell-size``, is
    refused naming it (``scan``'s old ``--cell-size`` was its map's cell).
    ``kind_default``: what ``--terrain`` says as its default, where the command has none
    of its own (``truth``: one of ``--terrain`` and ``--dem`` is required).
    """
    from landsight.scenes.procedural import TERRAIN_KINDS
    from landsight.studies.cli.fields import add_config_option
    from landsight.studies.cli.renamed import add_removed_option
    from landsight.studies.config.study import TerrainConfig

    add_config_option(group, "--terrain", TerrainConfig, "kind",
                      f"procedural terrain: {', '.join(TERRAIN_KINDS)}", "KIND",
                      default=kind_default)
    add_config_option(group, "--dem", TerrainConfig, "dem", "real DEM file (GeoTIFF, PDS3 "
                      "IMG, ISIS3 cube) instead of --terrain", "PATH")
    # the study's defaults (one terrain for commands and studies)
    add_config_option(group, "--terrain-size", TerrainConfig, "size_cells",
                      "procedural terrain cells per side", "CELLS")
    add_config_option(group, "--terrain-cell-size", TerrainConfig, "cell_size_m",
                      "procedural terrain cell size, metres", "M", dest="terrain_cell_size")
    if old_cell_size:
        add_removed_option(group, "--cell-size", "--terrain-cell-size")
    add_detail_options(group)
    if seed_option != "--seed":
        add_config_option(group, seed_option, TerrainConfig, "seed",
                          "seed of the procedural terrain", "N", default="default: --seed")


def add_dem_read_option(group) -> None:
    """``--dem-read auto|whole|window`` (``render``, ``scan``): the ``terrain.dem_read`` key
    (:mod:`landsight.scenes.dem_window`)."""
    from landsight.scenes.dem_window import DEM_READS
    from landsight.studies.cli.fields import add_config_option
    from landsight.studies.config.study import TerrainConfig

    add_config_option(group, "--dem-read", TerrainConfig, "dem_read",
                      "how the --dem is read: auto (whole up to 4096^2 posts, else the window "
                      "the sensor sees plus a low-resolution skirt of the rest), whole, or "
                      "window", choices=DEM_READS)


def add_detail_options(group) -> None:
    """Sub-DEM detail on any terrain (:mod:`landsight.scenes.detail`), drawn from the
    terrain's seed: the ``terrain.rock_abundance``, ``terrain.crater_density_per_km2`` and
    ``terrain.detail_cell_size_m`` keys."""
    from landsight.scenes.rocks import K_RANGE
    from landsight.studies.cli.fields import add_config_option
    from landsight.studies.config.study import TerrainConfig

    kinds_own = "default: the kind's own, none on a DEM"
    add_config_option(group, "--rock-abundance", TerrainConfig, "rock_abundance",
                      "Golombek-Rapp rock abundance k (area fraction covered by rocks), "
                      f"0 (none) or at least {K_RANGE[0]:g} (the fits' range): replaces a "
                      "procedural kind's rocks, adds rocks to a DEM", "K", default=kinds_own)
    add_config_option(group, "--crater-density", TerrainConfig, "crater_density_per_km2",
                      "craters of at least 2 m per km^2: replaces a procedural kind's "
                      "craters, adds craters to a DEM", "PER_KM2", default=kinds_own)
    add_config_option(group, "--detail-cell-size", TerrainConfig, "detail_cell_size_m",
                      "refine the --dem to this cell first (cubic spline), metres, a whole "
                      "divisor of the DEM's cell, e.g. 0.25 for 1 m posts", "M",
                      default="default: the DEM's cells")


def add_body_option(group) -> None:
    """``--body`` (``render``, ``demo``, ``scan``): the body the terrain lies on
    (:mod:`landsight.studies.config.body_defaults`; checked there, naming ``--body``)."""
    from landsight.scenes.body import BODY_NAMES, DEFAULT_BODY

    group.add_argument("--body", default=None, metavar="BODY",
                       help=f"body the terrain lies on: {', '.join(BODY_NAMES)} (default: "
                            f"from the DEM's CRS radius, else {DEFAULT_BODY}); sets the sun's "
                            "distance and irradiance and the default reflectance")



def add_lander_options(parser, headings: bool = True) -> None:
    """The lander options shared by ``truth``, ``hazard``, ``render`` and ``select``: the
    study's ``lander`` section, each option's range that of its field (the
    :class:`landsight.hazard.lander.LanderSpec`'s), its default the preset's, else the
    LanderSpec's."""
    from landsight.hazard.lander import LanderSpec, available_landers
    from landsight.studies.cli.fields import add_config_option
    from landsight.studies.cli.renamed import add_removed_option
    from landsight.studies.config.study import LanderConfig

    spec = LanderSpec()
    g = parser.add_argument_group("lander (a preset, then any value given here)")
    g.add_argument("--lander", default=None, metavar="PRESET|TOML",
                   help=f"lander preset ({', '.join(available_landers())}) or a lander TOML "
                        "file (default: a 4 m plate on 4 pads, 15 deg, 0.5 m)")
    own = lambda v, unit="": f"default: the preset's, else {v:g}{unit}"  # noqa: E731
    add_config_option(g, "--plate-diameter", LanderConfig, "footprint_m",
                      "base plate diameter, metres", "M", own(spec.footprint_m, " m"),
                      dest="plate_diameter")
    add_config_option(g, "--pads", LanderConfig, "pad_count",
                      "number of footpads, evenly spaced on the plate's rim", "N",
                      own(spec.pad_count))
    add_config_option(g, "--pad-diameter", LanderConfig, "pad_diameter_m",
                      "footpad diameter, metres, below the plate diameter", "M",
                      "default: the preset's, else 1/8 of the plate")
    add_config_option(g, "--clearance", LanderConfig, "obstacle_limit_m",
                      "belly clearance (largest obstacle), metres", "M",
                      own(spec.obstacle_limit_m, " m"), dest="clearance")
    add_config_option(g, "--tilt-limit", LanderConfig, "slope_limit_deg",
                      "tilt (slope) limit, degrees", "DEG", own(spec.slope_limit_deg, " deg"),
                      dest="tilt_limit")
    for old, new in (("--lander-footprint", "--plate-diameter"),
                     ("--obstacle-limit", "--clearance"), ("--slope-limit", "--tilt-limit")):
        add_removed_option(g, old, new)
    if headings:
        y = g.add_mutually_exclusive_group()
        add_config_option(y, "--yaws", LanderConfig, "yaw_samples",
                          "headings sampled when the lander's heading is unknown", "N",
                          "default: a pad moves at most half a cell between headings")
        add_config_option(y, "--yaw", LanderConfig, "yaw_deg",
                          "one known heading, degrees counter-clockwise from east", "DEG",
                          "default: unknown, every heading sampled")

