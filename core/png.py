"""8-bit PNG previews, written atomically (a temporary file renamed into place).

Previews are for people, not for analysis (the EXR products hold the data), so they use
zlib level 1 and the "up" row filter: several times faster than OpenCV's default (level
3 with adaptive filters) for a few per cent more bytes.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from landsight.core.atomic import atomic_write_bytes
from landsight.core.errors import InputError

#: zlib level of the previews (0-9).
PNG_COMPRESSION_LEVEL = 1


def write_png(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Write a uint8 image, shape (H, W) gray or (H, W, 3) BGR, to ``path`` atomically."""
    import cv2

    img = np.asarray(image)
    if img.dtype != np.uint8 or img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] != 3):
        raise InputError("image", f"must be uint8 (H, W) or (H, W, 3), got {img.dtype} "
                                  f"{img.shape}")
    ok, buf = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, PNG_COMPRESSION_LEVEL,
                                         cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP])
    if not ok:
        raise InputError(str(path), "could not encode PNG")
    return atomic_write_bytes(path, buf.tobytes())
