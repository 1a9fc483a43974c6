"""Ground truth of a camera view: pixel rays, shadow rays and the visible share of the sun.

The truth channels of a camera frame (:class:`landsight.renderers.frame.CameraFrame`;
docs/method.md section 4) come from rays traced directly, not from Mitsuba AOVs (the AOV
``depth`` is not the range, and pixel filters blend geometry across edges):

* One ray per pixel centre (:func:`landsight.renderers.intrinsics.pixel_directions`)
  through :meth:`TerrainScene.ray_intersect` (robust intersections): range, scene-frame
  position, normal (facing the viewer), terrain label, sun incidence angle.
* A shadow ray from each hit point toward the sun (:meth:`TerrainScene.ray_test`), its
  origin lifted off the surface by :func:`shadow_offset_m`; a point whose surface turns
  away from the sun is in attached shadow.
* With a disc sun (``Sun.disc``, :mod:`landsight.renderers.sun_disc`), the
  ``shadow_fraction`` of a hit point: the share of the solar disc visible from it (1:
  fully lit, 0: umbra), measured as the share of equal-solid-angle disc directions that
  it sees (a direction below the local surface plane counts as hidden). Tracing ``N``
  rays per pixel would cost ``N`` times the shadow mask, so the disc is first probed with
  :data:`landsight.renderers.sun_disc.PROBE_COUNT` directions
  (:func:`landsight.renderers.sun_disc.probe_directions`: the centre, an inner ring of 8
  at 0.55 of the radius and the 8 vertices of the octagon circumscribed about the disc,
  just outside it). A straight occluding edge (a horizon, a rock's or a scarp's rim, at
  the scale of the disc) that crosses the disc always separates two vertices of a
  circumscribed polygon, so such an edge is never missed; where all probes agree the
  fraction is 0 or 1, elsewhere :data:`TRUTH_DISC_SAMPLES` disc directions (the same
  sunflower pattern, finer than the render's) are traced. Cell centres never reach the
  rim: behind a straight edge the measured penumbra is about 1 % narrower than the
  geometric one with 1024 directions, and 2-3 % with the render's 64 (measured in the
  tests' step geometry). An occluder that hides part of the disc while missing every
  probe - one smaller than about a third of the disc, i.e. a 0.5 m rock seen from more
  than about 250 m on Mars - is missed: a documented limit of the probing.

The channels do not depend on the Dr.Jit thread count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError
from landsight.renderers.backend import is_jit_variant, mitsuba
from landsight.renderers.frame import NO_LABEL, SKIRT_LABEL
from landsight.renderers.intrinsics import CameraModel, pixel_directions
from landsight.renderers.scene import TerrainScene
from landsight.renderers.sun_disc import disc_directions, probe_directions
from landsight.scenes.pose import Pose

#: Disc directions of the shadow-fraction truth where the probes disagree (finer than the
#: render: only penumbra pixels pay for them), project default.
TRUTH_DISC_SAMPLES = 1024


def shadow_offset_m(points_scene: np.ndarray) -> np.ndarray:
    """Offset (m) of shadow-ray origins along the normal: 1 mm plus float32 slack."""
    return 1e-3 + 4e-7 * np.abs(points_scene).max(axis=-1)


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """Per-pixel geometric truth of one view (arrays as in :class:`CameraFrame`)."""

    range_m: np.ndarray
    position_m: np.ndarray
    normal: np.ndarray
    incidence_deg: np.ndarray
    shadow: np.ndarray
    label: np.ndarray
    valid: np.ndarray
    shadow_fraction: np.ndarray | None = None


def trace_ground_truth(tscene: TerrainScene, camera: CameraModel, pose: Pose,
                       method: str = "auto") -> GroundTruth:
    """Trace one ray per pixel centre and one shadow ray per hit.

    Parameters
    ----------
    method : {"auto", "jit", "numpy"}
        ``"jit"`` traces and shades in one fused drjit kernel (llvm/cuda variants);
        ``"numpy"`` goes through :meth:`TerrainScene.ray_intersect` / ``ray_test``
        (works in every variant, the scalar fallback's only way). ``"auto"`` picks
        ``"jit"`` where available. Both give the same masks and, to float32
        rounding, the same geometry.

    Returns
    -------
    GroundTruth
        ``position_m`` in the scene frame (world = + ``tscene.frame.offset``); NaN in
        the float channels and ``-1`` labels where the pixel ray missed the terrain.
        With a disc sun (``Sun.disc``) ``shadow_fraction`` is the share of the disc each
        hit point sees (:func:`visible_fraction`), else None.
    """
    if method not in ("auto", "jit", "numpy"):
        raise InputError("method", f"must be auto, jit or numpy, got {method!r}")
    if method == "jit" and not is_jit_variant():
        raise InputError("method", "'jit' needs an llvm or cuda variant")
    if method == "numpy" or not is_jit_variant():
        hit, rng, p_scene, n, incidence, shadow = _trace_numpy(tscene, camera, pose)
    else:
        hit, rng, p_scene, n, incidence, shadow = _trace_jit(tscene, camera, pose)
    h, w = camera.shape
    labels = np.full(hit.shape, NO_LABEL, np.int32)
    if hit.any():
        g = tscene.terrain.grid
        off = tscene.frame
        # cell of each hit, from scene-frame coordinates (float64 on the host)
        col = np.floor((p_scene[hit, 0] + (off.offset_x_m - g.origin_x_m)) / g.cell_size_m)
        row = np.floor(((g.origin_y_m - off.offset_y_m) - p_scene[hit, 1]) / g.cell_size_m)
        r = np.clip(row.astype(np.int64), 0, g.rows - 1)
        c = np.clip(col.astype(np.int64), 0, g.cols - 1)
        labels[hit] = tscene.terrain.labels[r, c]
        if tscene.skirt is not None:
            labels[hit] = np.where(_on_skirt(tscene, p_scene[hit]), SKIRT_LABEL, labels[hit])
    miss = ~hit
    rng[miss] = np.nan
    incidence[miss] = np.nan
    p_scene[miss] = np.nan
    n[miss] = np.nan
    shadow &= hit
    fraction = None
    if tscene.sun is not None and tscene.sun.disc:
        fraction = visible_fraction(tscene, p_scene, n, hit).reshape(h, w)
    return GroundTruth(range_m=rng.reshape(h, w), position_m=p_scene.reshape(h, w, 3),
                       normal=n.reshape(h, w, 3), incidence_deg=incidence.reshape(h, w),
                       shadow=shadow.reshape(h, w), label=labels.reshape(h, w),
                       valid=hit.reshape(h, w), shadow_fraction=fraction)


def _on_skirt(tscene: TerrainScene, points_scene: np.ndarray) -> np.ndarray:
    """True where a hit point lies outside the window mesh's extent (its first to last
    cell centre, to a thousandth of a cell): on the skirt or its seam."""
    g, off = tscene.terrain.grid, tscene.frame
    row, col = g.fractional_rc_of(points_scene[:, 0] + off.offset_x_m,
                                  points_scene[:, 1] + off.offset_y_m)
    tol = 1e-3
    return ((col < -tol) | (col > g.cols - 1 + tol) | (row < -tol)
            | (row > g.rows - 1 + tol))


def _trace_numpy(tscene: TerrainScene, camera: CameraModel, pose: Pose):
    """Ground-truth rays through the numpy interface of :class:`TerrainScene`."""
    d = pixel_directions(camera, pose).reshape(-1, 3)
    origins = np.broadcast_to(pose.position, d.shape)
    hit, _, p_world, n = tscene.ray_intersect(origins, d)
    p_scene = tscene.frame.to_scene(p_world)
    rng = np.linalg.norm(p_world - pose.position, axis=-1)
    n64 = n.astype(np.float64)
    # Terrain normals face up; orient toward the viewer in case a ray meets an underside.
    flip = np.einsum("ij,ij->i", n64, d) > 0
    n64[flip] *= -1.0
    shadow = np.zeros(hit.shape, bool)
    incidence = np.full(hit.shape, np.nan)
    if tscene.sun is not None:
        s = tscene.sun.direction
        cos_i = n64 @ s
        incidence = np.degrees(np.arccos(np.clip(cos_i, -1.0, 1.0)))
        facing = hit & (cos_i > 0)
        idx = np.flatnonzero(facing)
        if idx.size:
            o = p_world[idx] + n64[idx] * shadow_offset_m(p_scene[idx])[:, None]
            shadow[idx] = tscene.ray_test(o, np.broadcast_to(s, o.shape))
        shadow |= hit & ~facing  # attached shadow: the surface turns away from the sun
    return (hit, rng.astype(np.float32), p_scene.astype(np.float32), n64.astype(np.float32),
            incidence.astype(np.float32), shadow)


def _trace_jit(tscene: TerrainScene, camera: CameraModel, pose: Pose):
    """Ground-truth rays and their shading in one fused drjit kernel (float32)."""
    import drjit as dr

    mi = mitsuba()
    w, h = camera.width_px, camera.height_px
    rot = pose.rotation()

    # opaque: pose and sun are kernel inputs, not literals, so a new pose reuses the kernel
    def vec(v, cls):
        return cls(*(dr.opaque(mi.Float, float(x)) for x in v))

    t = dr.opaque(mi.Float, camera.tan_half_fov_x)
    idx = dr.arange(mi.UInt32, w * h)
    col = mi.Float(idx % w)
    row = mi.Float(idx // w)
    tan_r = (2.0 * (col + 0.5) / w - 1.0) * t
    tan_u = (1.0 - 2.0 * (row + 0.5) / h) * (t * (h / w))
    right, up, bore = (vec(rot[:, i], mi.Vector3f) for i in range(3))
    d = dr.normalize(tan_r * right + tan_u * up + bore)
    o = vec(tscene.frame.to_scene(pose.position), mi.Point3f)
    si = tscene.scene.ray_intersect(mi.Ray3f(o, d), ray_flags=mi.RayFlags.Minimal,
                                    coherent=True)
    hit = si.is_valid()
    p = o + si.t * d
    n = dr.select(dr.dot(si.n, d) > 0, -si.n, si.n)  # face the viewer, as in _trace_numpy
    if tscene.sun is not None:
        s = vec(tscene.sun.direction, mi.Vector3f)
        cos_i = dr.dot(n, s)
        facing = hit & (cos_i > 0)
        eps = 1e-3 + 4e-7 * dr.max(dr.abs(p))
        occluded = tscene.scene.ray_test(mi.Ray3f(p + n * eps, s), facing)
        shadow = hit & (~facing | occluded)
        incidence = dr.acos(dr.clip(cos_i, -1.0, 1.0)) * (180.0 / np.pi)
    else:
        shadow = mi.Bool(False) & hit
        incidence = dr.full(mi.Float, np.nan, w * h)
    dr.eval(hit, si.t, p, n, shadow, incidence)
    return (np.array(hit, dtype=bool), np.array(si.t, dtype=np.float32),
            np.ascontiguousarray(np.array(p, dtype=np.float32).T),
            np.ascontiguousarray(np.array(n, dtype=np.float32).T),
            np.array(incidence, dtype=np.float32), np.array(shadow, dtype=bool))


def visible_counts(tscene: TerrainScene, origins_scene: np.ndarray, normals: np.ndarray,
                   directions: np.ndarray, active: np.ndarray) -> np.ndarray:
    """How many of ``directions`` each point sees (above its surface and unoccluded).

    Parameters
    ----------
    tscene : TerrainScene
    origins_scene : ndarray, shape (N, 3)
        Points in the scene frame, already offset off the surface.
    normals : ndarray, shape (N, 3)
        Surface normals facing the viewer.
    directions : ndarray, shape (K, 3)
        Unit vectors toward the sun disc.
    active : ndarray of bool, shape (N,)
        Points to trace (others count 0).

    Returns
    -------
    ndarray of int32, shape (N,)
    """
    mi = mitsuba()
    n_pts = origins_scene.shape[0]
    if n_pts == 0:
        return np.zeros(0, np.int32)
    dirs = np.asarray(directions, np.float64)
    above = (np.asarray(normals, np.float64) @ dirs.T) > 0  # (N, K)
    if not is_jit_variant():
        counts = np.zeros(n_pts, np.int32)
        world = tscene.frame.to_world(origins_scene)
        for k in range(dirs.shape[0]):
            idx = np.flatnonzero(active & above[:, k])
            if idx.size:
                occ = tscene.ray_test(world[idx], np.broadcast_to(dirs[k], (idx.size, 3)))
                counts[idx] += (~occ).astype(np.int32)
        return counts
    import drjit as dr

    o32 = np.ascontiguousarray(origins_scene.T, np.float32)
    n32 = np.ascontiguousarray(np.asarray(normals).T, np.float32)
    d32 = np.ascontiguousarray(dirs.T, np.float32)
    o = mi.Point3f(*(mi.Float(o32[i]) for i in range(3)))
    nrm = mi.Vector3f(*(mi.Float(n32[i]) for i in range(3)))
    dvec = mi.Vector3f(*(mi.Float(d32[i]) for i in range(3)))
    act = mi.Bool(np.asarray(active, bool))
    scene = tscene.scene
    n_dirs = dirs.shape[0]

    def cond(k, count):
        return k < n_dirs

    def body(k, count):
        d = dr.gather(mi.Vector3f, dvec, k)
        up = act & (dr.dot(nrm, d) > 0)
        occ = scene.ray_test(mi.Ray3f(o, d), up)
        count += dr.select(up & ~occ, 1, 0)
        return k + 1, count

    _, count = dr.while_loop((mi.UInt32(0), dr.zeros(mi.Int32, n_pts)), cond, body)
    return np.array(count, dtype=np.int32)


def visible_fraction(tscene: TerrainScene, points_scene: np.ndarray, normals: np.ndarray,
                     hit: np.ndarray, n: int = TRUTH_DISC_SAMPLES) -> np.ndarray:
    """Share of the solar disc visible from each hit point: 1 fully lit, 0 in the umbra.

    This is the frame's ``shadow_fraction`` channel (the issue's definition: the share of
    the disc visible from the hit point); NaN where there is no hit point.

    Parameters
    ----------
    tscene : TerrainScene
        Built with a sun.
    points_scene : ndarray, shape (N, 3)
        Hit points, scene frame (float32 is fine).
    normals : ndarray, shape (N, 3)
        Unit normals facing the viewer.
    hit : ndarray of bool, shape (N,)
        Points that exist.
    n : int
        Disc directions traced where the probes disagree (default
        :data:`TRUTH_DISC_SAMPLES`).

    Returns
    -------
    ndarray, shape (N,), float32
    """
    if tscene.sun is None:
        raise InputError("sun", "the scene has no sun")
    p = np.nan_to_num(np.asarray(points_scene, np.float64))
    nrm = np.nan_to_num(np.asarray(normals, np.float64))
    hit = np.asarray(hit, bool)
    o = p + nrm * shadow_offset_m(p)[:, None]
    probes = probe_directions(tscene.sun)
    seen = visible_counts(tscene, o, nrm, probes, hit)
    frac = np.where(seen == probes.shape[0], 1.0, 0.0)
    mixed = np.flatnonzero(hit & (seen > 0) & (seen < probes.shape[0]))
    if mixed.size:
        disc = disc_directions(tscene.sun, n)
        seen_disc = visible_counts(tscene, o[mixed], nrm[mixed], disc,
                                   np.ones(mixed.size, bool))
        frac[mixed] = seen_disc / float(n)
    frac[~hit] = np.nan
    return frac.astype(np.float32)
