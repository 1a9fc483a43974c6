"""CLI options into study-config sections: one validation for both.

A command does not check its numbers itself: it names, for each option, the config
key it fills (``--resolution`` -> ``sensors.camera.resolution_px``), and the section's
pydantic model (:mod:`landsight.studies.config.study`) validates the values with the ranges
the models below define. An error comes back as one line naming the *option*
(:class:`landsight.core.errors.InputError`), never the config key the user did not type.
The models are then built from the section by :mod:`landsight.studies.config.build`, as the
study pipeline does.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Mapping
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from landsight.core.errors import InputError
from landsight.scenes.terrain import Terrain
from landsight.studies.cli.fields import (  # noqa: F401  (the commands import them here)
    add_config_flag,
    add_config_option,
)
from landsight.studies.config.study import TerrainConfig
from landsight.studies.config.validation import validation_message

Section = TypeVar("Section", bound=BaseModel)

_INTEGER = re.compile(r"[+-]?\d+")


def option_value(text: Any, option: str) -> Any:
    """A CLI string as the scalar it spells: int, then float, else the string itself.

    Non-strings (flags, lists, dicts) pass through. NaN and infinities are refused here,
    naming ``option``, because no option of this CLI takes them.
    """
    if not isinstance(text, str):
        return text
    s = text.strip()
    if _INTEGER.fullmatch(s):
        return int(s, 10)
    try:
        value = float(s)
    except ValueError:
        return text
    if not math.isfinite(value):
        raise InputError(option, f"must be a finite number, got {text!r}")
    return value


def fill(section: type[Section], values: Mapping[str, tuple[str, Any]]) -> Section:
    """Validate one config section from CLI options.

    Parameters
    ----------
    section : pydantic model class
        The study-config section (e.g. :class:`landsight.studies.config.study.CameraConfig`).
    values : mapping
        ``config key -> (option name, raw value)``; a raw value of None leaves the key
        at the section's default.

    Raises
    ------
    InputError
        Naming the option (or, for a check across options, the first option involved).
    """
    options = {key: option for key, (option, _) in values.items()}
    data = {key: option_value(raw, options[key]) for key, (_, raw) in values.items()
            if raw is not None}
    try:
        return section.model_validate(data)
    except ValidationError as exc:
        raise _as_option_error(exc, options, section) from None


def _as_option_error(exc: ValidationError, options: Mapping[str, str],
                     section: type[BaseModel]) -> InputError:
    err = exc.errors()[0]
    cause = (err.get("ctx") or {}).get("error")
    key = str(err["loc"][0]) if err["loc"] else ""
    if isinstance(cause, InputError):  # a model's own check, naming its field
        key = cause.field.split(".")[-1] if cause.field.split(".")[-1] in options else key
        message = cause.message
    else:
        message = validation_message(err, section)
    option = options.get(key) or next(iter(options.values()), section.__name__)
    return InputError(option, message)


#: The sub-DEM detail keys of the ``terrain`` section and the options that fill them
#: (:func:`landsight.studies.cli.options.add_detail_options`).
DETAIL_OPTIONS = {"rock_abundance": "--rock-abundance",
                  "crater_density_per_km2": "--crater-density",
                  "detail_cell_size_m": "--detail-cell-size"}


def terrain_section(args: argparse.Namespace, bytes_per_cell: float, what: str,
                    default_kind: str | None = "default",
                    seed: Any = None, windowed: bool = False,
                    seed_option: str = "--seed") -> TerrainConfig:
    """The ``terrain`` section of the options of :func:`~landsight.studies.cli.options.
    add_terrain_options`; the memory the command needs for a procedural terrain or a DEM
    (``bytes_per_cell`` per cell, ``what`` names it) is checked here too.

    ``default_kind`` None: one of ``--terrain`` and ``--dem`` is required. ``seed``:
    the terrain seed's raw value (default ``--seed``), ``seed_option`` the option that gave
    it (named in its errors). ``windowed``: the command reads a
    large DEM by window (``--dem-read``, :mod:`landsight.scenes.dem_window`), so only a
    window and a skirt are counted for it.
    """
    from landsight.studies.cli.options import require_memory

    if args.terrain is not None and args.dem is not None:
        raise InputError("--terrain", "give either --terrain or --dem, not both")
    if default_kind is None and args.terrain is None and args.dem is None:
        raise InputError("--dem", "give exactly one of --dem PATH or --terrain KIND")
    cfg = fill(TerrainConfig, {
        "kind": ("--terrain", args.terrain), "dem": ("--dem", args.dem),
        "size_cells": ("--terrain-size", args.terrain_size),
        "cell_size_m": ("--terrain-cell-size", args.terrain_cell_size),
        "seed": (seed_option, args.seed if seed is None else seed),
        **{key: (option, getattr(args, option[2:].replace("-", "_"), None))
           for key, option in DETAIL_OPTIONS.items()},
        **({"dem_read": ("--dem-read", getattr(args, "dem_read", None))} if windowed else {})})
    if cfg.dem is not None:
        _check_dem_memory(cfg, bytes_per_cell, what, windowed)
    if cfg.dem is None:
        n = cfg.size_cells
        require_memory("--terrain-size", bytes_per_cell * n * n, f"{what} of a {n} x {n} "
                                                                 "terrain")
    return cfg


def _check_dem_memory(cfg: TerrainConfig, bytes_per_cell: float, what: str,
                      windowed: bool) -> None:
    """Refuse up front a DEM whose read would not fit in memory (its header says its size;
    a file that cannot be read is left to the loader, which says why)."""
    from landsight.scenes import dem_window as dw
    from landsight.scenes.dem import dem_info
    from landsight.studies.cli.options import require_memory

    try:
        info = dem_info(cfg.dem)
    except InputError:
        return
    whole = cfg.dem_read == "whole" or (cfg.dem_read == "auto"
                                        and info.cells <= dw.WHOLE_DEM_MAX_CELLS)
    if whole or not windowed:
        rows, cols = info.grid.shape
        require_memory("--dem", bytes_per_cell * info.cells,
                       f"{what} of the whole {rows} x {cols} DEM")
    else:
        require_memory("--dem", bytes_per_cell * (dw.WINDOW_MAX_CELLS + dw.SKIRT_MAX_SIDE ** 2),
                       f"{what} of a window of the DEM and its skirt")


def load_terrain(cfg: TerrainConfig, window=None) -> Terrain:
    """The terrain of a ``terrain`` section (only ``window`` of a large DEM where given,
    :func:`landsight.studies.config.build.terrain`); errors name the option."""
    from landsight.studies.config import build

    try:
        return build.terrain(cfg, window=window)
    except InputError as exc:  # name the option, not the loader's argument
        option = {"size_cells": "--terrain-size", "cell_size_m": "--terrain-cell-size",
                  "seed": "--seed", **{f"terrain.{k}": o for k, o in DETAIL_OPTIONS.items()}
                  }.get(exc.field, "--dem" if cfg.dem else exc.field)
        raise InputError(option, exc.message) from None


def lander_section(args):
    """The study's ``lander`` section of the lander options, checked as a
    :class:`landsight.hazard.lander.LanderSpec` (its checks are the LanderSpec's own)."""
    from landsight.studies.config.study import LanderConfig

    values = {
        "preset": ("--lander", args.lander),
        "footprint_m": ("--plate-diameter", args.plate_diameter),
        "pad_count": ("--pads", args.pads),
        "pad_diameter_m": ("--pad-diameter", args.pad_diameter),
        "obstacle_limit_m": ("--clearance", args.clearance),
        "slope_limit_deg": ("--tilt-limit", args.tilt_limit),
        "yaw_samples": ("--yaws", getattr(args, "yaws", None)),
        "yaw_deg": ("--yaw", getattr(args, "yaw", None)),
    }
    try:
        section = fill(LanderConfig, values)
        section.spec()
        return section
    except InputError as exc:
        # a value of the --lander file (not an option given here) is the file's error:
        # say so, naming its key, rather than an option the user never typed
        key = next((k for k, (option, raw) in values.items()
                    if option == exc.field and raw is None and k != "preset"), None)
        if key is None or args.lander is None:
            raise
        raise InputError("--lander", f"{args.lander}: {key} {exc.message}") from None


def lander_from_args(args):
    """The :class:`landsight.hazard.lander.LanderSpec` the lander options describe
    (:func:`lander_section`)."""
    return lander_section(args).spec()


def threads_option(args) -> int | None:
    """``--threads`` (before or after the command) as validated by its model, or None."""
    from landsight.studies.config.options import ThreadsOptions

    return fill(ThreadsOptions, {"threads": ("--threads", getattr(args, "threads", None))}
                ).threads
