"""``landsight report DIR``: figures and one self-contained HTML page of a finished study."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="write DIR/report.html (figures + CSVs) for a study folder",
                       description="Read a study output folder (landsight run --out DIR) and "
                                   "write DIR/report/*.png, *.csv and one self-contained "
                                   "DIR/report.html. Prints the path of report.html last.")
    p.add_argument("dir", metavar="DIR", help="study output folder")
    p.add_argument("--max-panels", type=int, default=3,
                   help="most samples drawn as map panels (default 3)")
    p.add_argument("--no-3d", action="store_true", help="skip the pyvista 3-D view")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from landsight.studies.report import build_report

    path = build_report(args.dir, max_panels=args.max_panels, view3d=not args.no_3d)
    print(path.resolve())
    return 0
