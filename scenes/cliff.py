"""A cliff wall: a straight scarp of given height, orientation and position.

The paper's "cliff walls" testbed terrain (docs/method.md section 9; issue 2,
section 2). The scarp is a smooth step across a straight line,

    dz(s) = (height_m / 2) * tanh(2 s / width_m),

where ``s`` is the signed horizontal distance (m) from the scarp's mid-line,
positive toward ``azimuth_deg``. The step rises by ``height_m`` from far
below to far above, and its steepest gradient, at ``s = 0``, is exactly
``height_m / width_m``. The tanh profile is this project's choice (the paper
does not give one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import require_range


@dataclass(frozen=True)
class CliffWall:
    """A straight scarp.

    Parameters
    ----------
    height_m : float
        Total rise of the step, metres, in (0, 1000]. Default 8 m.
    azimuth_deg : float
        Direction in which the ground rises, degrees clockwise from north
        (+y) toward east (+x), finite (the convention of :mod:`landsight.scenes.sun`).
        Default 90 (higher ground to the east).
    offset_m : float
        Signed distance of the scarp mid-line from the reference centre (the
        grid centre in :func:`landsight.scenes.procedural.compose`) along
        ``azimuth_deg``, metres. Default 0.
    width_m : float
        Horizontal width of the step, metres, > 0: ``height_m / width_m`` is
        the steepest gradient. Default 3 m (a 69.4 deg face for 8 m).

    The defaults are this project's choice.
    """

    height_m: float = 8.0
    azimuth_deg: float = 90.0
    offset_m: float = 0.0
    width_m: float = 3.0

    def __post_init__(self) -> None:
        require_range("cliff.height_m", self.height_m, 0.0, 1000.0, low_inclusive=False)
        require_range("cliff.azimuth_deg", self.azimuth_deg, -1e6, 1e6)
        require_range("cliff.offset_m", self.offset_m, -1e9, 1e9)
        require_range("cliff.width_m", self.width_m, 0.0, None, low_inclusive=False)

    @property
    def max_slope_deg(self) -> float:
        """Slope of the steepest part of the face, degrees."""
        return float(np.degrees(np.arctan(self.height_m / self.width_m)))


def cliff_elevation(x_m: np.ndarray, y_m: np.ndarray, cliff: CliffWall,
                    center_m: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Elevation change (m) of a scarp at world points ``(x_m, y_m)``.

    Parameters
    ----------
    x_m, y_m : ndarray
        World coordinates, metres (broadcastable to each other).
    cliff : CliffWall
        Scarp parameters.
    center_m : (float, float)
        Reference point the offset is measured from, metres.

    Returns
    -------
    ndarray, float64
        ``(height_m / 2) tanh(2 s / width_m)``, in ``(-height/2, height/2)``.
    """
    az = np.radians(cliff.azimuth_deg)
    s = ((np.asarray(x_m, dtype=np.float64) - center_m[0]) * np.sin(az)
         + (np.asarray(y_m, dtype=np.float64) - center_m[1]) * np.cos(az) - cliff.offset_m)
    return 0.5 * cliff.height_m * np.tanh(2.0 * s / cliff.width_m)
