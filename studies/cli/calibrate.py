"""``landsight calibrate``: fit a rule base and its landing decision against the
lander-contact truth.

``--rules`` says which (in the order to run them, each using the files before it):

``table1`` (default)
    :mod:`landsight.studies.calibration.lidar`: scans the calibration suite of procedural terrains
    with the lidar, fits the Table I set breakpoints and the landing decision (precision
    of the landable calls first, then recall), validates them and the paper-reading sets
    on the held-out suite (other seeds, mixtures, every ``--held-out-dem`` at several
    post spacings) through the real engine; the shipped ``hazard/rules/table1.toml``::

        landsight calibrate --out hazard/rules/table1.toml \\
            --held-out-dem path/to/mars_gale_1m/dem.tif --held-out-dem ...

``radar``
    :mod:`landsight.studies.calibration.radar`, the slope-only sets and decision at the
    radar's cells from the same scans: ``hazard/rules/radar.toml``.
``camera``
    :mod:`landsight.studies.calibration.camera`, the eq. 1 sets and decision on rendered
    frames: ``hazard/rules/camera.toml``.
``fused``
    :mod:`landsight.studies.calibration.fused`, the fused map's decision per form of eq. 5
    on real study samples made with the files above: ``fusion/decisions/fused.toml``.

The DEMs are those of the real-data collection (docs/data.md). The default lander is the
shipped one (``LanderSpec()``); ``--lander PRESET`` and the other lander options
calibrate for another vehicle (``table1``, ``radar``, ``camera``). On one machine the same
command writes the same file. A table of the held-out scores per terrain and noise level
goes to stdout; its last line is one JSON summary. ``--quick``: a small trial suite,
marked as such in the file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from landsight.core.atomic import atomic_write_bytes
from landsight.core.errors import InputError
from landsight.studies.cli.options import add_lander_options
from landsight.studies.cli.output import result, say
from landsight.studies.cli.sections import lander_from_args

#: What ``--rules`` can fit.
RULES = ("table1", "radar", "camera", "fused")


def register(subparsers) -> None:
    p = subparsers.add_parser("calibrate", help="fit a rule base and its landing decision "
                                                "against the lander-contact truth",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rules", default="table1", choices=RULES,
                   help="what to fit: the lidar's Table I (default), the radar's slope "
                        "sets, the camera's eq. 1 sets, or the fused map's decision")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="TOML file to write (e.g. hazard/rules/table1.toml)")
    p.add_argument("--held-out-dem", action="append", default=[], metavar="PATH",
                   help="a real DEM for the held-out suite (repeatable)")
    p.add_argument("--quick", action="store_true",
                   help="a small trial suite (seconds; marked as such in the file)")
    add_lander_options(p, headings=False)  # the lander the truth is computed for
    p.set_defaults(func=run)


def _check_out(out: Path) -> None:
    """``--out`` is checked before any work (a minute of scans lost to a typo otherwise)."""
    import os

    if out.suffix != ".toml":
        raise InputError("--out", f"must be a .toml file, got {out}")
    if out.exists() and not out.is_file():
        raise InputError("--out", f"'{out}' exists and is not a file")
    if not out.parent.is_dir():
        raise InputError("--out", f"folder '{out.parent}' does not exist")
    if not os.access(out.parent, os.W_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise InputError("--out", f"'{out}' is not writable")
    # os.access trusts the permission bits (always writable to root); a file actually
    # made and removed in the folder also meets read-only mounts, /proc and the like
    import tempfile

    try:
        with tempfile.NamedTemporaryFile(dir=out.parent, prefix=f".{out.name}.",
                                         suffix=".probe"):
            pass
    except OSError as exc:
        raise InputError("--out", f"'{out}' is not writable: cannot create a file in "
                                  f"'{out.parent}' ({exc.strerror or exc})") from None


def run(args) -> int:
    lander = lander_from_args(args)
    out = Path(args.out)
    _check_out(out)
    for d in args.held_out_dem:
        if Path(d).is_dir():
            raise InputError("--held-out-dem", f"'{d}' is a folder, not a DEM file")
        if not Path(d).is_file():
            raise InputError("--held-out-dem", f"{d} does not exist")
    if args.rules == "camera":
        return _camera(args, out, lander)
    if args.rules == "fused":
        return _fused(args, out)
    from landsight.studies.calibration.lidar import calibrate_ground
    from landsight.studies.calibration.validate import comparison_lines, targets_met

    g = calibrate_ground(args.held_out_dem, quick=args.quick, lander=lander, progress=True)
    text, f, v_cal, v_paper = g.table1 if args.rules == "table1" else g.radar
    atomic_write_bytes(out, text.encode())
    say(args, "\n".join(comparison_lines(v_cal, v_paper)))
    params = list(f.params) if args.rules == "table1" else [f.u, f.v]
    say(args, f"landsight calibrate: {args.rules} sets {params}, landing threshold "
              f"{f.decision.landing_threshold:g}, margin {f.decision.margin_m:g} m -> {out}")
    result(args, {"out": str(out), "rules": args.rules, "params": params,
                  "decision": f.decision.to_dict(), "held_out": v_cal.summary(),
                  "paper": v_paper.summary(), "targets": targets_met(v_cal)})
    return 0


def _camera(args, out: Path, lander) -> int:
    from landsight.studies.calibration.camera import run_camera_calibration
    from landsight.studies.calibration.validate import group_targets

    if args.held_out_dem:
        raise InputError("--held-out-dem", "the camera calibration renders procedural "
                                           "terrain only (no DEM albedo to light)")
    text, f, v_cal, v_paper = run_camera_calibration(lander=lander, progress=True,
                                                     quick=args.quick)
    atomic_write_bytes(out, text.encode())
    say(args, f"{'held-out kind @ sun':<26} {'precision cal / paper':>22} "
              f"{'recall cal / paper':>20}  target")
    for g in sorted(v_cal):
        a, b = v_cal[g], v_paper[g]
        say(args, f"{g:<26} {a.precision:>10.3f} / {b.precision:<9.3f} "
                  f"{a.recall:>8.3f} / {b.recall:<9.3f}  {group_targets(a)[0]}")
    say(args, f"landsight calibrate: camera p={f.p:g} d={f.d:g}, landing threshold "
              f"{f.decision.landing_threshold:g} -> {out}")
    result(args, {"out": str(out), "rules": "camera", "params": [f.p, f.d],
                  "decision": f.decision.to_dict(),
                  "held_out": {k: v.summary() for k, v in sorted(v_cal.items())},
                  "paper": {k: v.summary() for k, v in sorted(v_paper.items())}})
    return 0


def _fused(args, out: Path) -> int:
    from landsight.studies.calibration.fused import run_fused_calibration
    from landsight.studies.calibration.validate import group_targets

    text, fits, vals = run_fused_calibration(args.held_out_dem, quick=args.quick,
                                             progress=False)
    atomic_write_bytes(out, text.encode())
    for form, f in fits.items():
        say(args, f"[{form}] landing threshold {f.decision.landing_threshold:g}, min "
                  f"certainty {f.decision.min_certainty:g}, margin {f.decision.margin_m:g} m; "
                  "calibration site trials per margin [chosen, truly landable]: "
                  + ", ".join(f"{m:g} m {list(v)}" for m, v in f.sites.items()))
        for g, s in sorted(vals[form].items()):
            status, txt = group_targets(s)
            say(args, f"  {g:<40} {txt}  {status}")
    say(args, f"landsight calibrate: fused -> {out}")
    result(args, {"out": str(out), "rules": "fused",
                  "decisions": {k: f.decision.to_dict() for k, f in fits.items()},
                  "held_out": {k: {g: s.summary() for g, s in sorted(v.items())}
                               for k, v in vals.items()}})
    return 0
