"""``landsight calibrate``: fit the Table I set shapes against the lander-contact truth.

Runs :mod:`landsight.studies.calibrate`: scans the calibration suite of procedural terrains, fits
the lidar/radar set breakpoints (precision of the landable calls first, then recall),
validates the result and the paper-reading sets on the held-out suite through the real
engine, and writes the rule base to ``--out`` with the method, the suites, the
objective and the held-out scores in its header. The shipped
``hazard/rules/table1.toml`` is this command's output::

    landsight calibrate --out hazard/rules/table1.toml \\
        --held-out-dem path/to/mars_gale_1m/dem.tif

(the Gale DEM of the real-data collection, see docs/data.md).

``--rules camera`` fits the camera's eq. 1 sets the same way on rendered frames
(:mod:`landsight.studies.calibrate_camera`; the shipped ``hazard/rules/camera.toml``)::

    landsight calibrate --rules camera --out hazard/rules/camera.toml

The default lander is the shipped one (``LanderSpec()``); ``--lander PRESET`` and the
other lander options calibrate for another vehicle (the sets are in units of its limits,
so they are written for any lander; the fit is for the one given). The same command
writes the same file. A table of the held-out targets, calibrated
beside ``table1-paper``, goes to stdout; its last line is one JSON summary. About two
minutes on 2 cores (``--quick``: a small trial suite, seconds).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from landsight.core.atomic import atomic_write_bytes
from landsight.core.errors import InputError
from landsight.studies.cli.options import add_lander_options
from landsight.studies.cli.sections import lander_from_args


def register(subparsers) -> None:
    p = subparsers.add_parser("calibrate", help="fit the Table I rule sets against the "
                                                "lander-contact truth",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rules", default="table1", choices=("table1", "camera"),
                   help="which rule base: Table I of the lidar and radar (default) or the "
                        "camera's eq. 1 sets")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="rule-base TOML to write (e.g. hazard/rules/table1.toml)")
    p.add_argument("--held-out-dem", action="append", default=[], metavar="PATH",
                   help="a real DEM for the held-out suite (repeatable)")
    p.add_argument("--quick", action="store_true",
                   help="a small trial suite (seconds; marked as such in the file)")
    add_lander_options(p, headings=False)  # the lander the truth is computed for
    p.set_defaults(func=run)


def run(args) -> int:
    from landsight.studies.calibrate import comparison_lines, targets_met

    lander = lander_from_args(args)
    out = Path(args.out)
    if out.suffix != ".toml":
        raise InputError("--out", f"must be a .toml file, got {out}")
    if out.exists() and not out.is_file():
        raise InputError("--out", f"'{out}' exists and is not a file")
    if not out.parent.is_dir():
        raise InputError("--out", f"folder '{out.parent}' does not exist")
    for d in args.held_out_dem:
        if not Path(d).is_file():
            raise InputError("--held-out-dem", f"{d} does not exist")
    if args.rules == "camera":
        return _camera(args, out, lander)
    from landsight.studies.calibrate import run_calibration

    text, f, v_cal, v_paper, held = run_calibration(args.held_out_dem, quick=args.quick,
                                                    lander=lander, progress=True)
    atomic_write_bytes(out, text.encode())
    print("\n".join(comparison_lines(v_cal, v_paper)))
    met = targets_met(v_cal)
    print(f"landsight calibrate: slope u={f.u_slope:g} v={f.v_slope:g}, roughness "
          f"u={f.u_rough:g} v={f.v_rough:g} -> {out}")
    print(json.dumps({"out": str(out), "params": list(f.params),
                      "precision_floor": f.precision_floor,
                      "held_out": v_cal.summary(), "paper": v_paper.summary(),
                      "targets": met}))
    return 0


def _camera(args, out: Path, lander) -> int:
    from landsight.studies.calibrate_camera import run_camera_calibration

    if args.held_out_dem:
        raise InputError("--held-out-dem", "the camera calibration renders procedural "
                                           "terrain only (no DEM albedo to light)")
    text, f, v_cal, v_paper = run_camera_calibration(lander=lander, progress=True,
                                                     quick=args.quick)
    atomic_write_bytes(out, text.encode())
    print(f"{'held-out kind':<12} {'precision cal / paper':>24} {'recall cal / paper':>22}")
    for g in sorted(v_cal):
        a, b = v_cal[g], v_paper[g]
        print(f"{g:<12} {a.precision:>12.3f} / {b.precision:<9.3f} "
              f"{a.recall:>10.3f} / {b.recall:<9.3f}")
    print(f"landsight calibrate: camera p={f.p:g} d={f.d:g} -> {out}")
    print(json.dumps({"out": str(out), "params": [f.p, f.d],
                      "precision_floor": f.precision_floor,
                      "held_out": {k: [v.precision, v.recall] for k, v in sorted(v_cal.items())},
                      "paper": {k: [v.precision, v.recall] for k, v in sorted(v_paper.items())}}))
    return 0
