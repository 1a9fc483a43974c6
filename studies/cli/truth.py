"""``landsight truth``: the lander-contact ground truth of a DEM.

Every cell of the DEM is taken as the lander's centre (:mod:`landsight.hazard.contact`): the
footpads rest on the highest terrain under them, the lander tilts by the plane through
the pads that carry it, and the cell is unsafe where the tilt exceeds the tilt limit or
terrain under the base plate rises above the belly clearance, for every heading sampled
(or the one given with ``--yaw``). ``--model plane-fit`` gives the earlier plane-fit
truth instead (:mod:`landsight.hazard.truth`).

Output, in ``--out`` (created):

* ``truth.exr``: channels exactly ``safe`` (1 safe, 0 unsafe), ``tilt_deg``,
  ``protrusion_m`` and ``unknown`` (1 = UNKNOWN; the other channels are 0 there), the
  grid, the lander and the truth model in the header (``plane-fit``: ``slope_deg`` and
  ``obstacle_m`` instead of tilt and protrusion);
* ``truth.tif``: a byte GeoTIFF, 255 safe / 0 unsafe / nodata 127 for UNKNOWN
  (:func:`landsight.studies.products.mapfiles.write_truth_geotiff`), with the DEM's CRS and
  transform;
* ``truth.png``: a preview (white safe, black unsafe, dim red UNKNOWN).

The last line of stdout is one JSON summary with ``safe_fraction`` (of the known cells).
Every option is checked and the DEM read before anything is written: bad input is one
line on stderr naming the option, exit code 2, and ``--out`` is not created.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.studies.cli.options import (
    TRUTH_BYTES_PER_CELL,
    add_lander_options,
    add_terrain_options,
)
from landsight.studies.cli.output import result, say
from landsight.studies.cli.sections import (
    add_config_option,
    lander_from_args,
    load_terrain,
    terrain_section,
)
from landsight.studies.config.study import TerrainConfig


def register(subparsers) -> None:
    p = subparsers.add_parser("truth", help="lander-contact ground truth of a DEM "
                                            "(EXR, GeoTIFF, PNG)",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    src = p.add_argument_group("terrain (one of --dem, --terrain)")
    add_terrain_options(src, kind_default="no default: give --terrain or --dem")
    add_config_option(src, "--seed", TerrainConfig, "seed", "seed of the procedural "
                      "terrain, or of the rocks and craters added to a DEM", "N")
    add_lander_options(p)
    p.add_argument("--model", default="contact", choices=("contact", "plane-fit"),
                   help="truth model (default contact)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.set_defaults(func=run)


def _terrain(args):
    if args.dem is not None and Path(args.dem).is_dir():
        raise InputError("--dem", f"'{args.dem}' is a folder, not a DEM file")
    if args.dem is not None and not Path(args.dem).is_file():
        raise InputError("--dem", f"{args.dem} does not exist")
    return load_terrain(terrain_section(args, TRUTH_BYTES_PER_CELL, "the truth",
                                        default_kind=None))


def run(args) -> int:
    from landsight.core.exr import write_exr
    from landsight.hazard.truth import TRUTH_LAYERS, ground_truth
    from landsight.studies.products.mapfiles import write_hazard_png, write_truth_geotiff

    lander = lander_from_args(args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"'{out}' exists and is not a folder")
    terrain = _terrain(args)
    grid = terrain.grid
    t0 = time.perf_counter()
    try:
        truth = ground_truth(terrain, lander, model=args.model)
    except InputError as exc:
        if exc.field == "cell_size_m":
            raise InputError("--dem" if args.dem else "--terrain-cell-size", exc.message) from None
        raise
    seconds = time.perf_counter() - t0
    safe = truth.safe
    unknown = truth.unknown
    channels = {"safe": safe.astype(np.float32),
                **{k: truth.layers[k].astype(np.float32) for k in TRUTH_LAYERS[args.model]},
                "unknown": unknown.astype(np.float32)}
    header = {"grid": grid.to_dict(), "sensor": "truth", "truth_model": args.model,
              "lander": lander.to_dict(), "terrain": terrain.name,
              "yaws_deg": truth.binary.metadata.get("yaws_deg")}
    out.mkdir(parents=True, exist_ok=True)
    exr = out / "truth.exr"
    write_exr(exr, channels, header)
    tif = write_truth_geotiff(out / "truth.tif", safe, unknown, grid,
                              crs=terrain.metadata.get("crs_wkt") or None)
    png = write_hazard_png(out / "truth.png", truth.binary,
                           title="lander-contact truth (255 safe, 0 unsafe)")
    known = ~unknown
    n_known = int(known.sum())
    summary = {"exr": str(exr), "tif": str(tif), "png": str(png), "truth_model": args.model,
               "rows": grid.rows, "cols": grid.cols, "cell_size_m": grid.cell_size_m,
               "known_fraction": n_known / known.size,
               "safe_fraction": float(safe[known].mean()) if n_known else None,
               "lander": lander.to_dict(),
               "headings": len(truth.binary.metadata.get("yaws_deg") or [None]),
               "seconds": round(seconds, 3)}
    frac = "no known cell" if not n_known else f"{summary['safe_fraction']:.1%} of known cells"
    say(args, f"landsight truth: {grid.rows} x {grid.cols} cells of {grid.cell_size_m:g} m, "
              f"{lander.describe()}: safe {frac} -> {exr}")
    result(args, summary)
    return 0
