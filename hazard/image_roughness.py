"""Camera roughness: the local intensity standard deviation of Howard & Seraji 2004,
section II-C, eq. 1 (docs/method.md section 4).

For each pixel, over a window ``w`` of ``N x M`` pixels centred on it::

    I_m = (1 / (N M)) sum_w I
    V   = sqrt( (1 / (N M)) sum_w (I_m - I)^2 )

computed in O(1) per pixel from box sums of ``I`` and ``I^2`` (float64, intensities
centred on the image mean first so the subtraction ``E[I^2] - E[I]^2`` keeps its
digits). UNKNOWN pixels are left out of the sums (``N M`` is then the number of
valid pixels); windows with fewer than ``min_valid_fraction`` valid pixels, and the
UNKNOWN pixels themselves, are UNKNOWN.
"""

from __future__ import annotations

import cv2
import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.maps import unknown_mask

#: Project default (not the paper's): smallest valid share of a window's pixels.
DEFAULT_MIN_VALID_FRACTION = 0.25


def _window_shape(window_px) -> tuple[int, int]:
    if np.isscalar(window_px):
        window_px = (window_px, window_px)
    try:
        n, m = (int(v) for v in window_px)
    except (TypeError, ValueError):
        raise InputError("window_px",
                         f"must be an int or (rows, cols), got {window_px!r}") from None
    if n < 1 or m < 1 or n % 2 == 0 or m % 2 == 0:
        raise InputError("window_px", f"must be odd sizes >= 1 (a centred window), got {(n, m)}")
    return n, m


def intensity_std(intensity: np.ndarray, window_px: int | tuple[int, int],
                  unknown: np.ndarray | None = None,
                  min_valid_fraction: float = DEFAULT_MIN_VALID_FRACTION
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Windowed intensity standard deviation V (paper eq. 1).

    Parameters
    ----------
    intensity : ndarray (rows, cols)
        Image intensity (any units; NaN = UNKNOWN).
    window_px : int or (N, M)
        Window rows and columns in pixels, odd.
    unknown : ndarray of bool, optional
        UNKNOWN pixels (excluded from the sums).
    min_valid_fraction : float
        Windows with a smaller share of valid pixels are UNKNOWN (default 0.25).

    Returns
    -------
    std : ndarray float64 (rows, cols)
        V, in the intensity's units; 0 where UNKNOWN.
    unknown : ndarray bool (rows, cols)
    """
    img = np.asarray(intensity, dtype=np.float64)
    if img.ndim != 2:
        raise InputError("intensity", f"must be a 2-D (gray) image, got shape {img.shape}")
    n, m = _window_shape(window_px)
    if n > img.shape[0] or m > img.shape[1]:
        raise InputError("window_px", f"window {(n, m)} is larger than the image {img.shape}")
    if not (0.0 < min_valid_fraction <= 1.0):
        raise InputError("min_valid_fraction", f"must be in (0, 1], got {min_valid_fraction!r}")
    unk = unknown_mask(img, unknown, "the image", field="intensity", cell="pixel")
    valid = ~unk
    border = cv2.BORDER_CONSTANT
    if unk.any():
        mean = float(img[valid].mean())
        x = np.where(valid, img - mean, 0.0)
        cnt = cv2.boxFilter(valid.astype(np.float64), -1, (m, n), normalize=False,
                            borderType=border)
    else:
        x = img - float(img.mean())
        cnt = None
    s1 = cv2.boxFilter(x, -1, (m, n), normalize=False, borderType=border)
    s2 = cv2.boxFilter(x * x, -1, (m, n), normalize=False, borderType=border)
    if cnt is None:
        # windows hanging off the image see fewer pixels: count them in closed form
        rows, cols = img.shape
        cr = _line_counts(rows, n)
        cc = _line_counts(cols, m)
        cnt = np.multiply.outer(cr, cc)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu = s1 / cnt
        var = s2 / cnt - mu * mu
    std = np.sqrt(np.maximum(var, 0.0))
    bad = unk | (cnt < max(1.0, min_valid_fraction * n * m) - 1e-9)
    std[bad] = 0.0
    return std, bad


def _line_counts(size: int, n: int) -> np.ndarray:
    """Number of in-range positions of a centred length-``n`` window along an axis."""
    h = n // 2
    i = np.arange(size)
    return (np.minimum(i + h, size - 1) - np.maximum(i - h, 0) + 1).astype(np.float64)
