"""Order statistics of sensor images, shared by the renderers and the hazard stack.

:func:`percentile` is ``numpy.percentile`` (its default linear interpolation between
order statistics, Hyndman & Fan type 7) for any array; for integer images such as a
camera's DN it reads the two order statistics off a histogram instead of partially
sorting the pixels: one pass instead of a partial sort (``benchmarks/``).
"""

from __future__ import annotations

import numpy as np

#: Integer ranges up to this many distinct values use the histogram.
_MAX_HISTOGRAM_BINS = 1 << 20


def percentile(values: np.ndarray, q: float) -> float:
    """The ``q``-th percentile (0-100) of ``values`` (any shape), as ``numpy.percentile``.

    For an integer array the result is the same linear interpolation
    ``a + (b - a) * g`` between the order statistics ``a = v[k]`` and ``b = v[k + 1]``
    of the sorted values, ``h = (n - 1) q / 100``, ``k = floor(h)``, ``g = h - k``; it
    may differ from numpy's rounding in the last bits.
    """
    v = np.asarray(values).ravel()
    if v.size == 0:
        raise ValueError("percentile of an empty array")
    if v.dtype.kind not in "iu" or v.size < 4096:
        return float(np.percentile(v, q))
    lo_v, hi_v = int(v.min()), int(v.max())
    if hi_v - lo_v >= _MAX_HISTOGRAM_BINS:
        return float(np.percentile(v, q))
    counts = np.bincount((v - lo_v).astype(np.intp, copy=False), minlength=hi_v - lo_v + 1)
    cum = np.cumsum(counts)
    h = (v.size - 1) * (float(q) / 100.0)
    k = int(np.floor(h))
    g = h - k
    # value of order statistic i (0-based): first bin whose cumulative count exceeds i
    a = lo_v + int(np.searchsorted(cum, k, side="right"))
    b = lo_v + int(np.searchsorted(cum, min(k + 1, v.size - 1), side="right"))
    return float(a + (b - a) * g)
