"""A hazard map preview with its colour bar, as one 8-bit image (``hazard.png``).

The map keeps the paper's gray scale (0 black = unsafe ... 255 light = safe, section II-D)
and UNKNOWN in :data:`landsight.hazard.maps.UNKNOWN_BGR`; small maps are enlarged by a
whole factor (nearest cell, so that every cell stays a square of one value), and a strip
below shows the scale with the hazard classes' boundaries and the UNKNOWN swatch.
"""

from __future__ import annotations

import numpy as np

from landsight.hazard.maps import UNKNOWN_BGR

#: Smallest width of the map part of the image, pixels (small maps are enlarged).
MIN_WIDTH_PX = 320
#: Height of the colour-bar strip below the map, pixels.
BAR_HEIGHT_PX = 44
#: Ticks of the bar: the paper's levels of the T-hazard scale (UNSAFE, RISKY.., SAFE).
TICKS = ((0, "0 unsafe"), (85, "85"), (170, "170"), (255, "255 safe"))


def enlargement(shape: tuple[int, int], min_width_px: int = MIN_WIDTH_PX) -> int:
    """The whole factor a map of ``shape`` (rows, cols) is enlarged by (>= 1)."""
    return max(1, -(-min_width_px // max(int(shape[1]), 1)))


def with_colour_bar(bgr: np.ndarray, title: str = "T-hazard") -> np.ndarray:
    """The preview ``bgr`` (rows, cols, 3 uint8) enlarged by :func:`enlargement`, above a
    colour bar of the 0-255 gray scale and an UNKNOWN swatch.

    Returns
    -------
    ndarray, shape (k rows + BAR_HEIGHT_PX, max(k cols, MIN_WIDTH_PX), 3), uint8
        The map occupies the top-left ``k rows x k cols`` pixels exactly.
    """
    import cv2

    img = np.asarray(bgr, dtype=np.uint8)
    k = enlargement(img.shape[:2])
    big = np.repeat(np.repeat(img, k, axis=0), k, axis=1)
    width = max(big.shape[1], MIN_WIDTH_PX)
    out = np.full((big.shape[0] + BAR_HEIGHT_PX, width, 3), 255, np.uint8)
    out[:big.shape[0], :big.shape[1]] = big
    top = big.shape[0] + 4
    swatch = 40  # UNKNOWN swatch at the right
    x0, x1 = 6, width - swatch - 16
    ramp = np.rint(np.linspace(0, 255, x1 - x0)).astype(np.uint8)
    out[top:top + 12, x0:x1] = ramp[None, :, None]
    out[top:top + 12, width - swatch - 6:width - 6] = UNKNOWN_BGR
    font, scale, ink = cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0)
    for value, label in TICKS:
        x = x0 + int(round(value / 255 * (x1 - x0 - 1)))
        out[top + 12:top + 16, x] = ink
        (tw, _), _ = cv2.getTextSize(label, font, scale, 1)
        tx = min(max(x - tw // 2, 0), x1 - tw)
        cv2.putText(out, label, (tx, top + 27), font, scale, ink, 1, cv2.LINE_AA)
    cv2.putText(out, "UNKNOWN", (width - swatch - 14, top + 27), font, 0.3, ink, 1,
                cv2.LINE_AA)
    cv2.putText(out, title, (x0, top + 38), font, scale, ink, 1, cv2.LINE_AA)
    return out
