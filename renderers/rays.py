"""Beam casting on a :class:`landsight.renderers.scene.TerrainScene`: the shared core of lidar and
radar.

An active sensor (docs/method.md section 3, the paper's lidar and radar of section II-B and
Table II) is modelled as a set of **beams**, each a bundle of ``K`` **sub-rays** spread
over the beam's angular footprint and weighted by its intensity (or antenna) profile.

In JIT variants all ``B * K`` sub-rays are traced in one Dr.Jit kernel: their
directions are computed once per beam pattern in the sensor frame
(:func:`sensor_subray_directions`, kept on the scene) and rotated into the world in the
kernel (nothing of size ``B * K`` is built in numpy per frame), the rays go through
``scene.ray_intersect_preliminary`` (distance and triangle only), the hit's geometric
normal is one gather from a per-triangle normal table built once per scene
(:func:`face_normals`, the same float32 arithmetic as Mitsuba's surface interaction,
which would cost about a quarter of the ray tracing), and incidence, range window,
albedo and power are computed in the same kernel; each beam's return is reduced from its
sub-rays with ``drjit.block_reduce`` - first and last returns (min / max, exact in any
order) inside the ray kernel, sums from the evaluated powers in a fixed order, so that
scans stay bit-reproducible. :func:`measure_beams` then runs the range measurement (noise
from per-beam PCG32 streams, quantisation, range gate, points) as a second, per-beam
kernel. Pose and model values enter the kernels as opaque parameters, so new frames reuse
the compiled kernels. In scalar variants the same model runs in numpy over
:meth:`landsight.renderers.scene.TerrainScene.ray_intersect` (a per-ray loop: correct but slow,
meant for small scans).

Cost (``benchmarks/bench_sensors.py``, 2 cores): the ray kernel of a 256 x 256 x 16
lidar scan (14 ms) costs about what ``scene.ray_intersect`` of the same rays costs with
``t`` and ``n`` evaluated, 1.24 times the distance-only trace (the normal gather, power
and reductions); the measurement, the product and the gridding of 65 536 beams add about
2.5 ms, 1.1-1.2 times that call in all. The radar's wide bundles cost the tracer far more
per ray, so its extra work hardly shows.

Per sub-ray ``s`` of beam ``b`` (range ``t_s``, incidence angle ``i_s`` between the ray
and the surface normal, albedo ``a_s`` at the hit, profile weight ``w_s`` with
``sum_s w_s = 1``) the received power is the Lambertian range-equation term

    P_s = w_s * a_s * cos(i_s) / t_s**2

(paper-free modelling choice of this project). A sub-ray returns nothing when it misses,
when ``t_s`` is outside the sensor's range window or when ``i_s`` exceeds the grazing
incidence limit. The beam's range is then the first (nearest), last (farthest),
strongest (largest ``P_s``) or power-weighted mean of its returning sub-rays, or - the
radar's leading edge - the nearest sub-ray whose power is at least a threshold times
the beam's peak sub-ray power.

Directions follow :mod:`landsight.scenes.pose`: beam ``(row, col)`` of a pattern has tangent
offsets ``(tan_right, tan_up)`` from the boresight; row 0 is the image top.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.renderers.backend import is_jit_variant, mitsuba
from landsight.scenes.pose import Attitude, Pose

#: Beam reductions understood by :func:`cast_beams`.
REDUCTIONS = ("first", "last", "strongest", "mean", "leading_edge")

_GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


# --- patterns (numpy, small) -------------------------------------------------------------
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
    phi = i * _GOLDEN_ANGLE
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)


def subray_pattern(k: int, half_angle_rad: float, profile) -> tuple[np.ndarray, np.ndarray]:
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


def jittered_pose(pose: Pose, sigma_deg: float, rng: np.random.Generator) -> Pose:
    """The pose with seeded Gaussian attitude noise (per frame) on roll, pitch and yaw.

    ``sigma_deg == 0`` returns ``pose`` unchanged and draws nothing from ``rng``.
    """
    if sigma_deg == 0:
        return pose
    dr_, dp, dy = rng.normal(0.0, sigma_deg, 3)
    a = pose.attitude
    return Pose(pose.x_m, pose.y_m, pose.z_m,
                Attitude(a.roll_deg + float(dr_), a.pitch_deg + float(dp), a.yaw_deg + float(dy)))


# --- model checks ---------------------------------------------------------------------
def check_beam_model(m) -> None:
    """Checks shared by the lidar and radar models (raise InputError naming the field)."""
    for name in ("rows", "cols"):
        v = getattr(m, name)
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= 4096:
            raise InputError(name, f"number of beams must be an integer in [1, 4096], got {v!r}")
    if isinstance(m.subrays, bool) or not isinstance(m.subrays, (int, np.integer)) \
            or not 1 <= m.subrays <= 65536:
        raise InputError("subrays", f"must be an integer in [1, 65536], got {m.subrays!r}")
    for name in ("fov_x_deg", "fov_y_deg"):
        if getattr(m, name) is not None:
            require_range(name, getattr(m, name), 0.0, 170.0, low_inclusive=False)
    for name, fov in zip(("fov_x_deg", "fov_y_deg"), m.field_of_view_deg, strict=True):
        if not fov < 170.0:
            raise InputError(name, f"the default field of view (beams x beam width) is "
                                   f"{fov:g} deg; must be < 170: give the field of view")
    require_range("noise_m", m.noise_m, 0.0, 1e4)
    require_range("noise_range_frac", m.noise_range_frac, 0.0, 1.0)
    require_range("range_resolution_m", m.range_resolution_m, 0.0, 1e4)
    require_range("min_range_m", m.min_range_m, 0.0, 1e7)
    require_range("max_range_m", m.max_range_m, m.min_range_m, 1e7, low_inclusive=False)
    require_range("max_incidence_deg", m.max_incidence_deg, 0.0, 90.0, low_inclusive=False)
    require_range("jitter_deg", m.jitter_deg, 0.0, 10.0)

def check_seed(seed) -> int:
    """``seed`` as an int, or InputError unless it is an integer >= 0."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError("seed", f"must be an integer >= 0, got {seed!r}")
    return int(seed)

def model_tangents(model, beam_tangents=None) -> tuple[np.ndarray, np.ndarray, dict]:
    """The beam grid of a sensor model, or a checked custom pattern that replaces it.

    Parameters
    ----------
    model : LidarModel or RadarModel
        Provides ``rows``, ``cols``, ``field_of_view_deg`` and ``to_dict()``.
    beam_tangents : (tan_right, tan_up), optional
        Two 2-D arrays of one shape: a scan pattern overriding the model's rows, cols
        and field of view.

    Returns
    -------
    tan_right, tan_up : ndarray (rows, cols), float64
    settings : dict
        ``model.to_dict()``, with ``pattern`` ("flash" or "custom") and, for a custom
        pattern, its rows and cols and no field of view.
    """
    settings = model.to_dict()
    if beam_tangents is None:
        tr, tu = flash_tangents(model.rows, model.cols, *model.field_of_view_deg)
        settings["pattern"] = "flash"
        return tr, tu, settings
    tr, tu = (np.asarray(a, dtype=np.float64) for a in beam_tangents)
    if tr.ndim != 2 or tr.shape != tu.shape or tr.size == 0:
        raise InputError("beam_tangents", "must be two non-empty 2-D arrays of one shape, got "
                                          f"{tr.shape} and {tu.shape}")
    if not (np.all(np.isfinite(tr)) and np.all(np.isfinite(tu))):
        raise InputError("beam_tangents", "must be finite")
    settings.update(pattern="custom", rows=tr.shape[0], cols=tr.shape[1], fov_x_deg=None,
                    fov_y_deg=None)
    return tr, tu, settings


# --- casting -----------------------------------------------------------------------------
@dataclass(frozen=True)
class BeamReturns:
    """Per-beam result of :func:`cast_beams` (numpy, shape ``(B,)`` each).

    Attributes
    ----------
    range_m : float64
        Reduced range along the beam (m); ``inf`` where not ``returned``.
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


_FACE_NORMALS_KEY = "landsight.renderers.rays.face_normals"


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


_SUBRAYS_KEY = "landsight.renderers.rays.sensor_subrays"
#: Sub-ray patterns kept per scene by :func:`sensor_subray_directions` (12 bytes a ray).
_SUBRAY_PATTERNS_KEPT = 4


def sensor_subray_directions(ts, tan_right, tan_up, offsets, handedness: float = 1.0):
    """Unit sub-ray directions of a beam pattern in the **sensor** frame, on the device.

    Sub-ray ``s`` of beam ``b`` is ``normalize(d + ox_s u + oy_s v)`` with ``d`` the beam
    direction ``normalize(tan_right, tan_up, 1)``, ``u`` the sensor's right axis made
    perpendicular to it and ``v = handedness * d x u`` (the construction of
    :func:`beam_bases`, which the world frame's rotation carries over, its determinant
    being ``handedness``). A frame's world directions are then one rotation per ray, so
    the ray kernel reads them ready-made instead of building each from its beam (about
    2 ms, 15 % of the kernel, for 1 M lidar sub-rays). Computed in float64, stored as
    float32, and kept on the scene (``ts.extra``, the last few patterns) because a sensor
    model's pattern does not change from frame to frame.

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


def _check_reduction(reduction: str) -> None:
    if reduction not in REDUCTIONS:
        raise InputError("reduction", f"must be one of {', '.join(REDUCTIONS)}, got {reduction!r}")


#: Largest sub-ray tangent offset (about radians) traced as coherent ray packets.
COHERENT_MAX_SPREAD = 0.01


def cast_beams(ts, pose: Pose, tan_right: np.ndarray, tan_up: np.ndarray,
               offsets: np.ndarray, weights: np.ndarray, *, min_range_m: float,
               max_range_m: float, max_incidence_deg: float, reduction: str,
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
        Sub-ray tangent offsets in each beam's basis (:func:`subray_pattern`,
        :func:`beam_bases`).
    weights : ndarray, shape (K,)
        Sub-ray profile weights, summing to 1.
    min_range_m, max_range_m : float
        Range window (m): sub-rays hitting outside it do not return.
    max_incidence_deg : float
        Grazing limit (deg): sub-rays hitting at a larger incidence angle do not return.
    reduction : str
        One of :data:`REDUCTIONS`.
    threshold_rel : float
        For ``"leading_edge"``: the fraction of the beam's peak sub-ray power a sub-ray
        needs to count.

    Returns
    -------
    BeamReturns
    """
    _check_reduction(reduction)
    mitsuba()
    kwargs = dict(min_range_m=min_range_m, max_range_m=max_range_m,
                  max_incidence_deg=max_incidence_deg, reduction=reduction,
                  threshold_rel=threshold_rel)
    if is_jit_variant():
        return _cast_jit(ts, pose, tan_right, tan_up, offsets, weights, **kwargs)
    return _cast_numpy(ts, pose, tan_right, tan_up, offsets, weights, **kwargs)


def _trace_jit(ts, pose: Pose, tan_right, tan_up, offsets, weights, *, min_range_m: float,
               max_range_m: float, max_incidence_deg: float, reduction: str,
               threshold_rel: float, use_face_normals: bool = True):
    """The ray kernel of :func:`cast_beams` in Dr.Jit: evaluated per-beam ``(range, power,
    direction)`` arrays (``mitsuba.Float`` range with ``inf`` where nothing returned,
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
    # footprint) as single rays: measured 13.7 vs 16.3 ms for 8 x 8 x 1024 radar sub-rays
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
    t_near = dr.select(valid, t, dr.inf)
    red = dr.ReduceOp
    if reduction in ("first", "last"):
        # min / max are exact in any order, so they reduce inside the ray kernel (atomic
        # scatter, "symbolic"); the power sum is not (float addition is order-dependent),
        # so it reduces from the evaluated powers in a fixed order
        if reduction == "first":
            r = dr.block_reduce(red.Min, t_near, k, mode="symbolic")
        else:
            r = dr.block_reduce(red.Max, dr.select(valid, t, -dr.inf), k, mode="symbolic")
        dr.eval(r, power)  # the one ray-tracing kernel
        p_sum = dr.block_reduce(red.Add, power, k)
    else:
        dr.eval(t_near, power)  # the one ray-tracing kernel
        # everything below reads only these two evaluated arrays (using `valid` or `t`
        # would re-trace the rays): a sub-ray returns <=> t_near is finite; power is 0
        # elsewhere
        returning = dr.isfinite(t_near)
        p_sum = dr.block_reduce(red.Add, power, k)
        if reduction == "mean":
            r = dr.block_reduce(red.Add, power * dr.select(returning, t_near, 0.0), k) / p_sum
        else:
            p_max = dr.block_reduce(red.Max, power, k)
            dr.eval(p_max)
            level = dr.gather(mi.Float, p_max, beam)
            if reduction == "leading_edge":
                level = level * dr.opaque(mi.Float, float(threshold_rel))
            r = dr.block_reduce(red.Min, dr.select(power >= level, t_near, dr.inf), k)
        # no returning sub-ray: nan (mean: 0 / 0) becomes inf, like the other reductions
        r = dr.select(dr.isnan(r), dr.inf, r)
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
              max_range_m: float, max_incidence_deg: float, reduction: str,
              threshold_rel: float, use_face_normals: bool = True) -> BeamReturns:
    """:func:`cast_beams` in one Dr.Jit kernel (``use_face_normals=False``: normals from
    Mitsuba's surface interaction instead, the reference the fast path is tested against)."""
    r, p_sum, d_beam, n_beams = _trace_jit(
        ts, pose, tan_right, tan_up, offsets, weights, min_range_m=min_range_m,
        max_range_m=max_range_m, max_incidence_deg=max_incidence_deg, reduction=reduction,
        threshold_rel=threshold_rel, use_face_normals=use_face_normals)
    r_np = np.asarray(r, dtype=np.float64)
    returned = np.isfinite(r_np)
    return BeamReturns(range_m=r_np, power=np.asarray(p_sum, dtype=np.float64),
                       returned=returned, directions=_to_numpy3(d_beam, n_beams))


def _cast_numpy(ts, pose: Pose, tan_right, tan_up, offsets, weights, *, min_range_m: float,
                max_range_m: float, max_incidence_deg: float, reduction: str,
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
    t_near = np.where(valid, t, np.inf).reshape(n_beams, k)
    power = power.reshape(n_beams, k)
    returning = np.isfinite(t_near)
    p_sum = power.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        if reduction == "first":
            r = t_near.min(axis=1)
        elif reduction == "last":
            r = np.where(returning, t_near, -np.inf).max(axis=1)
        elif reduction == "mean":
            r = (power * np.where(returning, t_near, 0.0)).sum(axis=1) / p_sum
        else:
            level = power.max(axis=1, keepdims=True)
            if reduction == "leading_edge":
                level = level * threshold_rel
            r = np.where(power >= level, t_near, np.inf).min(axis=1)
    returned = np.isfinite(r)
    r = np.where(returned, r, np.inf)
    return BeamReturns(range_m=r, power=p_sum, returned=returned,
                       directions=db.astype(np.float32).astype(np.float64))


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
    """Per-beam result of :func:`measure_beams` (numpy, shape ``(B,)`` unless stated).

    Attributes
    ----------
    range_m : float32
        Measured range along the beam centre (m, noise, quantisation and gate applied);
        0 where not ``valid``.
    valid : bool
        The beam returned and its measured range passed the range gate.
    power : float32
        Received power, as :attr:`BeamReturns.power`; 0 where not ``valid``.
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


def measure_beams(ts, pose: Pose, tan_right: np.ndarray, tan_up: np.ndarray,
                  offsets: np.ndarray, weights: np.ndarray, *, min_range_m: float,
                  max_range_m: float, max_incidence_deg: float, reduction: str,
                  threshold_rel: float, noise_m: float, noise_range_frac: float,
                  resolution_m: float, rng: np.random.Generator) -> MeasuredBeams:
    """:func:`cast_beams` followed by the range measurement (:func:`measure_ranges`).

    In JIT variants the measurement runs as a second, per-beam Dr.Jit kernel on the
    device arrays of the ray kernel: the range noise comes from one PCG32 stream per beam
    (Box-Muller), seeded by a single 63-bit integer drawn from ``rng``, so a beam's noise
    does not depend on which other beams returned and a frame is reproducible from its
    seed. In scalar variants :func:`measure_ranges` draws one numpy normal per beam from
    ``rng``. The two variants' noise draws therefore differ (reproducibility holds per
    variant); the model is the same.

    Parameters
    ----------
    ts, pose, tan_right, tan_up, offsets, weights, min_range_m, max_range_m,
    max_incidence_deg, reduction, threshold_rel
        As :func:`cast_beams`.
    noise_m, noise_range_frac, resolution_m
        As :func:`measure_ranges`.
    rng : numpy Generator

    Returns
    -------
    MeasuredBeams
    """
    _check_reduction(reduction)
    mitsuba()
    kwargs = dict(min_range_m=min_range_m, max_range_m=max_range_m,
                  max_incidence_deg=max_incidence_deg, reduction=reduction,
                  threshold_rel=threshold_rel)
    if not is_jit_variant():
        ret = _cast_numpy(ts, pose, tan_right, tan_up, offsets, weights, **kwargs)
        r, valid = measure_ranges(ret.range_m, ret.returned, noise_m=noise_m,
                                  noise_range_frac=noise_range_frac, resolution_m=resolution_m,
                                  min_range_m=min_range_m, max_range_m=max_range_m, rng=rng)
        o = ts.frame.to_scene(pose.position)
        pts = (o[None, :] + r[:, None] * ret.directions).astype(np.float32)
        pts[~valid] = 0.0
        return MeasuredBeams(range_m=r.astype(np.float32), valid=valid,
                             power=np.where(valid, ret.power, 0.0).astype(np.float32),
                             points_scene_m=pts)
    mi = mitsuba()
    import drjit as dr

    r0, p_sum, d_beam, n_beams = _trace_jit(ts, pose, tan_right, tan_up, offsets, weights,
                                            **kwargs)
    stream_seed = int(rng.integers(0, 2**63 - 1))
    returned = dr.isfinite(r0)
    r0 = dr.select(returned, r0, 0.0)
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
    o = mi.Point3f(*(dr.opaque(mi.Float, float(c)) for c in ts.frame.to_scene(pose.position)))
    p = dr.select(valid, o + r * d_beam, 0.0)
    power = dr.select(valid, p_sum, 0.0)
    dr.eval(r, valid, p, power)
    pts = np.empty((n_beams, 3), dtype=np.float32)
    for i in range(3):
        pts[:, i] = np.asarray(p[i])
    return MeasuredBeams(range_m=np.asarray(r), valid=np.asarray(valid, dtype=bool),
                         power=np.asarray(power), points_scene_m=pts)
