"""The study report: figures of a finished study and one self-contained HTML page.

``build_report(DIR)`` reads a study output folder (:mod:`landsight.studies.report.results`) and
writes

* ``DIR/report/<figure>.png`` and ``DIR/report/<figure>.csv`` (the numbers behind it),
* ``DIR/report.html``: one page, every figure embedded as a base64 ``data:`` URI, a
  table of the study parameters and provenance, a caption per figure
  (:mod:`landsight.studies.report.html`).

Which figures appear depends on the sweep (the swept keys of the records' overrides;
roles: :func:`landsight.studies.report.results.sweep_roles`). No figure pools over a swept
parameter silently: the ones not on its axes draw series or small multiples
(:mod:`landsight.studies.report.figures.facets`); only replicates and constants are pooled,
and every plotted rate has its 95 % interval and ``n``.

* error against ground truth per sensor and fused against each swept physical
  parameter, or per group as bars for a study without one, and shadow
  misclassification against sun elevation (:mod:`landsight.studies.report.figures.errors`);
* heat maps of a two-parameter sweep (:mod:`landsight.studies.report.figures.heatmaps`);
* for descents, the error against altitude during the descent and the trajectories of
  the selected site (:mod:`landsight.studies.report.figures.descent`);
* the paired difference of the sun-aware and paper certainty rules
  (:mod:`landsight.studies.report.figures.differences`), and a paired-comparison figure per
  swept paired key (suite, rules, site policy: one panel per endpoint, with the pairs,
  clusters and warnings of :mod:`landsight.studies.report.paired`;
  :mod:`landsight.studies.report.figures.paired`);
* the share of samples whose selected site is truly safe, per sensor suite (or group)
  and against each swept parameter, and a confusion matrix per sensor
  (:mod:`landsight.studies.report.figures.sites`);
* map panels of a few samples in the style of paper Figs. 3 and 11-13
  (:mod:`landsight.studies.report.figures.samples`);
* a 3-D view of the terrain coloured by the F-hazard with the chosen site
  (:mod:`landsight.studies.report.figures.terrain3d`; when it cannot render here, the page says
  why instead).

A descent sample's record holds its final step, so every figure but the two descent
figures scores the final step (the final site, for the site-safety figure).
"""

from __future__ import annotations

import os
from pathlib import Path

from landsight.core.errors import InputError
from landsight.studies.products.store import atomic_write_bytes, record_owned_files
from landsight.studies.report.figures.descent import figure_descent_errors, figure_descent_tracks
from landsight.studies.report.figures.differences import figure_rule_difference
from landsight.studies.report.figures.errors import (
    figure_error_bars,
    figure_error_curves,
    figure_shadow,
)
from landsight.studies.report.figures.heatmaps import figure_heatmaps
from landsight.studies.report.figures.item import FigureItem
from landsight.studies.report.figures.paired import figures_paired
from landsight.studies.report.figures.samples import choose_samples, figure_sample_panels
from landsight.studies.report.figures.sites import (
    figure_confusion,
    figure_site_safety,
    figure_site_safety_vs,
)
from landsight.studies.report.figures.terrain3d import figure_view3d
from landsight.studies.report.html import render_html
from landsight.studies.report.results import StudyResults, load_results, sweep_roles

REPORT_DIR = "report"
REPORT_FILE = "report.html"


def build_report(root: str | os.PathLike, max_panels: int = 3, view3d: bool = True
                 ) -> Path:
    """Write ``DIR/report/*.png|csv`` and ``DIR/report.html``; return the HTML path.

    Parameters
    ----------
    root : path-like
        A study output folder (``landsight run ... --out DIR``).
    max_panels : int
        Most samples shown as map panels, >= 0 (default 3).
    view3d : bool
        Draw the 3-D view (pyvista off-screen) of the first panel sample.

    Raises
    ------
    InputError
        ``DIR`` is missing, not a study folder, or has no finished sample.
    """
    if max_panels < 0:
        raise InputError("--max-panels", f"must be >= 0, got {max_panels}")
    res = load_results(root)
    out_dir = res.root / REPORT_DIR
    out_dir.mkdir(exist_ok=True)
    items = report_figures(res, out_dir, max_panels, view3d)
    # the report's own files, so that `run --replace` deletes these and nothing else
    record_owned_files(out_dir, [p.name for it in items for p in (it.png, it.csv)
                                 if p is not None and Path(p).parent == out_dir])
    page = render_html(res, items)
    return atomic_write_bytes(res.root / REPORT_FILE, page.encode("utf-8"))


def report_figures(res: StudyResults, out_dir: Path, max_panels: int = 3, view3d: bool = True
                   ) -> list[FigureItem]:
    """Draw every figure of the report of ``res`` into ``out_dir`` (PNG and CSV each), in
    page order; a figure that cannot be drawn is an item with a note saying why."""
    xs = sweep_roles(res.params).x
    figures: list[FigureItem] = [figure_error_curves(res, x, out_dir) for x in xs]
    for optional in (figure_heatmaps, figure_descent_errors, figure_descent_tracks,
                     figure_error_bars, figure_shadow, figure_rule_difference,
                     figure_site_safety):
        item = optional(res, out_dir)
        if item is not None:
            figures.append(item)
    figures += [figure_site_safety_vs(res, x, out_dir) for x in xs]
    figures += figures_paired(res, out_dir)  # the paired-comparison section
    item = figure_confusion(res, out_dir)
    if item is not None:
        figures.append(item)
    picks = choose_samples(res, max_panels)
    for i in picks:
        try:
            figures.append(figure_sample_panels(res, i, out_dir))
        except InputError as exc:  # one unreadable sample file must not sink the report
            sid = res.records[i]["sample_id"]
            figures.append(FigureItem(f"panels_{sid}", f"Maps of sample {sid}", "",
                                      note=f"the maps of {sid} could not be read: {exc}"))
    if view3d and picks:
        sid = res.records[picks[0]]["sample_id"]
        try:
            figures.append(figure_view3d(res, picks[0], out_dir))
        except Exception as exc:  # the 3-D view is optional: say why, never crash the report
            figures.append(FigureItem(f"view3d_{sid}", f"3-D view of {sid}", "",
                                      note=f"The 3-D view could not be drawn: "
                                           f"{type(exc).__name__}: {exc}"))
    return figures
