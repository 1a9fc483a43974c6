"""Aggregation of a study's tidy result tables with :meth:`pandas.DataFrame.groupby`.

The report pools samples in three ways, each with a 95 % interval:

* :func:`pool`: per-sample rates of a map, their mean with a percentile bootstrap
  interval over the samples (:func:`landsight.studies.experiment.metrics.bootstrap_mean_interval`;
  with fewer than ten samples their range, and ``ci_kind`` says so),
  and the rate pooled by cell counts (sum of errors / sum of cells, the errors of a
  sample being its rate times its cells, rounded);
* :func:`mean_ci`: the mean of values with its bootstrap interval (e.g. descent steps
  at one altitude);
* :func:`add_wilson`: Wilson score intervals on counts (successes of trials,
  :func:`landsight.studies.experiment.metrics.wilson_interval`), for proportions such as the share
  of truly safe sites.

Every interval is in the columns ``ci_low`` and ``ci_high`` (:data:`CI_LEVEL`), with
``n``, the number it is over (samples for a bootstrap, trials for Wilson).

:func:`order_of` ranks groups of swept values in the report's order (by their text),
the same in every figure and table. Aggregates keep their groups in the order of their
first row; :func:`ordered` sorts them in the order a figure shows.
"""

from __future__ import annotations

from collections.abc import Sequence
from statistics import NormalDist

import numpy as np
import pandas as pd

from landsight.studies.experiment.metrics import (
    MIN_FOR_INTERVAL,
    bootstrap_mean_interval,
    interval_kind,
    wilson_interval,
)

#: Level of every interval of the report, and the bootstrap resamples.
CI_LEVEL = 0.95
N_RESAMPLES = 2000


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


def _with_bootstrap(out: pd.DataFrame, work: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """``out`` (one row per group of ``by``, in ``_group`` order) with ``ci_low`` and
    ``ci_high``: the bootstrap interval of the mean of ``work["_v"]`` per group."""
    groups = [g.to_numpy(float) for _, g in _group(work, by)["_v"]]
    ci = [bootstrap_mean_interval(g, N_RESAMPLES, CI_LEVEL) for g in groups]
    ci = np.array(ci, dtype=float).reshape(-1, 2)
    kind = [interval_kind(int(np.isfinite(g).sum()), CI_LEVEL) for g in groups]
    return out.assign(ci_low=ci[:, 0], ci_high=ci[:, 1], ci_kind=kind)


def interval_label(frame: pd.DataFrame, what: str = "the samples") -> str:
    """How the intervals of an aggregate (``ci_kind``) are to be read, for a caption."""
    kinds = set(frame.get("ci_kind", pd.Series(dtype=object)).dropna())
    if kinds == {"range"}:
        return (f"the range over {what} (fewer than {MIN_FOR_INTERVAL}: no "
                f"{CI_LEVEL:.0%} interval is claimed)").replace("%", " %")
    text = f"{CI_LEVEL:.0%} percentile-bootstrap interval over {what}".replace("%", " %")
    if "range" in kinds:
        text += f" (the range where fewer than {MIN_FOR_INTERVAL})"
    return text


def pool(scores: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Per-sample scores pooled per group of ``by``.

    Parameters
    ----------
    scores : DataFrame
        One row per sample (and whatever else ``by`` tells apart) with ``value``, a rate
        or mean over cells, and ``count``, the number of those cells (e.g.
        :attr:`landsight.studies.report.results.StudyResults.scores`). A row is *scored* when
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
        when none), ``ci_low`` and ``ci_high`` (the bootstrap interval of ``mean``; NaN
        for fewer than two scored rows) and ``n`` (= ``n_scored``).
    """
    scored = np.isfinite(scores["value"]) & (scores["count"] > 0)
    work = scores.assign(_v=scores["value"].where(scored),
                         _errors=(scores["value"] * scores["count"]).round().where(scored, 0.0),
                         _cells=scores["count"].where(scored, 0))
    out = _group(work, by).agg(n_samples=("value", "size"), n_scored=("_v", "count"),
                               errors=("_errors", "sum"), cells=("_cells", "sum"),
                               count_total=("count", "sum"), mean=("_v", _mean),
                               sample_min=("_v", "min"), sample_max=("_v", "max"))
    out = _with_bootstrap(out.reset_index(), work, by)
    out["errors"] = out["errors"].astype(np.int64)
    out["rate"] = (out["errors"] / out["cells"]).where(out["cells"] > 0)
    out["n"] = out["n_scored"]
    return out


def mean_ci(frame: pd.DataFrame, by: Sequence[str], value: str = "value") -> pd.DataFrame:
    """Mean of the finite ``value`` per group of ``by``, with its bootstrap interval.

    Returns
    -------
    DataFrame
        One row per group, columns ``by``, ``mean``, ``ci_low``, ``ci_high`` (NaN for
        fewer than two values), ``sample_min``, ``sample_max`` and ``n`` (finite values).
    """
    work = frame.assign(_v=frame[value].where(np.isfinite(frame[value])))
    out = _group(work, by).agg(mean=("_v", _mean), sample_min=("_v", "min"),
                               sample_max=("_v", "max"), n=("_v", "count"))
    return _with_bootstrap(out.reset_index(), work, by)


def add_wilson(frame: pd.DataFrame, successes: str, trials: str) -> pd.DataFrame:
    """``frame`` with ``ci_low`` and ``ci_high``, the Wilson score interval
    (:data:`CI_LEVEL`) of ``successes`` out of ``trials`` per row (NaN where there is no
    trial), and ``n`` (the trials)."""
    z = NormalDist().inv_cdf(0.5 + CI_LEVEL / 2)
    ci = np.array([wilson_interval(int(k), int(n), z)
                   for k, n in zip(frame[successes], frame[trials], strict=True)],
                  dtype=float).reshape(-1, 2)
    return frame.assign(ci_low=ci[:, 0], ci_high=ci[:, 1], n=frame[trials].astype(np.int64))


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
