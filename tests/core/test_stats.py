"""landsight.core.stats.percentile against numpy.percentile."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.stats import percentile


@pytest.mark.parametrize("dtype", [np.uint16, np.uint32, np.int64, np.int32])
def test_integer_histogram_path_matches_numpy(dtype):
    rng = np.random.default_rng(2)
    for trial in range(40):
        n = int(rng.integers(4096, 70000))
        top = int(rng.choice([3, 255, 4095, 70000]))
        v = rng.integers(0, top + 1, n).astype(dtype)
        if np.issubdtype(dtype, np.signedinteger) and trial % 2:
            v = (v.astype(np.int64) - top // 2).astype(dtype)
        for q in (0.0, 1.0, 50.0, 99.0, 99.5, 100.0, float(rng.uniform(0, 100))):
            want = np.percentile(v, q)
            assert percentile(v, q) == pytest.approx(want, rel=1e-12, abs=1e-9), (trial, q)


def test_other_arrays_take_numpy_itself():
    rng = np.random.default_rng(3)
    f = rng.normal(size=10000)
    assert percentile(f, 37.0) == np.percentile(f, 37.0)
    small = np.arange(100, dtype=np.uint16)
    assert percentile(small, 99.5) == np.percentile(small, 99.5)
    wide = np.array([0, 2**40] * 3000, dtype=np.int64)
    assert percentile(wide, 50.0) == np.percentile(wide, 50.0)
    with pytest.raises(ValueError):
        percentile(np.array([], np.uint16), 50.0)
