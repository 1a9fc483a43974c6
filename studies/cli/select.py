"""``landsight select``: choose a landing site on a hazard or fused map.

Reads a ``hazard.exr`` (a T-hazard map written by
:func:`landsight.studies.products.mapfiles.write_hazard_map`, value channel ``T``; certainty is
then 1
wherever the map is known) or a ``fused.exr`` (channels ``H``, ``B``, ``unknown``,
:func:`landsight.studies.products.mapfiles.write_fused_map`) and applies
:func:`landsight.fusion.site.select_site` (footprint-aware, the default) or, with ``--paper``,
the paper's cell rule :func:`landsight.fusion.site.select_site_paper`. A site is a
landable cell (the map's ``landable`` channel: its landing decision,
:mod:`landsight.hazard.landing`) within the certainty and divert limits.

The last line of stdout is one JSON object: the site with at least ``x_m``, ``y_m``
(metres, in the map's georeferenced frame), ``hazard``, ``certainty``, ``divert_m``,
``hazard_class``, ``landable`` and ``meets_threshold``, plus the alternatives. When no
site qualifies, the best reachable one is reported with
``meets_threshold: false`` and the reason in ``shortfall`` (the paper's rule always
lands somewhere); with ``--strict`` the line is ``{"reason": <reason>, "message":
<explanation>, ...}`` and the exit code is 1. Bad input exits with code 2.
"""

from __future__ import annotations

import argparse

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.lander import LanderSpec
from landsight.studies.cli.output import result, say
from landsight.studies.cli.renamed import add_removed_option
from landsight.studies.cli.sections import add_config_flag, add_config_option, fill
from landsight.studies.config.options import SelectOptions
from landsight.studies.config.study import LanderConfig, SiteConfig
from landsight.studies.config.validation import allowed_interval

#: Where a target may lie: on the body's map (the study's [site] range).
_WHERE = allowed_interval(SiteConfig, ['target_x_m'])

#: Footprint diameter without ``--plate-diameter`` or ``--lander``, metres: the default
#: lander's plate (a study's ``lander`` section without a preset).
DEFAULT_FOOTPRINT_M = LanderSpec.__dataclass_fields__["footprint_m"].default


def register(subparsers) -> None:
    p = subparsers.add_parser("select", help="choose a landing site on a hazard/fused map",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--hazard", required=True, metavar="FILE",
                   help="hazard.exr (channel T) or fused.exr (channels H, B)")
    for axis, where in (("x", "east"), ("y", "north")):
        add_config_option(p, f"--target-{axis}", SiteConfig, f"target_{axis}_m",
                          f"target {axis} ({where}), metres in the map's frame, within the "
                          "map's diagonal of it", "M", default="default: the map's centre")
    p.add_argument("--lander", default=None, metavar="PRESET|TOML",
                   help="lander preset or TOML file: its plate diameter is the footprint")
    add_config_option(p, "--plate-diameter", SelectOptions, "plate_diameter_m",
                      "lander footprint (base plate) diameter, metres, how far apart the "
                      "alternatives are (0: they may touch)", "M",
                      f"default: the --lander's plate, else {DEFAULT_FOOTPRINT_M:g}",
                      dest="plate_diameter")
    for old in ("--footprint", "--lander-footprint"):
        add_removed_option(p, old, "--plate-diameter")
    add_config_option(p, "--min-certainty", SiteConfig, "min_certainty",
                      "smallest certainty at the site", "B")
    add_config_option(p, "--max-divert", SiteConfig, "max_divert_m",
                      "largest distance from the target, metres", "M", "default: none")
    from_map = "default: the map's calibrated landing decision, recorded in its header"
    add_config_option(p, "--safe-threshold", SelectOptions, "safe_threshold",
                      "smallest hazard of a landable cell", "H", from_map)
    add_config_option(p, "--margin", SelectOptions, "margin_m", "landable only where every "
                      "cell within this distance is, metres", "M", from_map)
    add_config_option(p, "--certainty-step", SelectOptions, "certainty_step",
                      "certainty level width of the ranking", "DB")
    add_config_option(p, "--alternatives", SelectOptions, "alternatives",
                      "number of next best sites to report", "N")
    p.add_argument("--allow-far-target", action="store_true",
                   help="accept a target farther from the map than the map's diagonal (still "
                        f"on the body's map, {_WHERE})")
    add_config_flag(p, "--strict", SiteConfig, "strict",
                    "exit 1 when no site meets the thresholds, instead of reporting the "
                    "best reachable one with meets_threshold false")
    p.add_argument("--paper", action="store_true",
                   help="the paper's rule: one cell, no thresholds (ignores the options above "
                        "except the target)")
    p.set_defaults(func=run)


def load_map(path: str):
    """``(HazardMap, certainty or None)`` from a fused.exr or a hazard.exr."""
    from landsight.core.exr import read_exr
    from landsight.studies.products.mapfiles import read_fused_map, read_hazard_map

    channels, meta = read_exr(path)
    if "grid" not in meta:
        raise InputError("--hazard", f"{path} has no landsight grid (not a hazard map)")
    if {"H", "B"} <= set(channels):
        fm = read_fused_map(path)
        return fm.hazard, fm.certainty
    if meta.get("sensor") == "fused" or "H" in channels:
        # a fused map that lost a channel must not pass for another map: name the missing one
        missing = " and ".join(c for c in ("H", "B") if c not in channels)
        what = {"H": "its hazard channel H", "B": "its certainty channel B",
                "H and B": "its hazard and certainty channels H and B"}[missing]
        raise InputError("--hazard", f"{path} is a fused map without {what} (channels: "
                                     f"{', '.join(sorted(channels))})")
    return read_hazard_map(path), None


def run(args) -> int:
    from landsight.fusion.site import NoSiteError, select_site, select_site_paper

    # the options a study's [site] section also has are checked by it
    site = fill(SiteConfig, {"target_x_m": ("--target-x", args.target_x),
                             "target_y_m": ("--target-y", args.target_y),
                             "min_certainty": ("--min-certainty", args.min_certainty),
                             "max_divert_m": ("--max-divert", args.max_divert),
                             "strict": ("--strict", bool(args.strict))})
    tx, ty, min_b, divert = site.target_x_m, site.target_y_m, site.min_certainty, site.max_divert_m
    opts = fill(SelectOptions, {"plate_diameter_m": ("--plate-diameter", args.plate_diameter),
                                "safe_threshold": ("--safe-threshold", args.safe_threshold),
                                "margin_m": ("--margin", args.margin),
                                "certainty_step": ("--certainty-step", args.certainty_step),
                                "alternatives": ("--alternatives", args.alternatives)})
    thr, margin, step, n_alt = (opts.safe_threshold, opts.margin_m, opts.certainty_step,
                                opts.alternatives)
    if opts.plate_diameter_m is not None:
        footprint = opts.plate_diameter_m
    elif args.lander is not None:
        footprint = fill(LanderConfig, {"preset": ("--lander", args.lander)}).spec().footprint_m
    else:
        footprint = DEFAULT_FOOTPRINT_M
    hazard, certainty = load_map(args.hazard)
    landable = None
    if thr is not None or margin is not None:
        import dataclasses

        from landsight.hazard.landing import map_decision

        decision = map_decision(hazard.metadata)
        changed = {"landing_threshold": thr, "margin_m": margin}
        decision = dataclasses.replace(
            decision, **{k: v for k, v in changed.items() if v is not None},
            source=" and ".join(o for o, v in (("--safe-threshold", thr), ("--margin", margin))
                                if v is not None) + f" over {decision.source}")
        cell = hazard.grid.cell_size_m
        landable = decision.landable(hazard.value, hazard.unknown, cell,
                                     certainty if certainty is not None
                                     else hazard.known.astype(np.float32))
    cx, cy = hazard.grid.center_m
    tx = cx if args.target_x is None else tx
    ty = cy if args.target_y is None else ty
    x0, y0, x1, y1 = hazard.grid.bounds
    diagonal = float(np.hypot(x1 - x0, y1 - y0))
    if footprint > diagonal:
        raise InputError("--plate-diameter", f"{footprint:g} m is larger than the whole map "
                                             f"(its diagonal is {diagonal:.4g} m): no "
                                             "footprint fits")
    if not args.allow_far_target:  # the rule a study's [site] target follows too
        from landsight.fusion.site import check_target_near

        check_target_near("--target-x" if args.target_x is not None else "--target-y", tx, ty,
                          hazard.grid.bounds, "; --allow-far-target accepts it")
    try:
        if args.paper:
            site = select_site_paper(hazard, certainty, tx, ty, n_alternatives=int(n_alt))
        else:
            site = select_site(hazard, certainty, tx, ty, landable=landable,
                               footprint_m=footprint, min_certainty=min_b, max_divert_m=divert,
                               certainty_step=step, n_alternatives=int(n_alt),
                               strict=bool(args.strict))
    except NoSiteError as exc:
        say(args, f"no landing site: {exc.message}")
        result(args, exc.to_dict())
        return 1
    if not site.meets_threshold:
        say(args, f"no site meets the thresholds ({site.shortfall}); best reachable:")
    say(args, f"site ({site.x_m:.2f}, {site.y_m:.2f}) m: H {site.hazard:.1f} "
              f"({site.hazard_class}, {'landable' if site.landable else 'not landable'}), "
              f"B {site.certainty:.3f}, divert {site.divert_m:.2f} m")
    result(args, site.to_dict())
    return 0
