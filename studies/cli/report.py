"""``landsight report DIR``: figures and one self-contained HTML page of a finished study."""

from __future__ import annotations

import argparse

from landsight.studies.cli.sections import add_config_option
from landsight.studies.config.options import ReportOptions


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="write DIR/report.html (figures + CSVs) for a study folder",
                       description="Read a study output folder (landsight run --out DIR) and "
                                   "write DIR/report/*.png, *.csv and one self-contained "
                                   "DIR/report.html. Prints the path of report.html last.")
    p.add_argument("dir", metavar="DIR", help="study output folder")
    add_config_option(p, "--max-panels", ReportOptions, "max_panels",
                      "most samples drawn as map panels", "N")
    p.add_argument("--no-3d", action="store_true", help="skip the pyvista 3-D view")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from landsight.studies.cli.sections import fill
    from landsight.studies.config.options import ReportOptions
    from landsight.studies.report.page import build_report

    # before any figure
    panels = fill(ReportOptions, {"max_panels": ("--max-panels", args.max_panels)}).max_panels
    from landsight.studies.cli.output import result, say

    path = build_report(args.dir, max_panels=panels, view3d=not args.no_3d)
    say(args, str(path.resolve()))
    result(args, {"report": str(path.resolve())}, always=False)
    return 0
