"""The Mitsuba scene of a terrain: mesh, sun, optional sky and surface BSDF.

World and scene frames are as in :mod:`landsight.scenes.grid` and :mod:`landsight.renderers.mesh`
(scene = world - ``frame.offset``). The sun is a ``directional`` emitter whose
``direction`` is minus the unit vector toward the sun (:attr:`landsight.scenes.sun.Sun.direction`),
with ``irradiance`` = the sun's irradiance in W/m^2 (so a horizontal Lambertian plane of
albedo ``a`` has radiance ``a E sin(el) / pi``); a disc sun (``Sun.disc``) is
:data:`landsight.renderers.sun_disc.DISC_SAMPLES` directional emitters ``sun_000``... over the disc,
each with ``E / N`` (:mod:`landsight.renderers.sun_disc`). The sky term is a ``constant``
environment of radiance ``sky_fraction E / pi`` (irradiance ``sky_fraction E`` on an
unobstructed horizontal plane). The surface BSDF is chosen by name through
:mod:`landsight.renderers.reflectance`; an albedo map rides on the mesh as a vertex attribute.
The mesh's shading normals are ``surface.normals`` (:mod:`landsight.renderers.mesh`).

Rays for ground truth (camera pixels, lidar beams, shadow rays) are traced with
:meth:`TerrainScene.ray_intersect` and :meth:`TerrainScene.ray_test`, which take and
return world-frame numpy arrays and do the scene-frame shift in float64.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from landsight.core.errors import InputError
from landsight.renderers.backend import is_jit_variant, mitsuba
from landsight.renderers.mesh import MeshFrame, terrain_mesh
from landsight.renderers.reflectance import bsdf_dict
from landsight.renderers.sun_disc import disc_directions, emitter_dicts
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain

if TYPE_CHECKING:  # for annotations only
    import mitsuba as mi


def sun_emitter_dict(sun: Sun) -> dict:
    """The point sun: one ``directional`` emitter (see :mod:`landsight.renderers.sun_disc` for the
    disc)."""
    mi = mitsuba()
    d = -sun.direction
    return {"type": "directional", "direction": mi.ScalarVector3f(*map(float, d)),
            "irradiance": {"type": "rgb", "value": float(sun.irradiance_w_m2)}}


@dataclass
class TerrainScene:
    """A built Mitsuba scene of a terrain, with what is needed to use it.

    Attributes
    ----------
    scene : mitsuba.Scene
    terrain : Terrain
    frame : MeshFrame
        Scene-frame offset (world = scene + offset).
    sun : Sun or None
    surface : Surface
    skirt : Terrain or None
        A large DEM's low-resolution far field around ``terrain`` (its own mesh,
        :mod:`landsight.renderers.skirt`): rendered and traced, never ground truth.
    """

    scene: mi.Scene
    terrain: Terrain
    frame: MeshFrame
    sun: Sun | None
    surface: Surface
    robust: bool = True
    extra: dict = field(default_factory=dict)
    skirt: Terrain | None = None

    def set_sun(self, sun: Sun) -> None:
        """Move the sun without rebuilding the scene (much faster than a reload).

        A disc sun moves all of its emitters; switching between a point and a disc sun
        (``Sun.disc``) or changing the disc's size needs a rebuild.
        """
        if self.sun is None:
            raise InputError("sun", "scene was built without a sun; rebuild with one")
        if sun.disc != self.sun.disc or (
                sun.disc and sun.angular_diameter_deg != self.sun.angular_diameter_deg):
            raise InputError("sun", "a point sun and a disc sun (or discs of different "
                                    "size) need different scenes; rebuild with build_scene")
        mi = mitsuba()
        params = mi.traverse(self.scene)
        if sun.disc:
            keys = sorted(k for k in params.keys()
                          if k.startswith("sun_") and k.endswith("to_world"))
            dirs = disc_directions(sun, len(keys))
        else:
            keys = [next(k for k in params.keys() if k.endswith("to_world") and "sun" in k)]
            dirs = sun.direction[None, :]
        for key, s in zip(keys, dirs, strict=True):
            d = -s
            up = [0.0, 0.0, 1.0] if abs(d[2]) < 0.999 else [0.0, 1.0, 0.0]
            params[key] = mi.ScalarTransform4f().look_at(origin=[0, 0, 0],
                                                         target=list(map(float, d)), up=up)
        for irr in (k for k in params.keys() if k.startswith("sun") and "irradiance" in k):
            params[irr] = type(params[irr])(float(sun.irradiance_w_m2) / len(keys))
        sky = next((k for k in params.keys() if k.startswith("sky.") and "radiance" in k), None)
        if sky is not None:
            params[sky] = type(params[sky])(float(sun.sky_fraction * sun.irradiance_w_m2 / np.pi))
        elif sun.sky_fraction > 0:
            raise InputError("sky_fraction", "scene was built without a sky; rebuild with one")
        params.update()
        self.sun = sun

    def ray_intersect(self, origins_world: np.ndarray, directions: np.ndarray):
        """Intersect world-frame rays; returns ``(hit, t, points_world, normals)`` as numpy.

        Parameters
        ----------
        origins_world : ndarray, shape (N, 3)
        directions : ndarray, shape (N, 3), unit vectors

        Returns
        -------
        hit : bool (N,); t : float64 (N,) (inf where no hit);
        points_world : float64 (N, 3); normals : float32 (N, 3) (geometric, unit)
        """
        mi = mitsuba()
        o = self.frame.to_scene(origins_world)
        d = np.asarray(directions, dtype=np.float64)
        if o.shape[0] == 0:
            return (np.zeros(0, bool), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3), np.float32))
        if is_jit_variant():
            import drjit as dr

            si = self.scene.ray_intersect(_jit_rays(mi, o, d), ray_flags=mi.RayFlags.Minimal,
                                          coherent=False)
            valid = si.is_valid()
            dr.eval(valid, si.t, si.n)  # one kernel; separate reads would re-trace the rays
            hit = np.asarray(valid, dtype=bool)
            t = np.asarray(si.t, dtype=np.float64)
            n = np.asarray(si.n, dtype=np.float32).T.reshape(-1, 3)
        else:  # scalar variants trace one ray per call
            hit, t, n = _scalar_intersect(mi, self.scene, o, d)
        t = np.where(hit, t, np.inf)
        p = o + np.where(hit[:, None], t[:, None], 0.0) * d
        return hit, t, self.frame.to_world(p), n

    def ray_test(self, origins_world: np.ndarray, directions: np.ndarray,
                 max_distance_m: float | None = None) -> np.ndarray:
        """Occlusion test of world-frame rays (shadow rays): True where something is hit.

        Parameters
        ----------
        origins_world : ndarray, shape (N, 3)
            Ray origins, world frame, metres; offset them off the surface yourself.
        directions : ndarray, shape (N, 3), unit vectors
        max_distance_m : float, optional
            Only hits closer than this count (default: unbounded, e.g. toward the sun).

        Returns
        -------
        ndarray of bool, shape (N,)
        """
        mi = mitsuba()
        o = self.frame.to_scene(origins_world)
        d = np.asarray(directions, dtype=np.float64)
        if o.shape[0] == 0:
            return np.zeros(0, bool)
        if not is_jit_variant():
            return _scalar_test(mi, self.scene, o, d, max_distance_m)
        ray = _jit_rays(mi, o, d)
        if max_distance_m is not None:
            ray.maxt = float(max_distance_m)
        return np.asarray(self.scene.ray_test(ray), dtype=bool)


def _jit_rays(mi, o: np.ndarray, d: np.ndarray):
    """A wide ``Ray3f`` from (N, 3) scene-frame origins and directions."""
    o32 = np.ascontiguousarray(o.T, dtype=np.float32)
    d32 = np.ascontiguousarray(d.T, dtype=np.float32)
    return mi.Ray3f(mi.Point3f(o32[0], o32[1], o32[2]), mi.Vector3f(d32[0], d32[1], d32[2]))


def _scalar_intersect(mi, scene, o: np.ndarray, d: np.ndarray):
    """``ray_intersect`` of scalar variants: a loop (about 2 us per ray)."""
    n_rays = o.shape[0]
    hit = np.zeros(n_rays, bool)
    t = np.full(n_rays, np.inf)
    n = np.zeros((n_rays, 3), np.float32)
    for i, (oi, di) in enumerate(zip(o.astype(np.float32).tolist(),
                                     d.astype(np.float32).tolist(), strict=True)):
        si = scene.ray_intersect(mi.Ray3f(mi.Point3f(*oi), mi.Vector3f(*di)),
                                 ray_flags=mi.RayFlags.Minimal,
                                          coherent=False)
        if si.is_valid():
            hit[i] = True
            t[i] = si.t
            n[i] = (si.n[0], si.n[1], si.n[2])
    return hit, t, n


def _scalar_test(mi, scene, o: np.ndarray, d: np.ndarray, max_distance_m: float | None):
    """``ray_test`` of scalar variants: a loop."""
    out = np.zeros(o.shape[0], bool)
    for i, (oi, di) in enumerate(zip(o.astype(np.float32).tolist(),
                                     d.astype(np.float32).tolist(), strict=True)):
        ray = mi.Ray3f(mi.Point3f(*oi), mi.Vector3f(*di))
        if max_distance_m is not None:
            ray.maxt = float(max_distance_m)
        out[i] = bool(scene.ray_test(ray))
    return out


def build_scene(terrain: Terrain, sun: Sun | None = None, surface: Surface | None = None,
                robust: bool = True, frame: MeshFrame | None = None,
                skirt: Terrain | None = None) -> TerrainScene:
    """Build the Mitsuba scene of ``terrain``.

    Parameters
    ----------
    terrain : Terrain
    sun : Sun, optional
        Without a sun the scene serves geometry only (lidar, radar).
    surface : Surface, optional
        Reflectance; default Lambertian albedo 0.25.
    robust : bool
        Embree robust intersections (closes the ~7 ppm of rays that slip through
        shared triangle edges; about 25-30 % slower). On by default: range and
        ground truth must never miss.
    frame : MeshFrame, optional
        Scene frame; default :meth:`MeshFrame.for_terrain`.
    skirt : Terrain, optional
        The far field of a large DEM's window (:mod:`landsight.scenes.dem_window`),
        meshed around ``terrain`` by :func:`landsight.renderers.skirt.skirt_mesh` with
        the surface's model at a constant albedo (an albedo map's mean).

    Returns
    -------
    TerrainScene
    """
    mi = mitsuba()
    surface = surface or Surface()
    frame = frame or MeshFrame.for_terrain(terrain)
    if surface.albedo_map is not None:
        terrain.grid.check_array(surface.albedo_map, "albedo_map")
    bsdf = mi.load_dict(bsdf_dict(surface))
    mesh = terrain_mesh(terrain, frame, bsdf=bsdf, vertex_albedo=surface.albedo_map,
                        normals=surface.normals)
    desc = {"type": "scene", "terrain": mesh}
    if skirt is not None:
        from dataclasses import replace

        from landsight.renderers.skirt import skirt_mesh

        plain = surface if surface.albedo_map is None else replace(
            surface, albedo=float(np.mean(surface.albedo_map)), albedo_map=None)
        far = skirt_mesh(terrain, skirt, frame, bsdf=bsdf if plain is surface
                         else mi.load_dict(bsdf_dict(plain)))
        if far is not None:
            desc["skirt"] = far
        else:
            skirt = None
    if robust:
        desc["embree_use_robust_intersections"] = True
    if sun is not None:
        if sun.disc:
            desc.update(emitter_dicts(sun))
        else:
            desc["sun"] = sun_emitter_dict(sun)
        if sun.sky_fraction > 0:
            desc["sky"] = {"type": "constant", "radiance": {
                "type": "rgb", "value": float(sun.sky_fraction * sun.irradiance_w_m2 / np.pi)}}
    scene = mi.load_dict(desc)
    ts = TerrainScene(scene=scene, terrain=terrain, frame=frame, sun=sun, surface=surface,
                      robust=robust, skirt=skirt)
    if sun is not None:
        # the emitters' frames as set_sun sets them: a scene built under this sun and one
        # moved here from another sun render the same pixels (a resumed study matches)
        ts.set_sun(sun)
    return ts
