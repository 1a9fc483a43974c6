"""One study sample end to end (paper Fig. 1 inside the simulation).

terrain -> Mitsuba scene -> each sensor of the suite images the terrain from the
spacecraft's pose (camera frame, lidar and radar range scans) -> T-hazard maps
(:mod:`landsight.hazard`) -> alignment, certainty, F-hazard and certainty maps, site selection
(:mod:`landsight.fusion`) -> scores against ground truth known from the terrain itself
(:mod:`landsight.studies.metrics`).

Only what the spacecraft would know places and fuses the maps (poses, intrinsics,
its own ranges); ground truth is computed separately and used for scoring only.
Every product is written atomically into the sample folder (see :mod:`landsight.studies.store`).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from landsight.core.errors import InputError
from landsight.core.rng import part_seed, rng_stream
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Pose
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain
from landsight.studies import build
from landsight.studies.config import StudyConfig, TerrainConfig
from landsight.studies.sweep import Sample

if TYPE_CHECKING:  # the renderers and the hazard stack load on first use, not on import
    from landsight.hazard.lander import LanderSpec
    from landsight.hazard.truth import TruthMaps
    from landsight.renderers.scene import TerrainScene

#: A lidar/radar elevation cell spans this many beam spacings on the ground (project default).
CELLS_PER_BEAM_SPACING = 1.0


def sample_seed(study_seed: int, index: int) -> int:
    """A stable 31-bit seed per sample (independent streams for every index)."""
    return int(np.random.SeedSequence([int(study_seed), int(index)]).generate_state(1)[0]
               & 0x7FFFFFFF)


def make_terrain(cfg: TerrainConfig) -> Terrain:
    """The study's terrain: a procedural kind with its seed, or a real DEM."""
    return build.terrain(cfg)


def spacecraft_pose(config: StudyConfig, terrain: Terrain, seed: int) -> Pose:
    """Spacecraft above the terrain's median elevation, with optional attitude jitter."""
    sc = config.spacecraft
    ground_z = float(np.median(terrain.elevation_m[terrain.valid_mask]))
    jitter = np.zeros(3)
    if sc.attitude_jitter_deg > 0:
        jitter = rng_stream(seed, "spacecraft.attitude_jitter").normal(
            0.0, sc.attitude_jitter_deg, 3)
    att = Attitude(sc.roll_deg + jitter[0], sc.pitch_deg + jitter[1], sc.yaw_deg + jitter[2])
    return Pose(sc.x_m, sc.y_m, ground_z + sc.altitude_m, att)


def _rules_ref(name_or_path: str) -> str | Path:
    """A shipped rule base name stays a name; anything with a suffix is a file path."""
    return Path(name_or_path) if name_or_path.endswith(".toml") else name_or_path


def _odd(n: float) -> int:
    k = max(3, int(round(n)))
    return k if k % 2 else k + 1


def _camera(config: StudyConfig, ts, sc_pose: Pose, seed: int, sdir: Path, lander):
    from landsight.fusion.certainty import rule_set_name
    from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput
    from landsight.hazard.thazard import camera_hazard
    from landsight.renderers.camera import render_frame
    from landsight.renderers.frame import write_frame, write_preview_png

    cc = config.sensors.camera
    cam = build.camera(cc)
    mount = build.mount(cc.mount)
    pose = mount.sensor_pose(sc_pose)
    frame = render_frame(ts, cam, pose, sensor=build.sensor(cc),
                         settings=build.render_settings(cc, seed), noise=build.noise(cc),
                         optics=build.optics(cc, seed), exposure=build.exposure(cc))
    write_frame(frame, sdir / "camera.exr", compression=config.output.exr_compression)
    write_preview_png(frame, sdir / "camera.png")
    # eq. 1 window: the lander footprint in pixels at the on-board altitude (nadir GSD)
    gsd_m = config.spacecraft.altitude_m * cam.ifov_mrad * 1e-3
    window_px = _odd((cc.window_m or lander.footprint_m) / gsd_m)
    image_grid = GeoGrid(0.0, 0.0, 1.0, *frame.shape)  # image space until fusion places it
    try:
        hz = camera_hazard(frame.dn, image_grid, unknown=~frame.valid,
                           window_px=window_px, lander=lander, sensor="camera",
                           rule_base=_rules_ref(config.rules.camera),
                           keep_strengths=False)
    except InputError as exc:  # name the study key, not the function's argument
        key = {"window_px": "sensors.camera.window_m", "window_m": "sensors.camera.window_m",
               "intensity": "sensors.camera", "intensity_scale": "sensors.camera"}
        if exc.field in key:
            raise InputError(key[exc.field], exc.message) from None
        raise
    intr = SensorIntrinsics(cam.fov_x_deg, *frame.shape)
    hz = type(hz)(value=hz.value, unknown=hz.unknown, grid=hz.grid, sensor="camera",
                  layers=hz.layers, metadata={**hz.metadata, "frame": "image",
                                              "sensor_pose": pose.to_dict(),
                                              "intrinsics": intr.to_dict()})
    hz.write(sdir / "camera_hazard.exr", compression=config.output.exr_compression)
    inp = SensorMapInput("camera", hz, pose=sc_pose, intrinsics=intr, mount=mount,
                         altitude_m=config.spacecraft.altitude_m,
                         certainty_rules=rule_set_name("camera", config.rules.certainty),
                         frame="image",
                         context={"sun_elevation_deg": config.sun.elevation_deg})
    return inp, frame


def _active(name: str, config: StudyConfig, ts, sc_pose: Pose, seed: int, sdir: Path,
            lander, terrain: Terrain):
    import warnings

    from landsight.fusion.certainty import rule_set_name
    from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput
    from landsight.hazard.elevation_map import elevation_from_scan, write_geotiff
    from landsight.hazard.maps import HazardMap
    from landsight.hazard.thazard import active_sensor_hazard
    from landsight.renderers.scan import write_scan

    if name == "lidar":
        from landsight.renderers.lidar import LidarModel, scan_lidar

        lc = config.sensors.lidar
        model = LidarModel(rows=lc.beams, cols=lc.beams, fov_x_deg=lc.fov_deg,
                           fov_y_deg=lc.fov_deg, divergence_mrad=lc.divergence_mrad,
                           subrays=lc.subrays, return_mode=lc.return_mode, noise_m=lc.noise_m)
        scan_fn, cell_cfg, mount_cfg = scan_lidar, lc.cell_size_m, lc.mount
        rules, beyond_noise = config.rules.lidar, lc.roughness_beyond_noise
    else:
        from landsight.renderers.radar import RadarModel, scan_radar

        rc = config.sensors.radar
        model = RadarModel(rows=rc.beams, cols=rc.beams, beamwidth_deg=rc.beamwidth_deg,
                           subrays=rc.subrays, noise_m=rc.noise_m,
                           range_mode=rc.range_mode.replace("-", "_"))
        scan_fn, cell_cfg, mount_cfg = scan_radar, rc.cell_size_m, rc.mount
        rules, beyond_noise = config.rules.radar, rc.roughness_beyond_noise
    mount = build.mount(mount_cfg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # no-return scans: coverage says it
        scan = scan_fn(ts, sc_pose, model, seed=seed, mount=mount)
    write_scan(sdir / f"{name}.exr", scan, compression=config.output.exr_compression)
    fov_x, _ = model.field_of_view_deg
    spacing_m = (2 * config.spacecraft.altitude_m * math.tan(math.radians(fov_x) / 2)
                 / model.cols)
    cell = cell_cfg or max(terrain.grid.cell_size_m, CELLS_PER_BEAM_SPACING * spacing_m)
    if scan.coverage > 0:
        emap = elevation_from_scan(scan, cell_size_m=cell)
    else:
        # nothing seen: one UNKNOWN cell under the boresight, so that a blind sensor does
        # not stretch the common grid (and dilute coverage) over ground nobody saw
        try:
            cx, cy = scan.pose.ground_intercept(sc_pose.z_m - config.spacecraft.altitude_m)
        except InputError:
            cx, cy = sc_pose.x_m, sc_pose.y_m
        emap = elevation_from_scan(scan, grid=GeoGrid.centered(1, 1, cell, cx, cy))
    write_geotiff(sdir / f"{name}_elevation.tif", emap)
    note = "no return in the range window" if emap.unknown.all() else None
    noise = None
    if beyond_noise:
        from landsight.hazard.noise_roughness import cell_noise_m

        # the sensor's own noise model at its range (vertical ~ range noise near nadir)
        sigma_r = model.noise_m + getattr(model, "noise_range_frac", 0.0) * (
            config.spacecraft.altitude_m)
        noise = cell_noise_m(sigma_r, emap.count)
    if note is None:
        try:
            hz = active_sensor_hazard(emap.elevation_m, emap.unknown, emap.grid, lander,
                                      rule_base=_rules_ref(rules), sensor=name,
                                      keep_strengths=False, noise_m=noise)
        except InputError as exc:
            if exc.field != "window_m":
                raise
            note = f"saw less ground than one plane-fit window ({exc.message})"
    if note is not None:  # the sensor knows nothing here: an all-UNKNOWN map, said so
        hz = HazardMap(np.zeros(emap.grid.shape, np.float32), np.ones(emap.grid.shape, bool),
                       emap.grid, sensor=name, metadata={"note": note})
    hz = type(hz)(value=hz.value, unknown=hz.unknown, grid=hz.grid, sensor=name,
                  layers={**hz.layers, "elevation_m": np.where(emap.unknown, np.nan,
                                                               emap.elevation_m)},
                  metadata={**hz.metadata, "coverage": scan.coverage})
    hz.write(sdir / f"{name}_hazard.exr", compression=config.output.exr_compression)
    intr = SensorIntrinsics(fov_x, model.rows, model.cols)
    return SensorMapInput(name, hz, pose=sc_pose, intrinsics=intr, mount=mount,
                          altitude_m=config.spacecraft.altitude_m,
                          certainty_rules=rule_set_name(name, config.rules.certainty),
                          context={"sun_elevation_deg": config.sun.elevation_deg})


def _labels_on_grid(terrain: Terrain, grid: GeoGrid) -> np.ndarray:
    """Terrain label (scenes.terrain) at each cell centre of ``grid``, as uint32:
    labels >= 0 as they are, nodata and outside the terrain as 2**32 - 1."""
    xs, ys = grid.meshgrid()
    r, c = terrain.grid.rc_of(xs, ys)
    inside = (r >= 0) & (r < terrain.grid.rows) & (c >= 0) & (c < terrain.grid.cols)
    lab = np.full(grid.shape, -1, np.int64)
    lab[inside] = terrain.labels[r[inside], c[inside]]
    return np.where(lab < 0, np.iinfo(np.uint32).max, lab).astype(np.uint32)


def _shadow_on_grid(frame, grid: GeoGrid) -> np.ndarray:
    """Share of the camera's valid pixels in each cell whose hit point is in shadow
    (ground truth from the renderer; NaN where the camera saw nothing)."""
    from landsight.hazard.elevation_map import grid_points

    # world x, y of the valid pixels only, one channel at a time (selecting whole
    # (H, W, 3) rows with the mask costs 15 times more)
    v = frame.valid
    off = frame.scene_frame.offset
    x = frame.position_m[..., 0][v] + off[0]
    y = frame.position_m[..., 1][v] + off[1]
    m = grid_points(x, y, frame.shadow[v].astype(np.float64), grid, reducer="mean")
    return np.where(m.unknown, np.nan, m.elevation_m)


@dataclass(frozen=True, eq=False)
class SampleContext:
    """What every frame of a sample shares: the world and its ground truth."""

    terrain: Terrain
    scene: TerrainScene
    lander: LanderSpec
    truth: TruthMaps


def _step_config(config: StudyConfig, altitude_m: float, x_m: float, y_m: float,
                 target: tuple[float, float]) -> StudyConfig:
    sc = config.spacecraft.model_copy(update={"altitude_m": altitude_m, "x_m": x_m, "y_m": y_m})
    site = config.site.model_copy(update={"target_x_m": target[0], "target_y_m": target[1]})
    return config.model_copy(update={"spacecraft": sc, "site": site})


def run_frame(config: StudyConfig, ctx: SampleContext, seed: int, out: Path) -> dict:
    """One frame: every sensor of the suite images the terrain, maps are fused, a site
    is chosen and everything is scored against the truth. Products go into ``out``.

    Returns
    -------
    dict
        The frame's metrics (per sensor, fused, shadow, site; see the record schema).
    """
    from landsight.core.exr import write_exr
    from landsight.fusion.pipeline import fuse_sensors
    from landsight.fusion.resample import resample_map
    from landsight.fusion.site import NoSiteError, select_site, select_site_paper
    from landsight.hazard.maps import HazardMap
    from landsight.hazard.truth import TRUTH_LAYERS
    from landsight.studies.metrics import cell_metrics, shadow_misclassification, site_truly_safe

    terrain, ts, lander, truth = ctx.terrain, ctx.scene, ctx.lander, ctx.truth
    sc_pose = spacecraft_pose(config, terrain, seed)
    inputs, frame = [], None
    for k, name in enumerate(config.suite):
        if name == "camera":
            inp, frame = _camera(config, ts, sc_pose, seed, out, lander)
        else:
            inp = _active(name, config, ts, sc_pose, part_seed(seed, "suite.sensor", k + 1),
                          out, lander, terrain)
        inputs.append(inp)
    fc = config.fusion
    fused = fuse_sensors(inputs, form=config.rules.fusion_form, placement=fc.placement,
                         methods=fc.resample, cell_size_m=fc.cell_size_m)
    fused.write(out / "fused.exr", compression=config.output.exr_compression)
    fused.to_png(out / "fused.png")

    # --- ground truth on the fused grid: from the terrain itself, for scoring only --------
    g = fused.grid
    t_bin = resample_map(truth.binary, g, "nearest")
    t_grad = resample_map(truth.graded, g, "nearest")
    truth_known = ~t_bin.unknown
    true_safe = truth_known & (t_bin.value > 127.5)
    truth_ch = {"T": t_grad.value, "safe": true_safe.astype(np.float32),
                **{name: t_bin.layers[name] for name in TRUTH_LAYERS[truth.model]},
                "unknown": (~truth_known).astype(np.float32),
                "label": _labels_on_grid(terrain, g)}
    shadow = None
    if frame is not None:
        shadow = _shadow_on_grid(frame, g)
        truth_ch["shadow"] = shadow.astype(np.float32)
    write_exr(out / "truth.exr", truth_ch, {"grid": g.to_dict(), "sensor": "truth",
                                            "truth_model": truth.model,
                                            "lander": lander.to_dict()},
              compression=config.output.exr_compression)

    # --- metrics --------------------------------------------------------------------------
    metrics: dict = {}
    maps: dict[str, HazardMap] = dict(zip(fused.sensors, fused.aligned, strict=True))
    maps["fused"] = fused.hazard
    betas = dict(zip(fused.sensors, fused.betas, strict=True))
    for name, m in maps.items():
        entry = cell_metrics(m.value, m.unknown, true_safe, t_grad.value, truth_known)
        known = ~m.unknown
        b = fused.certainty if name == "fused" else betas[name]
        entry["certainty"] = float(b[known].mean()) if known.any() else float("nan")
        metrics[name] = entry
    if shadow is not None:
        in_shadow = np.nan_to_num(shadow, nan=0.0) >= 0.5
        metrics["shadow"] = {
            name: shadow_misclassification(maps[name].value, maps[name].unknown
                                           | np.isnan(shadow), true_safe, in_shadow)
            for name in ("camera", "fused")}
    site = {"found": False, "meets_threshold": False, "hazard_class": None, "x_m": None,
            "y_m": None, "hazard": None, "certainty": None, "divert_m": None,
            "truly_safe": False, "reason": None}
    sc = config.site
    try:
        if sc.rule == "paper":
            sel = select_site_paper(fused.hazard, fused.certainty, sc.target_x_m,
                                    sc.target_y_m)
        else:
            sel = select_site(fused.hazard, fused.certainty, sc.target_x_m, sc.target_y_m,
                              footprint_m=lander.footprint_m, min_certainty=sc.min_certainty,
                              max_divert_m=sc.max_divert_m, strict=sc.strict)
        site.update(found=True, meets_threshold=sel.meets_threshold,
                    hazard_class=sel.hazard_class, x_m=sel.x_m, y_m=sel.y_m,
                    hazard=sel.hazard, certainty=sel.certainty, divert_m=sel.divert_m,
                    truly_safe=site_truly_safe(truth, sel.x_m, sel.y_m),
                    reason=sel.shortfall)
    except NoSiteError as exc:
        site["reason"] = f"{exc.reason}: {exc.message}"
    metrics["site"] = site
    return metrics


def _step_summary(step: int, t_s: float, config: StudyConfig, metrics: dict) -> dict:
    sc = config.spacecraft
    row = {"step": step, "t_s": t_s, "altitude_m": sc.altitude_m, "x_m": sc.x_m,
           "y_m": sc.y_m, "target_x_m": config.site.target_x_m,
           "target_y_m": config.site.target_y_m}
    for name in (*config.suite, "fused"):
        m = metrics[name]
        row.update({f"{name}.certainty": m["certainty"], f"{name}.coverage": m["coverage"],
                    f"{name}.missed_hazard_rate": m["missed_hazard_rate"],
                    f"{name}.false_alarm_rate": m["false_alarm_rate"]})
    row.update({f"site.{k}": v for k, v in metrics["site"].items() if k != "reason"})
    return row


def steer(position: tuple[float, float], target: tuple[float, float],
          max_step_m: float) -> tuple[float, float]:
    """Move from ``position`` straight toward ``target`` by at most ``max_step_m`` (m)."""
    dx, dy = target[0] - position[0], target[1] - position[1]
    dist = math.hypot(dx, dy)
    if dist <= max_step_m:
        return (float(target[0]), float(target[1]))
    k = max_step_m / dist
    return (position[0] + k * dx, position[1] + k * dy)


def run_descent(config: StudyConfig, ctx: SampleContext, seed: int, sdir: Path) -> dict:
    """A descent (:class:`landsight.studies.config.DescentConfig`): one frame per step, the site
    retargeted as the spacecraft comes down. The final step's products are the sample's;
    with ``save_steps`` every step's go to ``steps/NN/``. Writes ``descent.csv``."""
    import shutil

    import pandas as pd

    from landsight.studies.store import atomic_write_bytes

    d = config.descent
    alts = d.altitudes_m()
    target = (config.site.target_x_m, config.site.target_y_m)
    x, y = config.spacecraft.x_m, config.spacecraft.y_m
    rows = []
    scratch = sdir / ".steps-scratch"
    metrics = {}
    t = 0.0
    for step, alt in enumerate(alts):
        if step:
            dt = (alts[step - 1] - alt) / d.descent_rate_m_s
            t += dt
            x, y = steer((x, y), target, d.max_lateral_speed_m_s * dt)
            x += d.drift_x_m_s * dt
            y += d.drift_y_m_s * dt
        last = step == len(alts) - 1
        cfg = _step_config(config, alt, x, y, target)
        if last:
            out = sdir
        elif d.save_steps:
            out = sdir / "steps" / f"{step:02d}"
        else:
            out = scratch
        out.mkdir(parents=True, exist_ok=True)
        metrics = run_frame(cfg, ctx, part_seed(seed, "descent.step", step), out)
        rows.append(_step_summary(step, t, cfg, metrics))
        if d.retarget and metrics["site"]["found"]:
            target = (metrics["site"]["x_m"], metrics["site"]["y_m"])
    shutil.rmtree(scratch, ignore_errors=True)
    csv = pd.DataFrame(rows).to_csv(index=False)
    atomic_write_bytes(sdir / "descent.csv", csv.encode())
    metrics["descent"] = {"n_steps": len(rows), "final_truly_safe": rows[-1]["site.truly_safe"],
                          "final_divert_m_from_initial_target": (
                              None if not metrics["site"]["found"] else float(np.hypot(
                                  metrics["site"]["x_m"] - config.site.target_x_m,
                                  metrics["site"]["y_m"] - config.site.target_y_m)))}
    return {"metrics": metrics, "descent": rows}


def make_sun(config: StudyConfig) -> Sun:
    sc = config.sun
    return Sun(sc.elevation_deg, sc.azimuth_deg, sc.irradiance_w_m2, sc.sky_fraction,
               distance_au=sc.distance_au, disc=sc.disc)


def _world_key(config: StudyConfig) -> str:
    """Everything the world (terrain, scene, truth) depends on; the sun's direction is
    left out because :meth:`landsight.renderers.scene.TerrainScene.set_sun` moves it in place."""
    from landsight.studies.provenance import canonical_json

    cc = config.sensors.camera
    surface = {k: getattr(cc, k) for k in ("reflectance", "reflectance_params",
                                            "regolith_preset", "preset_albedo", "albedo")}
    sun = config.sun.model_dump(mode="json")
    sun.pop("elevation_deg")
    sun.pop("azimuth_deg")
    return canonical_json({"terrain": config.terrain.model_dump(mode="json"),
                           "lander": config.lander.model_dump(mode="json"),
                           "truth": config.truth,
                           "surface": surface, "sun": sun})


def build_world(config: StudyConfig) -> SampleContext:
    """Terrain, Mitsuba scene (with the config's sun) and ground truth of a sample."""
    from landsight.hazard.truth import ground_truth
    from landsight.renderers.regolith import make_surface
    from landsight.renderers.scene import build_scene

    terrain = make_terrain(config.terrain)
    lander = config.lander.spec()
    cc = config.sensors.camera
    surface: Surface = make_surface(
        cc.reflectance, None if (cc.regolith_preset and cc.preset_albedo) else cc.albedo,
        cc.reflectance_params, cc.regolith_preset)
    ts = build_scene(terrain, make_sun(config), surface)
    return SampleContext(terrain=terrain, scene=ts, lander=lander,
                         truth=ground_truth(terrain, lander, model=config.truth))


class _WorldMemo(threading.local):
    """The last few worlds built by this thread, by :func:`_world_key`.

    Samples of a sweep over sun, altitude, sensors or rules share one world: building
    the BVH and the ground truth once instead of per sample is most of a small
    sample's time. Thread-local, because a world's scene is changed in place (the sun),
    and bounded, because a world holds a whole scene.
    """

    def __init__(self, size: int = 2) -> None:
        self.size = size
        self.items: OrderedDict[str, SampleContext] = OrderedDict()

    def get(self, config: StudyConfig) -> SampleContext:
        key = _world_key(config)
        ctx = self.items.pop(key, None)
        if ctx is None:
            ctx = build_world(config)
            while len(self.items) >= self.size:
                self.items.popitem(last=False)
        else:
            ctx.scene.set_sun(make_sun(config))
        self.items[key] = ctx
        return ctx


_WORLDS = _WorldMemo()


def run_sample(sample: Sample, sdir: Path) -> dict:
    """Run one sample into ``sdir``; returns the record's ``seed`` and ``metrics``
    (and ``descent``, one row per step, for a descent)."""
    config = sample.config
    sdir = Path(sdir)
    seed = sample_seed(config.seed, sample.index)
    ctx = _WORLDS.get(config)
    if config.descent is not None:
        return {"seed": seed, **run_descent(config, ctx, seed, sdir)}
    return {"seed": seed, "metrics": run_frame(config, ctx, seed, sdir)}
