"""The sun as a disc: penumbrae in the rendered image and the shadow fraction as truth.

Howard & Seraji (2004) name shadows misread as rocks as the camera's weakness; the
edge of a real shadow is a penumbra, because the sun is a disc of angular diameter
``d = 0.533 deg / distance_au`` (:attr:`landsight.scenes.sun.Sun.angular_diameter_deg`; 0.35 deg at
Mars). Behind a vertical step of height ``h`` with the sun at elevation ``el`` the
penumbra is ``h (1 / tan(el - d/2) - 1 / tan(el + d/2))`` wide.

Emitter choice. Mitsuba has no disc-at-infinity emitter. The options were (a) an
environment map holding a small bright disc, (b) a Python ``mi.Emitter`` sampling the
disc, (c) several ``directional`` emitters over the disc. (a) needs an equirectangular
map of tens of thousands of pixels per side to resolve a 0.35 deg disc (or it blurs the
disc and the penumbra), and its importance sampling then spends memory and time on a
map that is black but for a few texels. (b) adds the 40x Python cost in scalar variants
and re-implements the emitter interface. (c) is Mitsuba's own, exact radiometry: the
disc is cut into :data:`DISC_SAMPLES` cells of equal solid angle (a sunflower pattern
in ``cos`` of the angular radius, so the disc is uniformly covered and its rim reached
to within ``1 / (2 N)`` of the area), each cell's centre is a directional emitter of
irradiance ``E / N`` and sampling weight ``1 / N``. Mitsuba's direct integrator draws
one emitter per sample, so a sample costs what it costs with one directional sun (the
benchmark measures it), a fully lit or fully shadowed pixel is exactly as noise-free as
before, and the penumbra is resolved in steps of ``1 / N`` (1.6 % at N = 64, below the
noise of a 16-spp frame). Limb darkening is neglected (a uniform disc, project choice).

Ground truth. The ``shadow_fraction`` of a hit point is the share of the solar disc
visible from it (1: fully lit, 0: umbra), measured as the share of equal-solid-angle
disc directions that it sees (a direction below the local surface plane counts as
hidden). Tracing ``N`` rays per pixel would cost ``N`` times the shadow mask, so the
disc is first probed with :data:`PROBE_COUNT` directions: the centre, an inner ring of 8
at 0.55 of the radius and the 8 vertices of the octagon circumscribed about the disc
(just outside it). A straight occluding edge (a horizon, a rock's or a scarp's rim, at
the scale of the disc) that crosses the disc always separates two vertices of a
circumscribed polygon, so such an edge is never missed; where all probes agree the
fraction is 0 or 1, elsewhere :data:`TRUTH_DISC_SAMPLES` disc directions (the same
sunflower pattern, finer than the render's) are traced. Cell centres never reach the
rim: behind a straight edge the measured penumbra is about 1 % narrower than the
geometric one with 1024 directions, and 2-3 % with the render's 64 (measured in the
tests' step geometry). An occluder that hides part of the disc while missing every
probe - one smaller than about a third of the disc, i.e. a 0.5 m rock seen from more
than about 250 m on Mars - is missed: a documented limit of the probing.
"""

from __future__ import annotations

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.sun import Sun

#: Directional emitters that represent the disc in the render, project default.
DISC_SAMPLES = 64
#: Disc directions of the shadow-fraction truth where the probes disagree (finer than the
#: render: only penumbra pixels pay for them), project default.
TRUTH_DISC_SAMPLES = 1024
#: Probe rings as (radius / disc radius, count, phase): 8 inside, and the 8 vertices of
#: the octagon circumscribed about the disc (radius 1 / cos(pi / 8)); plus the centre.
PROBE_RINGS = ((0.55, 8, np.pi / 8), (1.0 / np.cos(np.pi / 8), 8, 0.0))
PROBE_COUNT = 1 + sum(n for _, n, _ in PROBE_RINGS)
_GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


def _basis(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors orthogonal to ``s`` and each other (``u`` horizontal)."""
    up = np.array([0.0, 0.0, 1.0])
    u = np.cross(up, s) if abs(s[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    return u, np.cross(s, u)


def _cone(s: np.ndarray, cos_rho: np.ndarray, phi: np.ndarray) -> np.ndarray:
    u, v = _basis(s)
    sin_rho = np.sqrt(np.maximum(0.0, 1.0 - cos_rho**2))
    d = (cos_rho[:, None] * s[None, :]
         + sin_rho[:, None] * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def disc_directions(sun: Sun, n: int = DISC_SAMPLES) -> np.ndarray:
    """Unit vectors toward the centres of ``n`` equal-solid-angle cells of the disc.

    Returns
    -------
    ndarray, shape (n, 3), float64 (world ENU)
    """
    if int(n) != n or n < 1:
        raise InputError("disc_samples", f"must be an integer >= 1, got {n!r}")
    radius = np.radians(0.5 * sun.angular_diameter_deg)
    k = np.arange(int(n)) + 0.5
    cos_rho = 1.0 - (1.0 - np.cos(radius)) * k / n
    return _cone(sun.direction, cos_rho, k * _GOLDEN_ANGLE)


def probe_directions(sun: Sun) -> np.ndarray:
    """The :data:`PROBE_COUNT` probe directions (centre first), shape (P, 3)."""
    radius = np.radians(0.5 * sun.angular_diameter_deg)
    rho, phi = [0.0], [0.0]
    for frac, count, offset in PROBE_RINGS:
        rho += [frac * radius] * count
        phi += list(offset + 2.0 * np.pi * np.arange(count) / count)
    return _cone(sun.direction, np.cos(np.array(rho)), np.array(phi))


def emitter_dicts(sun: Sun, n: int = DISC_SAMPLES) -> dict[str, dict]:
    """The disc's directional emitters for ``mi.load_dict``, keyed ``sun_000`` ..."""
    from landsight.renderers.backend import mitsuba

    mi = mitsuba()
    out = {}
    for k, d in enumerate(disc_directions(sun, n)):
        out[f"sun_{k:03d}"] = {
            "type": "directional", "direction": mi.ScalarVector3f(*map(float, -d)),
            "irradiance": {"type": "rgb", "value": float(sun.irradiance_w_m2) / n},
            "sampling_weight": 1.0 / n}
    return out


def visible_counts(tscene, origins_scene: np.ndarray, normals: np.ndarray,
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
    from landsight.renderers.backend import is_jit_variant, mitsuba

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


def visible_fraction(tscene, points_scene: np.ndarray, normals: np.ndarray,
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
    from landsight.renderers.camera import shadow_offset_m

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
