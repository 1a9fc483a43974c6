"""One figure of the report as files: its PNG, the CSV of the numbers behind it, a caption."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from landsight.studies.products.store import atomic_write_bytes
from landsight.studies.report.figures.style import count_series, save_png


@dataclass(frozen=True)
class FigureItem:
    """One figure of the report (or the reason it could not be drawn).

    Parameters
    ----------
    key : str
        File stem under ``DIR/report/`` and HTML anchor.
    title, caption : str
        Shown on the page.
    png, csv : Path or None
        The written files; ``png`` is None when ``note`` says why there is no image.
    note : str
        Why the figure is missing (empty when it is there).
    series_per_axis : tuple of int
        Per axes of the figure, the series drawn in it
        (:func:`landsight.studies.report.figures.style.count_series`); empty without a figure.
    """

    key: str
    title: str
    caption: str
    png: Path | None = None
    csv: Path | None = None
    note: str = ""
    series_per_axis: tuple[int, ...] = ()

    @property
    def max_series(self) -> int:
        """The most series drawn in one axes (0 without a figure)."""
        return max(self.series_per_axis, default=0)


def write_csv(path: Path, table: pd.DataFrame | list[dict] | dict) -> Path:
    """Write a table (a frame, row dicts or a dict of columns) as CSV, atomically; the
    frame's object columns are written as the types their values share."""
    frame = table.infer_objects() if isinstance(table, pd.DataFrame) else pd.DataFrame(table)
    return atomic_write_bytes(path, frame.to_csv(index=False).encode())


def write_figure(fig: Figure, table: pd.DataFrame | list[dict], out_dir: Path, key: str,
                 title: str, caption: str) -> FigureItem:
    """Write ``fig`` as ``out_dir/key.png`` and ``table`` as ``out_dir/key.csv`` and return
    the figure's item, with the series it drew per axes; the figure is cleared afterwards
    (its memory freed)."""
    series = count_series(fig)
    try:
        png = save_png(fig, out_dir / f"{key}.png")
    finally:
        fig.clear()
    return FigureItem(key, title, caption, png, write_csv(out_dir / f"{key}.csv", table),
                      series_per_axis=series)
