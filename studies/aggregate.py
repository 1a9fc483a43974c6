"""Aggregation of a study's tidy result tables with :meth:`pandas.DataFrame.groupby`.

The report pools samples in three ways:

* :func:`pool`: rates pooled by cell counts (sum of errors / sum of cells, the errors of
  a sample being its rate times its cells, rounded), with the mean and the range of the
  per-sample values and the number of samples;
* :func:`mean_range`: the mean and range of values (e.g. descent steps at one altitude);
* :func:`add_wilson`: 95 % Wilson score intervals on pooled counts (successes of trials,
  :func:`landsight.studies.metrics.wilson_interval`).

:func:`order_of` ranks groups of swept values in the report's order (by their text),
the same in every figure and table. Aggregates keep their groups in the order of their
first row; :func:`ordered` sorts them in the order a figure shows.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from landsight.studies.metrics import wilson_interval


def order_of(keys: Sequence[tuple]) -> tuple[list[int], list[tuple]]:
    """Rank of each key tuple among the distinct ones sorted by their text.

    Parameters
    ----------
    keys : sequence of tuple
        One tuple of group values per item (e.g. per record).

    Returns
    -------
    ranks : list of int
        Per item, the position of its tuple in ``distinct``.
    distinct : list of tuple
        The distinct tuples, ``sorted(set(keys), key=str)``.
    """
    distinct = sorted(set(keys), key=str)
    pos = {k: r for r, k in enumerate(distinct)}
    return [pos[k] for k in keys], distinct


def _mean(values: pd.Series) -> float:
    # numpy's summation, so that a mean is the same number as np.mean of the values
    v = values.dropna().to_numpy(dtype=float)
    return float(np.mean(v)) if v.size else float("nan")


def _group(frame: pd.DataFrame, by: Sequence[str]):
    return frame.groupby(list(by), sort=False, dropna=False)


def pool(scores: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Per-sample scores pooled per group of ``by``.

    Parameters
    ----------
    scores : DataFrame
        One row per sample (and whatever else ``by`` tells apart) with ``value``, a rate
        or mean over cells, and ``count``, the number of those cells (e.g.
        :attr:`landsight.studies.results.StudyResults.scores`). A row is *scored* when
        its value is finite and its count > 0.
    by : sequence of str
        Columns to group on.

    Returns
    -------
    DataFrame
        One row per group, columns ``by`` and: ``n_samples`` (rows), ``n_scored``
        (scored rows), ``errors`` (sum over scored rows of ``round(value * count)``, the
        cells in error), ``cells`` (sum of ``count`` over scored rows), ``count_total``
        (sum of ``count`` over all rows), ``rate`` (``errors / cells``; NaN over no
        cell), ``mean``, ``sample_min`` and ``sample_max`` (of the scored values; NaN
        when none).
    """
    scored = np.isfinite(scores["value"]) & (scores["count"] > 0)
    work = scores.assign(_v=scores["value"].where(scored),
                         _errors=(scores["value"] * scores["count"]).round().where(scored, 0.0),
                         _cells=scores["count"].where(scored, 0))
    out = _group(work, by).agg(n_samples=("value", "size"), n_scored=("_v", "count"),
                               errors=("_errors", "sum"), cells=("_cells", "sum"),
                               count_total=("count", "sum"), mean=("_v", _mean),
                               sample_min=("_v", "min"), sample_max=("_v", "max"))
    out = out.reset_index()
    out["errors"] = out["errors"].astype(np.int64)
    out["rate"] = (out["errors"] / out["cells"]).where(out["cells"] > 0)
    return out


def mean_range(frame: pd.DataFrame, by: Sequence[str], value: str = "value") -> pd.DataFrame:
    """Mean, minimum and maximum of the finite ``value`` per group of ``by``.

    Returns
    -------
    DataFrame
        One row per group, columns ``by``, ``mean``, ``sample_min``, ``sample_max`` and
        ``n_samples`` (finite values).
    """
    work = frame.assign(_v=frame[value].where(np.isfinite(frame[value])))
    out = _group(work, by).agg(mean=("_v", _mean), sample_min=("_v", "min"),
                               sample_max=("_v", "max"), n_samples=("_v", "count"))
    return out.reset_index()


def add_wilson(frame: pd.DataFrame, successes: str, trials: str) -> pd.DataFrame:
    """``frame`` with ``wilson95_lo`` and ``wilson95_hi``: the 95 % Wilson score interval
    of ``successes`` out of ``trials`` per row (NaN where there is no trial)."""
    ci = np.array([wilson_interval(int(k), int(n))
                   for k, n in zip(frame[successes], frame[trials], strict=True)],
                  dtype=float).reshape(-1, 2)
    return frame.assign(wilson95_lo=ci[:, 0], wilson95_hi=ci[:, 1])


def ordered(frame: pd.DataFrame, orders: dict, descending: Sequence[str] = ()
            ) -> pd.DataFrame:
    """Rows of ``frame`` sorted by the columns of ``orders`` in turn (stable).

    Parameters
    ----------
    frame : DataFrame
        The rows.
    orders : dict of str to sequence or None
        Per column, the order of its values (rows with a value not listed are dropped),
        or None to sort by the values themselves.
    descending : sequence of str
        Numeric columns of ``orders`` (with None) sorted from the largest value down.
    """
    keep = np.ones(len(frame), bool)
    keys = {}
    for i, (col, seq) in enumerate(orders.items()):
        if seq is None:
            keys[f"_o{i}"] = -frame[col] if col in descending else frame[col]
        else:
            rank = frame[col].map({v: r for r, v in enumerate(seq)})
            keep &= rank.notna().to_numpy()
            keys[f"_o{i}"] = rank
    out = frame.assign(**keys)[keep].sort_values(list(keys), kind="stable")
    return out.drop(columns=list(keys)).reset_index(drop=True)
