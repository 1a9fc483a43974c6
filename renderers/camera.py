"""The landing camera: a pinhole with a full pose, rendered by Mitsuba, plus ground truth.

Implements the camera sensor of Howard & Seraji (2004), section II-C (the image whose
local intensity variation feeds the camera T-hazard map, docs/method.md section 4), as a
physically based frame:

* Intrinsics (:class:`CameraModel`): square pixels, full field of view
  ``fov_x = width * ifov`` (default 1.25 mrad/pixel and 1024 x 1024 pixels, i.e.
  73.3 deg - defaults of this project, not the paper's), pinhole projection.
* Pose (:class:`landsight.scenes.pose.Pose`): image row 0 is the sensor "up" direction, columns
  run toward sensor "right"; nadir with north up by default.
* Pixel centre ``(row, col)`` looks along
  ``right * tan_r + up * tan_u + boresight`` with
  ``tan_r = (2 (col + 0.5) / W - 1) tan(fov_x / 2)`` and
  ``tan_u = (1 - 2 (row + 0.5) / H) tan(fov_x / 2) H / W`` - exactly the centre rays of
  Mitsuba's ``perspective`` sensor built by :func:`mitsuba_sensor` (checked in the tests
  against ``sensor.sample_ray``).
* Radiance: ``mi.render`` with the ``direct`` integrator by default (``path`` with a
  ``max_depth`` on request), a box pixel filter (a pixel integrates its own footprint).
* Ground truth: one ray per pixel centre through :meth:`TerrainScene.ray_intersect`
  (robust intersections, not Mitsuba AOVs - the AOV ``depth`` is not the range), and a
  shadow ray from each hit point toward the sun (:meth:`TerrainScene.ray_test`); with a
  disc sun also the share of the disc each hit point sees (:mod:`landsight.renderers.sun_disc`).
* Sensor chain (:func:`sensor_dn`): band radiance -> PSF (:mod:`landsight.renderers.optics`) ->
  exposure, fixed or auto (:mod:`landsight.renderers.exposure`) -> jitter blur over that exposure
  -> expected signal -> detector noise (:mod:`landsight.renderers.noise`) -> ADC. Auto-exposure
  meters the PSF-blurred image before the jitter blur (the jitter length depends on the
  exposure; blur barely moves a high percentile). Without noise, optics and auto-exposure
  the DN are exactly :func:`landsight.renderers.sensor_model.radiance_to_dn` of the radiance.

Determinism: the same scene, spp and seed give the same pixels. With one drjit thread
renders are bit-identical across runs and processes; with two or more threads about
1 % of the pixels may differ by one float32 ulp (parallel accumulation order, see
docs/rendering.md), so compare multi-threaded renders with a tolerance. The ground-truth
channels do not depend on the thread count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.renderers.backend import current_variant, is_jit_variant, mitsuba
from landsight.renderers.exposure import ExposureControl, exposed_sensor
from landsight.renderers.frame import NO_LABEL, CameraFrame
from landsight.renderers.noise import NoiseModel, noisy_dn
from landsight.renderers.optics import Optics, apply_jitter, apply_psf
from landsight.renderers.scene import TerrainScene
from landsight.renderers.sensor_model import SensorModel, band_radiance, expected_signal_dn
from landsight.scenes.pose import Pose

#: Default instantaneous field of view, mrad per pixel (project default).
DEFAULT_IFOV_MRAD = 1.25
#: Default image size, pixels.
DEFAULT_SIZE_PX = 1024
#: Integrators that may be asked for by name.
INTEGRATORS = ("direct", "path")
#: Valid ranges, inclusive, of the image side (px), samples per pixel and path length:
#: the study config and the CLI read them from here.
RESOLUTION_PX_RANGE = (1, 16384)
SPP_RANGE = (1, 65536)
MAX_DEPTH_RANGE = (1, 64)


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics with square pixels.

    Parameters
    ----------
    width_px, height_px : int
        Image size in pixels, each in :data:`RESOLUTION_PX_RANGE`.
    ifov_mrad : float
        Instantaneous field of view, mrad per pixel; the full horizontal field of view
        is ``width_px * ifov_mrad`` (must stay below 180 deg).
    """

    width_px: int = DEFAULT_SIZE_PX
    height_px: int = DEFAULT_SIZE_PX
    ifov_mrad: float = DEFAULT_IFOV_MRAD

    def __post_init__(self) -> None:
        lo, hi = RESOLUTION_PX_RANGE
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if int(v) != v or not lo <= v <= hi:
                raise InputError(name, f"must be an integer in [{lo}, {hi}], got {v!r}")
            object.__setattr__(self, name, int(v))
        require_range("ifov_mrad", self.ifov_mrad, 0.0, None, low_inclusive=False)
        fov = self.width_px * self.ifov_mrad * 1e-3
        if not fov < np.pi:
            raise InputError("ifov_mrad", f"width_px * ifov_mrad must be < pi rad (180 deg), "
                                          f"got {np.degrees(fov):.1f} deg")
        object.__setattr__(self, "ifov_mrad", float(self.ifov_mrad))

    @classmethod
    def from_fov(cls, fov_x_deg: float, width_px: int = DEFAULT_SIZE_PX,
                 height_px: int | None = None) -> CameraModel:
        """Intrinsics from the full horizontal field of view (degrees, in (0, 180))."""
        require_range("fov_deg", fov_x_deg, 0.0, 180.0, low_inclusive=False,
                      high_inclusive=False)
        height_px = width_px if height_px is None else height_px
        return cls(width_px, height_px, np.radians(fov_x_deg) * 1e3 / width_px)

    @property
    def fov_x_deg(self) -> float:
        """Full horizontal field of view, degrees."""
        return float(np.degrees(self.width_px * self.ifov_mrad * 1e-3))

    @property
    def tan_half_fov_x(self) -> float:
        return float(np.tan(0.5 * self.width_px * self.ifov_mrad * 1e-3))

    @property
    def shape(self) -> tuple[int, int]:
        """``(height_px, width_px)``."""
        return (self.height_px, self.width_px)

    def pixel_tangents(self) -> tuple[np.ndarray, np.ndarray]:
        """``(tan_right, tan_up)`` of every pixel centre, each shape (H, W), float64."""
        w, h, t = self.width_px, self.height_px, self.tan_half_fov_x
        tan_r = (2.0 * (np.arange(w) + 0.5) / w - 1.0) * t
        tan_u = (1.0 - 2.0 * (np.arange(h) + 0.5) / h) * t * h / w
        return np.broadcast_to(tan_r[None, :], (h, w)), np.broadcast_to(tan_u[:, None], (h, w))

    def to_dict(self) -> dict:
        return {"width_px": self.width_px, "height_px": self.height_px,
                "ifov_mrad": self.ifov_mrad, "fov_x_deg": self.fov_x_deg}


@dataclass(frozen=True)
class RenderSettings:
    """How the radiance is rendered.

    Parameters
    ----------
    spp : int
        Samples per pixel, >= 1.
    seed : int
        Sampler seed, >= 0; same seed, same pixels (see module docstring).
    integrator : str
        ``"direct"`` (default: direct sun light, plus the sky term if any) or ``"path"``.
    max_depth : int
        Path length limit for ``"path"`` (3 = one bounce of terrain interreflection).
    """

    spp: int = 16
    seed: int = 0
    integrator: str = "direct"
    max_depth: int = 3

    def __post_init__(self) -> None:
        lo, hi = SPP_RANGE
        if int(self.spp) != self.spp or not lo <= self.spp <= hi:
            raise InputError("spp", f"must be an integer in [{lo}, {hi}], got {self.spp!r}")
        if int(self.seed) != self.seed or not 0 <= self.seed < 2**32:
            raise InputError("seed", f"must be an integer in [0, 2**32), got {self.seed!r}")
        if self.integrator not in INTEGRATORS:
            raise InputError("integrator", f"must be one of {', '.join(INTEGRATORS)}, "
                                           f"got {self.integrator!r}")
        lo, hi = MAX_DEPTH_RANGE
        if int(self.max_depth) != self.max_depth or not lo <= self.max_depth <= hi:
            raise InputError("max_depth", f"must be an integer in [{lo}, {hi}], "
                                          f"got {self.max_depth!r}")
        object.__setattr__(self, "spp", int(self.spp))
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "max_depth", int(self.max_depth))

    def to_dict(self) -> dict:
        return {"spp": self.spp, "seed": self.seed, "integrator": self.integrator,
                "max_depth": self.max_depth}


def pixel_directions(camera: CameraModel, pose: Pose) -> np.ndarray:
    """Unit world-frame direction of every pixel centre ray.

    Returns
    -------
    ndarray, shape (H, W, 3), float64
    """
    tan_r, tan_u = camera.pixel_tangents()
    return pose.directions(tan_r, tan_u)


def nadir_altitude_for_footprint(camera: CameraModel, width_m: float, fill: float = 1.0) -> float:
    """Height above flat ground at which a nadir camera's footprint spans ``fill * width_m``.

    The narrower image axis is used, so the whole image lies on the ground when
    ``fill <= 1``.
    """
    require_range("width_m", width_m, 0.0, None, low_inclusive=False)
    require_range("fill", fill, 0.0, None, low_inclusive=False)
    tan_half_min = camera.tan_half_fov_x * min(camera.width_px, camera.height_px) / camera.width_px
    return float(fill * width_m / (2.0 * tan_half_min))


def _clip_range(tscene: TerrainScene, pose: Pose) -> tuple[float, float]:
    """Near and far clip distances that keep the whole terrain in view."""
    g = tscene.terrain.grid
    xmin, ymin, xmax, ymax = g.bounds
    zmin, zmax = tscene.terrain.elevation_range_m()
    corners = np.array([[x, y, z] for x in (xmin, xmax) for y in (ymin, ymax)
                        for z in (zmin, zmax)])
    far = float(np.linalg.norm(corners - pose.position, axis=1).max())
    return 1e-3, 2.0 * far + 1.0


def mitsuba_sensor(camera: CameraModel, pose: Pose, tscene: TerrainScene):
    """The Mitsuba ``perspective`` sensor of ``camera`` at ``pose`` in ``tscene``'s frame.

    Mitsuba's camera looks along local +z with local +x toward image *left* and +y
    toward image up, so ``to_world`` has columns ``(-right, up, boresight, position)``.
    """
    mi = mitsuba()
    rot = pose.rotation()
    m = np.eye(4)
    m[:3, 0] = -rot[:, 0]
    m[:3, 1] = rot[:, 1]
    m[:3, 2] = rot[:, 2]
    m[:3, 3] = tscene.frame.to_scene(pose.position)
    near, far = _clip_range(tscene, pose)
    return mi.load_dict({
        "type": "perspective", "fov": camera.fov_x_deg, "fov_axis": "x",
        "near_clip": near, "far_clip": far, "to_world": mi.ScalarTransform4f(m.tolist()),
        "film": {"type": "hdrfilm", "width": camera.width_px, "height": camera.height_px,
                 "rfilter": {"type": "box"}, "pixel_format": "rgb",
                 "component_format": "float32"},
    })


def integrator_dict(settings: RenderSettings) -> dict:
    if settings.integrator == "path":
        return {"type": "path", "max_depth": settings.max_depth}
    return {"type": "direct"}


def render_radiance(tscene: TerrainScene, camera: CameraModel, pose: Pose,
                    settings: RenderSettings | None = None, sensor=None,
                    integrator=None) -> np.ndarray:
    """Linear RGB radiance image (W m^-2 sr^-1) rendered by Mitsuba.

    Parameters
    ----------
    sensor, integrator : Mitsuba objects, optional
        Reuse already loaded ones (default: built from ``camera``/``pose``/``settings``).

    Returns
    -------
    ndarray, shape (H, W, 3), float32
    """
    mi = mitsuba()
    settings = settings or RenderSettings()
    if tscene.sun is None:
        raise InputError("sun", "the scene has no sun; build it with one to render radiance")
    sensor = sensor if sensor is not None else mitsuba_sensor(camera, pose, tscene)
    integrator = integrator if integrator is not None else mi.load_dict(
        integrator_dict(settings))
    img = mi.render(tscene.scene, sensor=sensor, integrator=integrator, spp=settings.spp,
                    seed=settings.seed)
    return np.array(img, dtype=np.float32).reshape(camera.height_px, camera.width_px, 3)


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
        hit point sees (:func:`landsight.renderers.sun_disc.visible_fraction`), else None.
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
    miss = ~hit
    rng[miss] = np.nan
    incidence[miss] = np.nan
    p_scene[miss] = np.nan
    n[miss] = np.nan
    shadow &= hit
    fraction = None
    if tscene.sun is not None and tscene.sun.disc:
        from landsight.renderers.sun_disc import visible_fraction

        fraction = visible_fraction(tscene, p_scene, n, hit).reshape(h, w)
    return GroundTruth(range_m=rng.reshape(h, w), position_m=p_scene.reshape(h, w, 3),
                       normal=n.reshape(h, w, 3), incidence_deg=incidence.reshape(h, w),
                       shadow=shadow.reshape(h, w), label=labels.reshape(h, w),
                       valid=hit.reshape(h, w), shadow_fraction=fraction)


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


def software_versions() -> dict:
    """Versions of landsight, mitsuba, drjit and numpy."""
    from importlib.metadata import PackageNotFoundError, version

    import drjit as dr
    import mitsuba as mi

    try:
        own = version("landsight")
    except PackageNotFoundError:
        own = "unknown"
    return {"landsight": own, "mitsuba": mi.__version__, "drjit": dr.__version__,
            "numpy": np.__version__}


def sensor_dn(radiance: np.ndarray, camera: CameraModel, sensor: SensorModel,
              valid: np.ndarray | None = None, noise: NoiseModel | None = None,
              exposure: ExposureControl | None = None, optics: Optics | None = None,
              seed: int = 0) -> tuple[np.ndarray, SensorModel]:
    """The sensor chain of the module docstring: DN image and the sensor actually used.

    Parameters
    ----------
    radiance : ndarray, shape (H, W, 3), W m^-2 sr^-1
    camera : CameraModel
        Its IFOV converts the jitter's angular path into pixels.
    sensor : SensorModel
        Gain, ADC and (fixed) exposure.
    valid : ndarray of bool, shape (H, W), optional
        Pixels metered by auto-exposure (default all).
    noise, exposure, optics : optional
        Detector noise, exposure control and optics; None leaves that stage out.
    seed : int
        Seed of the temporal noise.

    Returns
    -------
    dn : ndarray, shape (H, W), ``sensor.dn_dtype``
    used : SensorModel
        ``sensor`` with the exposure that was used.
    """
    band = apply_psf(band_radiance(radiance, sensor.band_weights), optics)
    well = None if noise is None else noise.full_well_dn()
    used = exposed_sensor(band, sensor, exposure, valid, well)
    band = apply_jitter(band, optics, used.exposure_s, camera.ifov_mrad)
    return noisy_dn(expected_signal_dn(band, used), used, noise, seed), used


def render_frame(tscene: TerrainScene, camera: CameraModel, pose: Pose,
                 sensor: SensorModel | None = None,
                 settings: RenderSettings | None = None, *,
                 noise: NoiseModel | None = None, exposure: ExposureControl | None = None,
                 optics: Optics | None = None) -> CameraFrame:
    """Render one camera frame: radiance, DN and ground truth.

    Parameters
    ----------
    tscene : TerrainScene
        Built with a sun (:func:`landsight.renderers.scene.build_scene`); a disc sun adds the
        ``shadow_fraction`` channel.
    camera : CameraModel
    pose : Pose
        Camera centre and attitude, world frame.
    sensor : SensorModel, optional
        DN conversion (default :class:`SensorModel()`).
    settings : RenderSettings, optional
        spp, seed, integrator (default 16 spp, seed 0, ``direct``).
    noise : NoiseModel, optional
        Detector noise, seeded by ``settings.seed`` (default: noise-free).
    exposure : ExposureControl, optional
        Fixed (default) or auto exposure; the exposure used is ``metadata["exposure_s"]``.
    optics : Optics, optional
        PSF and jitter blur (default: none).

    Returns
    -------
    CameraFrame
    """
    import drjit as dr

    sensor = sensor or SensorModel()
    settings = settings or RenderSettings()
    radiance = render_radiance(tscene, camera, pose, settings)
    gt = trace_ground_truth(tscene, camera, pose)
    dn, used = sensor_dn(radiance, camera, sensor, gt.valid, noise, exposure, optics,
                         settings.seed)
    meta = {
        "pose": pose.to_dict(),
        "sun": tscene.sun.to_dict(),
        "camera": camera.to_dict(),
        "sensor": used.to_dict(),
        "exposure_s": used.exposure_s,
        "exposure": (exposure or ExposureControl()).to_dict(),
        "noise": None if noise is None else noise.to_dict(),
        "optics": None if optics is None else optics.to_dict(),
        "render": settings.to_dict(),
        "seed": settings.seed,
        "spp": settings.spp,
        "variant": current_variant(),
        "threads": int(dr.thread_count()),
        "surface": {"reflectance": tscene.surface.reflectance, "albedo": tscene.surface.albedo,
                    "albedo_map": tscene.surface.albedo_map is not None,
                    "params": dict(tscene.surface.params)},
        "robust_intersections": tscene.robust,
        "terrain": tscene.terrain.name,
        "terrain_grid": tscene.terrain.grid.to_dict(),
        "versions": software_versions(),
        "world_frame": "ENU metres (scenes.grid); P channels are scene frame, "
                       "world = P + scene_frame offset",
    }
    return CameraFrame(radiance=radiance, dn=dn, range_m=gt.range_m, position_m=gt.position_m,
                       normal=gt.normal, incidence_deg=gt.incidence_deg, shadow=gt.shadow,
                       label=gt.label, valid=gt.valid, scene_frame=tscene.frame, metadata=meta,
                       shadow_fraction=gt.shadow_fraction)
