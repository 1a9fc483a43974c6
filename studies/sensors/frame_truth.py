"""The ground truth in a camera frame's image space: ``truth_safe`` and ``truth_hazard``.

An image model learns from the frame alone when each pixel carries the truth it is
scored against. The truth (:mod:`landsight.hazard.truth`, the lander centred on each cell
of the terrain's grid) is read at each pixel's hit point, in world coordinates
(``P + scene_frame offset``), from the cell that contains it
(:func:`landsight.scenes.grid.sample_nearest`), so that no reprojection is needed. The study
scores maps on the fused grid the same way (nearest truth cell,
:mod:`landsight.studies.experiment.step`).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from landsight.scenes.grid import sample_nearest

if TYPE_CHECKING:  # the hazard stack and the renderers load on first use
    from landsight.hazard.truth import TruthMaps
    from landsight.renderers.frame import CameraFrame


def image_truth(frame: CameraFrame, truth: TruthMaps) -> tuple[np.ndarray, np.ndarray]:
    """The truth at each pixel's hit point.

    Parameters
    ----------
    frame : CameraFrame
        A rendered frame (its ``P.*`` hit points and ``valid`` mask).
    truth : TruthMaps
        The ground truth on the terrain's grid.

    Returns
    -------
    truth_safe : ndarray float32 (H, W)
        1 where the truth says safe, 0 unsafe; NaN where the pixel missed the terrain,
        its hit point lies off the truth grid, or the truth there is UNKNOWN.
    truth_hazard : ndarray float32 (H, W)
        The graded truth hazard, 0..255 (255 = safe, the ``T`` of ``truth.exr``); NaN
        where ``truth_safe`` is.
    """
    off = frame.scene_frame.offset
    valid = frame.valid
    # world x, y of the hit points; NaN where the ray missed (sampled as off the grid)
    x = np.where(valid, frame.position_m[..., 0].astype(np.float64) + off[0], np.nan)
    y = np.where(valid, frame.position_m[..., 1].astype(np.float64) + off[1], np.nan)
    grid = truth.grid
    unknown = sample_nearest(grid, (truth.unknown | truth.graded.unknown).astype(np.float64),
                             x, y, fill=1.0) > 0.5
    safe = sample_nearest(grid, truth.safe.astype(np.float64), x, y)
    hazard = sample_nearest(grid, truth.graded.value.astype(np.float64), x, y)
    bad = unknown | np.isnan(safe)
    return (np.where(bad, np.nan, safe).astype(np.float32),
            np.where(bad, np.nan, hazard).astype(np.float32))


def frame_with_truth(frame: CameraFrame, truth: TruthMaps) -> CameraFrame:
    """``frame`` with its ``truth_safe`` and ``truth_hazard`` channels (:func:`image_truth`),
    and the truth model and lander in its metadata (``truth``)."""
    safe, hazard = image_truth(frame, truth)
    meta = {**frame.metadata, "truth": {"model": truth.model, "lander": truth.lander.to_dict()}}
    return dataclasses.replace(frame, truth_safe=safe, truth_hazard=hazard, metadata=meta)
