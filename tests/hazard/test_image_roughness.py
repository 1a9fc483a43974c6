"""Paper eq. 1 (windowed intensity standard deviation) vs a brute-force loop."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.hazard.image_roughness import intensity_std


def _brute(img, n, m, unknown):
    rows, cols = img.shape
    out = np.zeros(img.shape)
    bad = np.zeros(img.shape, bool)
    for r in range(rows):
        for c in range(cols):
            sl = (slice(max(0, r - n // 2), r + n // 2 + 1),
                  slice(max(0, c - m // 2), c + m // 2 + 1))
            v = img[sl][~unknown[sl]]
            if unknown[r, c] or v.size < 0.25 * n * m:
                bad[r, c] = True
                continue
            i_m = v.sum() / v.size  # eq. 1: I_m = (1/NM) sum I
            out[r, c] = np.sqrt(np.sum((i_m - v) ** 2) / v.size)
    return out, bad


@pytest.mark.parametrize("with_unknown", [False, True])
@pytest.mark.parametrize("window", [(5, 7), (3, 3), (1, 5)])
def test_eq1_matches_brute_force(with_unknown, window):
    rng = np.random.default_rng(4)
    img = 1000.0 + rng.uniform(0, 255, (23, 31))  # offset: the centring must keep digits
    unknown = (rng.random(img.shape) < 0.15) if with_unknown else np.zeros(img.shape, bool)
    ref, bad = _brute(img, *window, unknown)
    got, unk = intensity_std(img, window, unknown if with_unknown else None)
    np.testing.assert_array_equal(unk, bad)
    np.testing.assert_allclose(got[~bad], ref[~bad], atol=1e-9)


def test_checkerboard_closed_form():
    img = (np.indices((9, 9)).sum(axis=0) % 2).astype(float)
    std, _ = intensity_std(img, 3)
    # an interior 3x3 window holds 4 or 5 ones of 9: std = sqrt(p (1 - p)) = sqrt(20) / 9
    np.testing.assert_allclose(std[1:-1, 1:-1], np.sqrt(20.0) / 9.0, atol=1e-12)


def test_nan_pixels_are_unknown_and_bad_inputs():
    img = np.ones((8, 8))
    img[2, 3] = np.nan
    std, unk = intensity_std(img, 3)
    assert unk[2, 3] and unk.sum() == 1 and np.all(std[~unk] == 0)
    with pytest.raises(InputError, match="odd"):
        intensity_std(img, 4)
    with pytest.raises(InputError, match="larger"):
        intensity_std(img, 9)
    with pytest.raises(InputError, match="no valid"):
        intensity_std(np.full((5, 5), np.nan), 3)
    with pytest.raises(InputError, match="2-D"):
        intensity_std(np.zeros((4, 4, 3)), 3)
