"""Beam casting on a :class:`landsight.renderers.scene.TerrainScene`: the shared ray tracing of
lidar and radar.

Every sub-ray of every beam (patterns: :mod:`landsight.renderers.beam_pattern`) is traced
against the terrain and returns a range and a received power; each beam's range is then
reduced from its sub-rays and measured (:mod:`landsight.renderers.range_measurement`).

In JIT variants all ``B * K`` sub-rays are traced in one Dr.Jit kernel: their
directions are computed once per beam pattern in the sensor frame
(:func:`sensor_subray_directions`, kept on the scene) and rotated into the world in the
kernel (nothing of size ``B * K`` is built in numpy per frame), the rays go through
``scene.ray_intersect_preliminary`` (distance and triangle only), the hit's geometric
normal is one gather from a per-triangle normal table built once per scene
(:func:`face_normals`, the same float32 arithmetic as Mitsuba's surface interaction,
which would cost about a quarter of the ray tracing), and incidence, range window,
albedo and power are computed in the same kernel; each beam's return is reduced from its
sub-rays with ``drjit.block_reduce``. :func:`measure_beams` then runs the range
measurement (noise from per-beam PCG32 streams, quantisation, range gate, points) as a
second, per-beam kernel. Pose and model values enter the kernels as opaque parameters,
so new frames reuse the compiled kernels. In scalar variants the same model runs in
numpy over :meth:`landsight.renderers.scene.TerrainScene.ray_intersect` (a per-ray loop:
correct but slow, meant for small scans).

Cost (measured by ``benchmarks/bench_sensors.py``, figures in ``benchmarks/README.md``):
the ray kernel of a lidar scan costs about what ``scene.ray_intersect`` of the same rays
costs with ``t`` and ``n`` evaluated, a little more than the distance-only trace (the
normal gather, power and reductions); the measurement, the product and the gridding add
a small share. The radar's wide bundles cost the tracer far more per ray, so its extra
work hardly shows.

Per sub-ray ``s`` of beam ``b`` (range ``t_s``, incidence angle ``i_s`` between the ray
and the surface normal, albedo ``a_s`` at the hit, profile weight ``w_s`` with
``sum_s w_s = 1``) the received power is the Lambertian range-equation term

    P_s = w_s * a_s * cos(i_s) / t_s**2

(paper-free modelling choice of this project). A sub-ray returns nothing when it misses,
when ``t_s`` is outside the sensor's range window or when ``i_s`` exceeds the grazing
incidence limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.renderers.backend import is_jit_variant, mitsuba
from landsight.renderers.beam_pattern import beam_bases
from landsight.renderers.range_measurement import (
    MeasuredBeams,
    check_range_mode,
    measured_beams,
    measured_beams_jit,
    reduce_subrays,
    reduce_subrays_jit,
)
from landsight.scenes.pose import Pose

#: Largest sub-ray tangent offset (about radians) traced as coherent ray packets.
COHERENT_MAX_SPREAD = 0.01
#: Sub-ray patterns kept per scene by :func:`sensor_subray_directions` (12 bytes a ray).
_SUBRAY_PATTERNS_KEPT = 4
_FACE_NORMALS_KEY = "landsight.renderers.ray_trace.face_normals"
_SUBRAYS_KEY = "landsight.renderers.ray_trace.sensor_subrays"


@dataclass(frozen=True)
class BeamReturns:
    """Per-beam result of :func:`cast_beams` (numpy, shape ``(B,)`` each).

    Attributes
    ----------
    range_m : float64
        Reduced range along the beam (m); not finite where not ``returned``.
    power : float64
        Received power: the sum of ``P_s`` over returning sub-rays (m^-2, relative).
    returned : bool
        At least one sub-ray returned.
    directions : float64, shape (B, 3)
        The unit beam-centre directions as traced (float32 precision), world frame.
    """

    range_m: np.ndarray
    power: np.ndarray
    returned: np.ndarray
    directions: np.ndarray


def face_normals(ts):
    """Unit geometric normals of every triangle of the scene's terrain mesh (cached on ``ts``).

    Computed once per scene exactly as Mitsuba computes a hit's geometric normal
    (``normalize(cross(p1 - p0, p2 - p0))`` of the triangle's float32 vertices), so a beam
    kernel gets its incidence angle from one gather by the hit's primitive index instead
    of Mitsuba's full surface interaction (face indices, three vertices, the barycentric
    position: about a quarter of the ray cost, see ``benchmarks/bench_sensors.py``).
    The table takes 12 bytes per triangle (25 MB for a 1024 x 1024 DEM) and lives in
    ``ts.extra`` as long as the scene does.

    Parameters
    ----------
    ts : TerrainScene
        Built in a JIT variant.

    Returns
    -------
    (nx, ny, nz) : tuple of mitsuba.Float, each of length ``face_count``, or None
        None when the scene is not a single non-empty mesh (callers then use Mitsuba's
        surface interaction).
    """
    mi = mitsuba()
    import drjit as dr

    shapes = ts.scene.shapes()
    if len(shapes) != 1 or not shapes[0].is_mesh() or shapes[0].face_count() == 0:
        return None
    mesh = shapes[0]
    key = (id(mesh), mesh.face_count(), mesh.vertex_count())
    cached = ts.extra.get(_FACE_NORMALS_KEY)
    if cached is not None and cached[0] == key:
        return cached[1]
    f = mesh.face_indices(dr.arange(mi.UInt32, mesh.face_count()))
    p0, p1, p2 = (mesh.vertex_position(f[i]) for i in range(3))
    n = dr.normalize(dr.cross(p1 - p0, p2 - p0))
    normals = (mi.Float(n.x), mi.Float(n.y), mi.Float(n.z))
    dr.eval(*normals)
    ts.extra[_FACE_NORMALS_KEY] = (key, normals)
    return normals


def sensor_subray_directions(ts, tan_right, tan_up, offsets, handedness: float = 1.0):
    """Unit sub-ray directions of a beam pattern in the **sensor** frame, on the device.

    Sub-ray ``s`` of beam ``b`` is ``normalize(d + ox_s u + oy_s v)`` with ``d`` the beam
    direction ``normalize(tan_right, tan_up, 1)``, ``u`` the sensor's right axis made
    perpendicular to it and ``v = handedness * d x u`` (the construction of
    :func:`landsight.renderers.beam_pattern.beam_bases`, which the world frame's rotation
    carries over, its determinant being ``handedness``). A frame's world directions are
    then one rotation per ray, so the ray kernel reads them ready-made instead of building
    each from its beam (a sizeable share of the kernel for a lidar's many sub-rays). Computed
    in float64, stored as float32, and kept on the scene (``ts.extra``, the last few
    patterns) because a sensor model's pattern does not change from frame to frame.

    Returns
    -------
    (sx, sy, sz) : tuple of mitsuba.Float, each of length ``B * K`` (beam-major)
    """
    mi = mitsuba()

    tr = np.ascontiguousarray(tan_right, dtype=np.float64).ravel()
    tu = np.ascontiguousarray(tan_up, dtype=np.float64).ravel()
    off = np.ascontiguousarray(offsets, dtype=np.float64).reshape(-1, 2)
    # found by comparing the pattern itself (a few entries; cheaper than hashing 1 MB)
    cache = ts.extra.setdefault(_SUBRAYS_KEY, [])
    for i, (pattern, dirs) in enumerate(cache):
        p_tr, p_tu, p_off, p_hand = pattern
        if (p_hand == handedness and p_tr.shape == tr.shape and p_off.shape == off.shape
                and np.array_equal(p_off, off) and np.array_equal(p_tr, tr)
                and np.array_equal(p_tu, tu)):
            cache.append(cache.pop(i))  # most recently used last
            return dirs
    d = np.stack([tr, tu, np.ones_like(tr)], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    u = np.array([1.0, 0.0, 0.0]) - d[:, :1] * d
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    v = handedness * np.cross(d, u)
    dirs = (d[:, None, :] + off[None, :, 0, None] * u[:, None, :]
            + off[None, :, 1, None] * v[:, None, :])
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    dirs = dirs.reshape(-1, 3).astype(np.float32)
    out = tuple(mi.Float(np.ascontiguousarray(dirs[:, i])) for i in range(3))
    cache.append(((tr.copy(), tu.copy(), off.copy(), float(handedness)), out))
    del cache[:-_SUBRAY_PATTERNS_KEPT]
    return out


def _albedo_lookup(ts, p_scene, active):
    """Albedo at scene-frame hit points: the surface's map (nearest cell) or its constant."""
    mi = mitsuba()
    import drjit as dr

    surface = ts.surface
    if surface.albedo_map is None:
        return dr.opaque(mi.Float, float(surface.albedo))
    g = ts.terrain.grid
    amap = np.asarray(surface.albedo_map, dtype=np.float32)
    # grid origin in the scene frame (float64 here, float32 in the kernel)
    ox = g.origin_x_m - ts.frame.offset_x_m
    oy = g.origin_y_m - ts.frame.offset_y_m
    col = dr.clip(dr.floor((p_scene.x - ox) / g.cell_size_m), 0, g.cols - 1)
    row = dr.clip(dr.floor((oy - p_scene.y) / g.cell_size_m), 0, g.rows - 1)
    idx = mi.UInt32(row) * g.cols + mi.UInt32(col)
    # masked: a miss has t = inf and no meaningful point
    return dr.gather(mi.Float, mi.Float(amap.ravel()), idx, active)


def _trace_settings(min_range_m: float, max_range_m: float, max_incidence_deg: float,
                    range_mode: str, threshold_rel: float) -> dict:
    """The keyword arguments of a trace, its range mode checked and Mitsuba loaded."""
    check_range_mode(range_mode)
    mitsuba()
    return dict(min_range_m=min_range_m, max_range_m=max_range_m,
                max_incidence_deg=max_incidence_deg, range_mode=range_mode,
                threshold_rel=threshold_rel)


def cast_beams(ts, pose: Pose, tan_right: np.ndarray, tan_up: np.ndarray,
               offsets: np.ndarray, weights: np.ndarray, *, min_range_m: float,
               max_range_m: float, max_incidence_deg: float, range_mode: str,
               threshold_rel: float = 0.1) -> BeamReturns:
    """Trace every sub-ray of every beam in one batch and reduce each beam's return.

    In JIT variants (``llvm_ad_rgb``, ``cuda_ad_rgb``) one Dr.Jit kernel builds the
    sub-ray directions, traces them, fetches each hit's normal (:func:`face_normals`),
    and computes incidence, range window, albedo and power; ``drjit.block_reduce``
    reduces each beam. In scalar variants the same model runs in numpy over
    :meth:`landsight.renderers.scene.TerrainScene.ray_intersect` (a per-ray loop: correct but
    slow, for small scans).

    Parameters
    ----------
    ts : TerrainScene
    pose : Pose
        Sensor pose (world frame).
    tan_right, tan_up : ndarray, any shape with B elements
        Beam centres as tangent offsets from the boresight (:meth:`Pose.directions`).
    offsets : ndarray, shape (K, 2)
        Sub-ray tangent offsets in each beam's basis
        (:func:`landsight.renderers.beam_pattern.subray_pattern`).
    weights : ndarray, shape (K,)
        Sub-ray profile weights, summing to 1.
    min_range_m, max_range_m : float
        Range window (m): sub-rays hitting outside it do not return.
    max_incidence_deg : float
        Grazing limit (deg): sub-rays hitting at a larger incidence angle do not return.
    range_mode : str
        One of :data:`landsight.renderers.range_measurement.RANGE_MODES`.
    threshold_rel : float
        For ``"leading-edge"``: the fraction of the beam's peak sub-ray power a sub-ray
        needs to count.

    Returns
    -------
    BeamReturns
    """
    kwargs = _trace_settings(min_range_m, max_range_m, max_incidence_deg, range_mode,
                             threshold_rel)
    if is_jit_variant():
        return _cast_jit(ts, pose, tan_right, tan_up, offsets, weights, **kwargs)
    return _cast_numpy(ts, pose, tan_right, tan_up, offsets, weights, **kwargs)


def _trace_jit(ts, pose: Pose, tan_right, tan_up, offsets, weights, *, min_range_m: float,
               max_range_m: float, max_incidence_deg: float, range_mode: str,
               threshold_rel: float, use_face_normals: bool = True):
    """The ray kernel of :func:`cast_beams` in Dr.Jit: evaluated per-beam ``(range, power,
    direction)`` arrays (``mitsuba.Float`` range, not finite where nothing returned,
    ``mitsuba.Float`` power, ``mitsuba.Vector3f`` beam directions) and the beam count.

    ``use_face_normals=False`` takes the normals from Mitsuba's surface interaction
    instead: the reference the fast path is tested against.
    """
    mi = mitsuba()
    import drjit as dr

    tr = mi.Float(np.asarray(tan_right, dtype=np.float32).ravel())
    tu = mi.Float(np.asarray(tan_up, dtype=np.float32).ravel())
    n_beams = dr.width(tr)
    k = int(np.shape(weights)[0])
    off = np.asarray(offsets, dtype=np.float32)
    w_s = mi.Float(np.asarray(weights, dtype=np.float32))
    normals = face_normals(ts) if use_face_normals else None
    # narrow bundles (a lidar's) trace fastest as coherent packets, wide ones (a radar's
    # footprint) as single rays (benchmarks/bench_sensors.py measures both)
    coherent = bool(np.max(np.abs(off)) < COHERENT_MAX_SPREAD) if off.size else True
    # per-frame values enter the kernel as opaque parameters, not literals: a new pose or
    # model must not trigger a recompilation of the kernel
    rot = pose.rotation()

    def opaque3(cls, v):
        return cls(*(dr.opaque(mi.Float, float(c)) for c in v))

    right, up, bore = (opaque3(mi.Vector3f, rot[:, i]) for i in range(3))
    t_min = dr.opaque(mi.Float, float(min_range_m))
    t_max = dr.opaque(mi.Float, float(max_range_m))
    cos_lim = dr.opaque(mi.Float, float(np.cos(np.radians(max_incidence_deg))))

    def beam_frame(tan_r, tan_u):
        # the same construction as Pose.directions and beam_bases, in float32
        d = dr.normalize(tan_r * right + tan_u * up + bore)
        u = dr.normalize(right - dr.dot(right, d) * d)
        return d, u, dr.cross(d, u)

    # sub-ray index -> (beam, sub-ray). Beam-major order keeps a packet inside one narrow
    # beam: tracing the same rays sub-ray-major (a packet across 8 beams) measured 3.4
    # times slower. The sensor-frame directions are computed once per pattern; here each
    # is rotated into the world (rot's columns are right, up, boresight).
    idx = dr.arange(mi.UInt32, n_beams * k)
    beam = idx // k
    sub = idx - beam * k
    sx, sy, sz = sensor_subray_directions(ts, tan_right, tan_up, offsets,
                                          float(np.sign(np.linalg.det(rot))))
    d = right * sx + up * sy + bore * sz
    o = opaque3(mi.Point3f, ts.frame.to_scene(pose.position))
    ray = mi.Ray3f(o, d)
    ray.maxt = t_max * (1.0 + 1e-6)
    if normals is None:
        si = ts.scene.ray_intersect(ray, mi.RayFlags.Minimal, coherent)
        hit, t, n = si.is_valid(), si.t, si.n
    else:
        # t and the primitive only; the normal is one gather from the per-face table
        pi = ts.scene.ray_intersect_preliminary(ray, coherent)
        hit, t = pi.is_valid(), pi.t
        n = mi.Vector3f(*(dr.gather(mi.Float, c, pi.prim_index, hit) for c in normals))
    cos_inc = -dr.dot(d, n)
    valid = hit & (t >= t_min) & (t <= t_max) & (cos_inc >= cos_lim) & (cos_inc > 0)
    albedo = _albedo_lookup(ts, o + t * d, hit)
    power = dr.select(valid, dr.gather(mi.Float, w_s, sub) * albedo * cos_inc / (t * t), 0.0)
    r, p_sum = reduce_subrays_jit(valid, t, power, k, beam, range_mode, threshold_rel)
    d_beam = beam_frame(tr, tu)[0]
    dr.eval(r, p_sum, d_beam)
    dr.sync_thread()  # done when it returns: its time is the ray casting's
    return r, p_sum, d_beam, n_beams


def _to_numpy3(v, n: int) -> np.ndarray:
    """A ``Vector3f``/``Point3f`` of width ``n`` as a float64 ``(n, 3)`` array.

    Component by component: converting the vector at once runs a packing kernel whose
    code depends on ``n`` (compiled anew for every beam count). ``(n, 3)`` as a view of
    ``(3, n)`` keeps each component contiguous.
    """
    out = np.empty((3, n))
    for i in range(3):
        out[i] = np.asarray(v[i])
    return out.T


def _cast_jit(ts, pose: Pose, tan_right, tan_up, offsets, weights, *, min_range_m: float,
              max_range_m: float, max_incidence_deg: float, range_mode: str,
              threshold_rel: float, use_face_normals: bool = True) -> BeamReturns:
    """:func:`cast_beams` in one Dr.Jit kernel (``use_face_normals=False``: normals from
    Mitsuba's surface interaction instead, the reference the fast path is tested against)."""
    r, p_sum, d_beam, n_beams = _trace_jit(
        ts, pose, tan_right, tan_up, offsets, weights, min_range_m=min_range_m,
        max_range_m=max_range_m, max_incidence_deg=max_incidence_deg, range_mode=range_mode,
        threshold_rel=threshold_rel, use_face_normals=use_face_normals)
    r_np = np.asarray(r, dtype=np.float64)
    returned = np.isfinite(r_np)
    return BeamReturns(range_m=r_np, power=np.asarray(p_sum, dtype=np.float64),
                       returned=returned, directions=_to_numpy3(d_beam, n_beams))


def _cast_numpy(ts, pose: Pose, tan_right, tan_up, offsets, weights, *, min_range_m: float,
                max_range_m: float, max_incidence_deg: float, range_mode: str,
                threshold_rel: float) -> BeamReturns:
    """:func:`cast_beams` in numpy through :meth:`TerrainScene.ray_intersect` (any variant;
    the scalar variants' path). Same model, same float32 directions as traced."""
    tr = np.asarray(tan_right, dtype=np.float64).ravel()
    tu = np.asarray(tan_up, dtype=np.float64).ravel()
    off = np.asarray(offsets, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    n_beams, k = tr.size, w.size
    db = pose.directions(tr, tu).reshape(n_beams, 3)
    u, v = beam_bases(db, pose)
    d = (db[:, None, :] + off[None, :, 0, None] * u[:, None, :]
         + off[None, :, 1, None] * v[:, None, :])
    d = (d / np.linalg.norm(d, axis=-1, keepdims=True)).reshape(-1, 3)
    d = d.astype(np.float32).astype(np.float64)  # what the float32 tracer sees
    hit, t, p_world, n = ts.ray_intersect(np.broadcast_to(pose.position, d.shape), d)
    cos_inc = -np.sum(d * n, axis=-1)
    with np.errstate(invalid="ignore"):
        valid = (hit & (t >= min_range_m) & (t <= max_range_m)
                 & (cos_inc >= np.cos(np.radians(max_incidence_deg))) & (cos_inc > 0))
    albedo = np.full(t.shape, float(ts.surface.albedo))
    if ts.surface.albedo_map is not None:
        g = ts.terrain.grid
        px, py = p_world[hit, 0], p_world[hit, 1]
        col = np.clip(np.floor((px - g.origin_x_m) / g.cell_size_m), 0, g.cols - 1).astype(int)
        row = np.clip(np.floor((g.origin_y_m - py) / g.cell_size_m), 0, g.rows - 1).astype(int)
        albedo[hit] = np.asarray(ts.surface.albedo_map, dtype=np.float32)[row, col]
    safe_t = np.where(valid, t, 1.0)
    power = np.where(valid, np.tile(w, n_beams) * albedo * cos_inc / (safe_t * safe_t), 0.0)
    r, p_sum = reduce_subrays(np.where(valid, t, np.inf).reshape(n_beams, k),
                              power.reshape(n_beams, k), range_mode, threshold_rel)
    return BeamReturns(range_m=r, power=p_sum, returned=np.isfinite(r),
                       directions=db.astype(np.float32).astype(np.float64))


def measure_beams(ts, pose: Pose, tan_right: np.ndarray, tan_up: np.ndarray,
                  offsets: np.ndarray, weights: np.ndarray, *, min_range_m: float,
                  max_range_m: float, max_incidence_deg: float, range_mode: str,
                  threshold_rel: float, noise_m: float, noise_range_frac: float,
                  resolution_m: float, rng: np.random.Generator) -> MeasuredBeams:
    """:func:`cast_beams` followed by the range measurement.

    In JIT variants the measurement runs as a second, per-beam Dr.Jit kernel on the
    device arrays of the ray kernel
    (:func:`landsight.renderers.range_measurement.measured_beams_jit`), its per-beam noise
    streams seeded by a single 63-bit integer drawn from ``rng``, so a frame is
    reproducible from its seed. In scalar variants
    :func:`landsight.renderers.range_measurement.measure_ranges` draws one numpy normal per
    beam from ``rng``. The two variants' noise draws therefore differ (reproducibility
    holds per variant); the model is the same.

    Parameters
    ----------
    ts, pose, tan_right, tan_up, offsets, weights, min_range_m, max_range_m,
    max_incidence_deg, range_mode, threshold_rel
        As :func:`cast_beams`.
    noise_m, noise_range_frac, resolution_m
        As :func:`landsight.renderers.range_measurement.measure_ranges`.
    rng : numpy Generator

    Returns
    -------
    MeasuredBeams
    """
    kwargs = _trace_settings(min_range_m, max_range_m, max_incidence_deg, range_mode,
                             threshold_rel)
    measurement = dict(noise_m=noise_m, noise_range_frac=noise_range_frac,
                       resolution_m=resolution_m, min_range_m=min_range_m,
                       max_range_m=max_range_m)
    origin = ts.frame.to_scene(pose.position)
    if not is_jit_variant():
        ret = _cast_numpy(ts, pose, tan_right, tan_up, offsets, weights, **kwargs)
        return measured_beams(ret.range_m, ret.returned, ret.power, ret.directions, origin,
                              rng=rng, **measurement)
    r0, p_sum, d_beam, n_beams = _trace_jit(ts, pose, tan_right, tan_up, offsets, weights,
                                            **kwargs)
    return measured_beams_jit(r0, p_sum, d_beam, n_beams, origin,
                              stream_seed=int(rng.integers(0, 2**63 - 1)), **measurement)
