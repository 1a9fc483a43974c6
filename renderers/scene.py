"""The Mitsuba scene of a terrain: mesh, sun, optional sky and surface BSDF.

World and scene frames are as in :mod:`scenes.grid` and :mod:`renderers.mesh`
(scene = world - ``frame.offset``). The sun is a ``directional`` emitter whose
``direction`` is minus the unit vector toward the sun (:attr:`scenes.sun.Sun.direction`),
with ``irradiance`` = the sun's irradiance in W/m^2 (so a horizontal Lambertian plane of
albedo ``a`` has radiance ``a E sin(el) / pi``). The sky term is a ``constant``
environment of radiance ``sky_fraction E / pi`` (irradiance ``sky_fraction E`` on an
unobstructed horizontal plane).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from renderers.backend import mitsuba
from renderers.mesh import MeshFrame, terrain_mesh
from scenes.errors import InputError
from scenes.sun import Sun
from scenes.surface import Surface
from scenes.terrain import Terrain


def bsdf_dict(surface: Surface) -> dict:
    """The Mitsuba BSDF description for a :class:`Surface` (chosen by name)."""
    if surface.reflectance == "lambert":
        return {"type": "diffuse", "reflectance": {"type": "rgb", "value": float(surface.albedo)}}
    raise InputError("reflectance", f"model {surface.reflectance!r} is not available yet; "
                                    "use 'lambert'")


def sun_emitter_dict(sun: Sun) -> dict:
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
    """

    scene: object
    terrain: Terrain
    frame: MeshFrame
    sun: Sun | None
    surface: Surface
    robust: bool = True
    extra: dict = field(default_factory=dict)

    def set_sun(self, sun: Sun) -> None:
        """Move the sun without rebuilding the scene (7x faster than a reload)."""
        if self.sun is None:
            raise InputError("sun", "scene was built without a sun; rebuild with one")
        mi = mitsuba()
        params = mi.traverse(self.scene)
        key = next(k for k in params.keys() if k.endswith("to_world") and "sun" in k)
        d = -sun.direction
        up = [0.0, 0.0, 1.0] if abs(d[2]) < 0.999 else [0.0, 1.0, 0.0]
        params[key] = mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=list(map(float, d)),
                                                     up=up)
        irr = next((k for k in params.keys() if "sun" in k and "irradiance" in k), None)
        if irr is not None:
            params[irr] = type(params[irr])(float(sun.irradiance_w_m2))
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
        ray = mi.Ray3f(mi.Point3f(*(o[:, i].astype(np.float32) for i in range(3))),
                       mi.Vector3f(*(d[:, i].astype(np.float32) for i in range(3))))
        si = self.scene.ray_intersect(ray)
        hit = np.asarray(si.is_valid(), dtype=bool)
        t = np.asarray(si.t, dtype=np.float64)
        t = np.where(hit, t, np.inf)
        p = o + np.where(hit[:, None], t[:, None], 0.0) * d
        n = np.stack([np.asarray(si.n[i]) for i in range(3)], axis=-1).astype(np.float32)
        return hit, t, self.frame.to_world(p), n


def build_scene(terrain: Terrain, sun: Sun | None = None, surface: Surface | None = None,
                robust: bool = True, frame: MeshFrame | None = None) -> TerrainScene:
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
    """
    mi = mitsuba()
    surface = surface or Surface()
    frame = frame or MeshFrame.for_terrain(terrain)
    bsdf = mi.load_dict(bsdf_dict(surface))
    mesh = terrain_mesh(terrain, frame, bsdf=bsdf)
    desc = {"type": "scene", "terrain": mesh}
    if robust:
        desc["embree_use_robust_intersections"] = True
    if sun is not None:
        desc["sun"] = sun_emitter_dict(sun)
        if sun.sky_fraction > 0:
            desc["sky"] = {"type": "constant", "radiance": {
                "type": "rgb", "value": float(sun.sky_fraction * sun.irradiance_w_m2 / np.pi)}}
    scene = mi.load_dict(desc)
    return TerrainScene(scene=scene, terrain=terrain, frame=frame, sun=sun, surface=surface,
                        robust=robust)
