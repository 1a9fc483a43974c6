"""Series and small multiples: how a figure splits a study by its swept parameters.

A figure never pools over a swept parameter silently: every swept key that varies and
is not a replicate (:meth:`landsight.studies.report.results.SweepRoles.others`) either draws
its own series within an axes (at most :data:`MAX_SERIES` per axes) or splits the
figure into rows of small multiples, one row per combination of its values (facets).
Only replicates (seeds, ``replicate``, landing targets) and constants are pooled.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from landsight.studies.report.aggregate import order_of
from landsight.studies.report.results import StudyResults, group_label

#: Most series (lines, bar colours) drawn in one axes.
MAX_SERIES = 4
#: Most rows of small multiples drawn in one figure; its CSV holds every row.
MAX_FACET_ROWS = 6


@dataclass(frozen=True)
class Split:
    """A division of a study's records by the values of ``keys``.

    Parameters
    ----------
    keys : list of str
        Swept keys (empty: one part holding every record).
    ranks : ndarray (n_records,) of int
        Per record, the rank of its combination in ``combos``.
    combos : list of tuple
        The distinct combinations of values of ``keys``, ordered by their text.
    """

    keys: list[str]
    ranks: np.ndarray
    combos: list[tuple]

    def label(self, rank: int, empty: str = "") -> str:
        """The text of combination ``rank`` (``empty`` for a split by no key)."""
        return group_label(self.keys, self.combos[rank]) if self.keys else empty

    def __len__(self) -> int:
        return len(self.combos)


def split_by(res: StudyResults, keys: Sequence[str]) -> Split:
    """The records of ``res`` split by the values of ``keys``."""
    ranks, combos = order_of(res.group_keys(list(keys)))
    return Split(list(keys), np.asarray(ranks, dtype=np.int64), combos)


def series_and_facets(res: StudyResults, keys: Sequence[str], max_series: int = MAX_SERIES
                      ) -> tuple[list[str], list[str]]:
    """Split ``keys`` into those drawn as series and those drawn as facets.

    Keys become series in turn while the combinations of the series keys stay within
    ``max_series``; the rest become facets (rows of small multiples).
    """
    series, facets = [], []
    for k in keys:
        n = len(set(res.group_keys([*series, k])))
        (series if n <= max_series else facets).append(k)
    return series, facets


def row_titles(facets: Split) -> list[str] | None:
    """The titles of the rows drawn (None for a split by no key: a single row)."""
    if not facets.keys:
        return None
    return [facets.label(f) for f in range(min(len(facets), MAX_FACET_ROWS))]


def facet_note(facets: Split, what: str = "row") -> str:
    """A caption sentence naming the facets, and how many are drawn."""
    if not facets.keys:
        return ""
    shown = min(len(facets), MAX_FACET_ROWS)
    more = (f" ({shown} of {len(facets)} drawn; the CSV holds all)"
            if shown < len(facets) else "")
    return f" One {what} per {', '.join(facets.keys)}{more}."
