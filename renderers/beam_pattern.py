"""Beam patterns of the active sensors: beam centres, the sub-rays inside a beam, sampling.

An active sensor (docs/method.md section 3, the paper's lidar and radar of section II-B and
Table II) is modelled as a set of **beams**, each a bundle of ``K`` **sub-rays** spread
over the beam's angular footprint and weighted by its intensity (or antenna) profile.
This module lays the pattern out in numpy, independent of Mitsuba: the beam centres of a
flash array (:func:`flash_tangents`), the sub-ray offsets and weights inside one beam
(:func:`subray_pattern`, over the equal-area :func:`sunflower_disc`) and each beam's own
``(right, up)`` basis in the world (:func:`beam_bases`). It is also the one home of the
deterministic sampling utilities (:data:`GOLDEN_ANGLE`) that the solar disc
(:mod:`landsight.renderers.sun_disc`) shares.

Directions follow :mod:`landsight.scenes.pose`: beam ``(row, col)`` of a pattern has tangent
offsets ``(tan_right, tan_up)`` from the boresight; row 0 is the image top.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from landsight.scenes.pose import Pose

#: The golden angle (rad), ``pi (3 - sqrt 5)``: successive points of a sunflower spiral
#: turn by it, so that no direction is preferred.
GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


def flash_tangents(rows: int, cols: int, fov_x_deg: float,
                   fov_y_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Beam centres of a flash array, equally spaced in angle across the field of view.

    Parameters
    ----------
    rows, cols : int
        Beams along image up/down and left/right, each >= 1.
    fov_x_deg, fov_y_deg : float
        Full field of view across the columns / rows, degrees, in (0, 180).

    Returns
    -------
    tan_right, tan_up : ndarray, shape (rows, cols), float64
        Tangent offsets from the boresight (see :meth:`landsight.scenes.pose.Pose.directions`);
        row 0 is the top of the image (largest ``tan_up``).
    """
    ax = (np.arange(cols) + 0.5 - 0.5 * cols) * np.radians(fov_x_deg) / cols
    ay = (0.5 * rows - (np.arange(rows) + 0.5)) * np.radians(fov_y_deg) / rows
    tan_right, tan_up = np.meshgrid(np.tan(ax), np.tan(ay))
    return tan_right, tan_up


def sunflower_disc(k: int) -> np.ndarray:
    """``k`` points on the unit disc, one per equal-area stratum (Vogel's sunflower spiral).

    Deterministic: point ``i`` lies at radius ``sqrt((i + 0.5) / k)`` and polar angle
    ``i`` times the golden angle, so every point stands for the same area (the same solid
    angle of a narrow cone) and the pattern has no preferred direction. ``k == 1`` gives
    the centre.

    Returns
    -------
    ndarray, shape (k, 2), float64
        ``(x, y)`` on the unit disc.
    """
    if k == 1:
        return np.zeros((1, 2))  # a single ray is the beam axis
    i = np.arange(k, dtype=np.float64)
    r = np.sqrt((i + 0.5) / k)
    phi = i * GOLDEN_ANGLE
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)


def subray_pattern(k: int, half_angle_rad: float,
                   profile: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Sub-ray angular offsets inside a cone of half-angle ``half_angle_rad`` and their weights.

    Parameters
    ----------
    k : int
        Sub-rays per beam, >= 1.
    half_angle_rad : float
        Half-angle (rad) of the sampled cone, > 0.
    profile : callable
        ``profile(psi_rad) -> relative power`` as a function of the off-axis angle.

    Returns
    -------
    offsets : ndarray, shape (k, 2), float64
        ``tan(psi) * (cos phi, sin phi)``: tangent offsets in the beam's own
        (right, up) basis (see :func:`beam_bases`).
    weights : ndarray, shape (k,), float64
        ``profile(psi)`` normalised to sum 1 (the strata have equal solid angle).
    """
    disc = sunflower_disc(k)
    r = np.hypot(disc[:, 0], disc[:, 1])
    psi = r * half_angle_rad
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(r > 0, np.tan(psi) / r, 0.0)
    offsets = disc * scale[:, None]
    w = np.asarray(profile(psi), dtype=np.float64)
    return offsets, w / w.sum()


def beam_bases(directions: np.ndarray, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors perpendicular to each beam, close to the sensor's right and up axes.

    Parameters
    ----------
    directions : ndarray, shape (B, 3)
        Unit beam directions (world).
    pose : Pose

    Returns
    -------
    u, v : ndarray, shape (B, 3), float64
        ``u`` is the sensor's right axis made perpendicular to the beam, ``v = d x u``
        (so ``(u, v, d)`` is right-handed and ``v`` is close to the sensor's up axis).
    """
    d = np.asarray(directions, dtype=np.float64)
    u = pose.right[None, :] - np.sum(d * pose.right, axis=-1, keepdims=True) * d
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    v = np.cross(d, u)
    return u, v
