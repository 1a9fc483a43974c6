"""Range measurement of an active sensor: sub-ray returns -> a beam's range -> a measured range.

Two steps of the lidar and radar models (docs/method.md section 3; the casting that feeds
them is :mod:`landsight.renderers.ray_trace`):

1. **Range mode** (:data:`RANGE_MODES`): a beam's range from the ranges ``t_s`` and
   received powers ``P_s`` of its returning sub-rays - the ``first`` (nearest), ``last``
   (farthest) or ``strongest`` (largest ``P_s``) sub-ray, the power-weighted ``mean``
   (the lidar's name) or ``centroid`` (the radar's name; the same estimator), or the
   radar's ``leading-edge``: the nearest sub-ray whose power is at least a threshold
   times the beam's peak sub-ray power. A beam without a returning sub-ray has no range.
   Written twice, for numpy (:func:`reduce_subrays`) and inside the Dr.Jit ray kernel
   (:func:`reduce_subrays_jit`: first and last returns as min / max, exact in any order,
   reduce in the ray kernel itself; sums reduce from the evaluated powers in a fixed
   order, so that scans stay bit-reproducible).
2. **Measurement**: Gaussian noise of sigma ``noise_m + noise_range_frac * range``,
   quantisation to the range resolution, the receiver's range gate, and the measured
   points; in numpy from a numpy generator (:func:`measure_ranges`,
   :func:`measured_beams`) or as a per-beam Dr.Jit kernel with one PCG32 stream per
   beam (:func:`measured_beams_jit`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError
from landsight.renderers.backend import mitsuba

#: Range modes: how a beam's range is reduced from its sub-rays (see the module docstring).
RANGE_MODES = ("first", "last", "strongest", "mean", "leading-edge", "centroid")
#: The range modes that are the power-weighted mean range of the returning sub-rays.
_WEIGHTED_MEAN = ("mean", "centroid")


def check_range_mode(range_mode: str, allowed: tuple[str, ...] = RANGE_MODES) -> str:
    """``range_mode`` if it is one of ``allowed``, else InputError naming the allowed values."""
    if range_mode not in allowed:
        raise InputError("range_mode", f"must be one of {', '.join(allowed)}, "
                                       f"got {range_mode!r}")
    return range_mode


def reduce_subrays(t_near: np.ndarray, power: np.ndarray, range_mode: str,
                   threshold_rel: float) -> tuple[np.ndarray, np.ndarray]:
    """Each beam's range and received power from its sub-rays (numpy).

    Parameters
    ----------
    t_near : ndarray, shape (B, K), float64
        Sub-ray ranges (m), ``inf`` where the sub-ray does not return.
    power : ndarray, shape (B, K), float64
        Received sub-ray powers ``P_s``, 0 where the sub-ray does not return.
    range_mode : str
        One of :data:`RANGE_MODES`.
    threshold_rel : float
        For ``"leading-edge"``: the fraction of the beam's peak sub-ray power a sub-ray
        needs to count.

    Returns
    -------
    range_m : ndarray, shape (B,), float64
        ``inf`` where no sub-ray returned.
    power : ndarray, shape (B,), float64
        The sum of ``P_s`` over the beam's sub-rays.
    """
    returning = np.isfinite(t_near)
    p_sum = power.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        if range_mode == "first":
            r = t_near.min(axis=1)
        elif range_mode == "last":
            r = np.where(returning, t_near, -np.inf).max(axis=1)
        elif range_mode in _WEIGHTED_MEAN:
            r = (power * np.where(returning, t_near, 0.0)).sum(axis=1) / p_sum
        else:
            level = power.max(axis=1, keepdims=True)
            if range_mode == "leading-edge":
                level = level * threshold_rel
            r = np.where(power >= level, t_near, np.inf).min(axis=1)
    return np.where(np.isfinite(r), r, np.inf), p_sum


def reduce_subrays_jit(valid, t, power, k: int, beam, range_mode: str, threshold_rel: float):
    """Each beam's range and received power from its sub-rays, inside the Dr.Jit ray kernel.

    Evaluates the ray kernel (once): ``first`` and ``last`` reduce in it (min / max are
    exact in any order, an atomic scatter); the sums reduce from the evaluated powers in
    a fixed order (float addition is order-dependent).

    Parameters
    ----------
    valid : mitsuba.Bool, width B * K
        Sub-rays that return (beam-major).
    t : mitsuba.Float, width B * K
        Sub-ray ranges (m).
    power : mitsuba.Float, width B * K
        Received sub-ray powers, 0 where not ``valid``.
    k : int
        Sub-rays per beam.
    beam : mitsuba.UInt32, width B * K
        Each sub-ray's beam index.
    range_mode, threshold_rel
        As :func:`reduce_subrays`.

    Returns
    -------
    range_m : mitsuba.Float, width B
        ``inf`` where no sub-ray returned (``-inf`` for ``"last"``).
    power : mitsuba.Float, width B
    """
    mi = mitsuba()
    import drjit as dr

    t_near = dr.select(valid, t, dr.inf)
    red = dr.ReduceOp
    if range_mode in ("first", "last"):
        if range_mode == "first":
            r = dr.block_reduce(red.Min, t_near, k, mode="symbolic")
        else:
            r = dr.block_reduce(red.Max, dr.select(valid, t, -dr.inf), k, mode="symbolic")
        dr.eval(r, power)  # the one ray-tracing kernel
        return r, dr.block_reduce(red.Add, power, k)
    dr.eval(t_near, power)  # the one ray-tracing kernel
    # everything below reads only these two evaluated arrays (using `valid` or `t` would
    # re-trace the rays): a sub-ray returns <=> t_near is finite; power is 0 elsewhere
    returning = dr.isfinite(t_near)
    p_sum = dr.block_reduce(red.Add, power, k)
    if range_mode in _WEIGHTED_MEAN:
        r = dr.block_reduce(red.Add, power * dr.select(returning, t_near, 0.0), k) / p_sum
    else:
        p_max = dr.block_reduce(red.Max, power, k)
        dr.eval(p_max)
        level = dr.gather(mi.Float, p_max, beam)
        if range_mode == "leading-edge":
            level = level * dr.opaque(mi.Float, float(threshold_rel))
        r = dr.block_reduce(red.Min, dr.select(power >= level, t_near, dr.inf), k)
    # no returning sub-ray: nan (mean: 0 / 0) becomes inf, like the other range modes
    return dr.select(dr.isnan(r), dr.inf, r), p_sum


def measure_ranges(true_range_m: np.ndarray, returned: np.ndarray, *, noise_m: float,
                   noise_range_frac: float, resolution_m: float, min_range_m: float,
                   max_range_m: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Range measurement: Gaussian noise, quantisation, range gate.

    Parameters
    ----------
    true_range_m : ndarray, shape (B,)
        Noise-free beam ranges (m); values where ``returned`` is False are ignored.
    returned : ndarray of bool, shape (B,)
        Beams that received a return.
    noise_m, noise_range_frac : float
        Noise standard deviation ``noise_m + noise_range_frac * range`` (m).
    resolution_m : float
        Quantisation step (m); 0 turns it off.
    min_range_m, max_range_m : float
        Measured ranges outside the window are rejected (the receiver's gate).
    rng : numpy Generator
        Draws exactly ``B`` normals (also for beams without return), so the noise of a
        beam does not depend on which other beams returned.

    Returns
    -------
    range_m : ndarray, float64, shape (B,)
        Measured range, 0 where not valid.
    valid : ndarray of bool, shape (B,)
    """
    r0 = np.where(returned, np.asarray(true_range_m, dtype=np.float64), 0.0)
    r = rng.standard_normal(r0.shape)
    # r0 + (noise_m + noise_range_frac * r0) * noise, in place (the same float64 operations)
    if noise_range_frac:
        r *= noise_m + noise_range_frac * r0
    else:
        r *= noise_m
    r += r0
    if resolution_m > 0:
        np.divide(r, resolution_m, out=r)
        np.round(r, out=r)
        r *= resolution_m
    valid = returned & (r >= min_range_m) & (r <= max_range_m)
    r[~valid] = 0.0
    return r, valid


@dataclass(frozen=True)
class MeasuredBeams:
    """Per-beam measured returns (numpy, shape ``(B,)`` unless stated).

    Attributes
    ----------
    range_m : float32
        Measured range along the beam centre (m, noise, quantisation and gate applied);
        0 where not ``valid``.
    valid : bool
        The beam returned and its measured range passed the range gate.
    power : float32
        Received power, the sum of the returning sub-rays' ``P_s``; 0 where not ``valid``.
    points_scene_m : float32, shape (B, 3)
        Measured points ``origin + range * direction`` in the scene frame
        (world minus the scene frame's offset), float32 as the range-scan product stores
        them; 0 (the scene-frame origin, i.e. the product's ``points_offset_m``) where
        not ``valid``.
    """

    range_m: np.ndarray
    valid: np.ndarray
    power: np.ndarray
    points_scene_m: np.ndarray


def measured_beams(true_range_m: np.ndarray, returned: np.ndarray, power: np.ndarray,
                   directions: np.ndarray, origin_scene_m: np.ndarray, *, noise_m: float,
                   noise_range_frac: float, resolution_m: float, min_range_m: float,
                   max_range_m: float, rng: np.random.Generator) -> MeasuredBeams:
    """The measurement of :func:`measure_ranges` and its points (numpy).

    Parameters
    ----------
    true_range_m, returned
        As :func:`measure_ranges`.
    power : ndarray, shape (B,)
        Received beam powers.
    directions : ndarray, shape (B, 3)
        Unit beam-centre directions (world = scene frame orientation).
    origin_scene_m : ndarray, shape (3,)
        Sensor position in the scene frame (m).
    noise_m, noise_range_frac, resolution_m, min_range_m, max_range_m, rng
        As :func:`measure_ranges`.
    """
    r, valid = measure_ranges(true_range_m, returned, noise_m=noise_m,
                              noise_range_frac=noise_range_frac, resolution_m=resolution_m,
                              min_range_m=min_range_m, max_range_m=max_range_m, rng=rng)
    pts = (origin_scene_m[None, :] + r[:, None] * directions).astype(np.float32)
    pts[~valid] = 0.0
    return MeasuredBeams(range_m=r.astype(np.float32), valid=valid,
                         power=np.where(valid, power, 0.0).astype(np.float32),
                         points_scene_m=pts)


def measured_beams_jit(true_range_m, power, directions, n_beams: int,
                       origin_scene_m: np.ndarray, *, noise_m: float, noise_range_frac: float,
                       resolution_m: float, min_range_m: float, max_range_m: float,
                       stream_seed: int) -> MeasuredBeams:
    """The measurement as one per-beam Dr.Jit kernel on the ray kernel's device arrays.

    The range noise comes from one PCG32 stream per beam (Box-Muller) seeded by
    ``stream_seed``, so a beam's noise does not depend on which other beams returned.
    Model values enter as opaque parameters: a new seed or model reuses the kernel.

    Parameters
    ----------
    true_range_m : mitsuba.Float, width B
        Beam ranges, not finite where nothing returned.
    power : mitsuba.Float, width B
    directions : mitsuba.Vector3f, width B
        Unit beam-centre directions.
    n_beams : int
    origin_scene_m : ndarray, shape (3,)
        Sensor position in the scene frame (m).
    noise_m, noise_range_frac, resolution_m, min_range_m, max_range_m
        As :func:`measure_ranges`.
    stream_seed : int
        Seed of the per-beam streams, in ``[0, 2**63 - 1)``.
    """
    mi = mitsuba()
    import drjit as dr

    returned = dr.isfinite(true_range_m)
    r0 = dr.select(returned, true_range_m, 0.0)
    # opaque: a new seed or model must not recompile the kernel
    gen = mi.PCG32(n_beams, dr.opaque(mi.UInt64, stream_seed))
    z = mi.warp.square_to_std_normal(mi.Point2f(gen.next_float32(), gen.next_float32())).x
    sigma = dr.opaque(mi.Float, float(noise_m)) + dr.opaque(mi.Float,
                                                           float(noise_range_frac)) * r0
    r = r0 + sigma * z
    if resolution_m > 0:
        res = dr.opaque(mi.Float, float(resolution_m))
        r = dr.round(r / res) * res
    valid = (returned & (r >= dr.opaque(mi.Float, float(min_range_m)))
             & (r <= dr.opaque(mi.Float, float(max_range_m))))
    r = dr.select(valid, r, 0.0)
    o = mi.Point3f(*(dr.opaque(mi.Float, float(c)) for c in origin_scene_m))
    p = dr.select(valid, o + r * directions, 0.0)
    power = dr.select(valid, power, 0.0)
    dr.eval(r, valid, p, power)
    pts = np.empty((n_beams, 3), dtype=np.float32)
    for i in range(3):
        pts[:, i] = np.asarray(p[i])
    return MeasuredBeams(range_m=np.asarray(r), valid=np.asarray(valid, dtype=bool),
                         power=np.asarray(power), points_scene_m=pts)
