"""One imaging step of a sample (paper Fig. 1): every sensor of the suite images the
world, the maps are fused, a site is chosen, and all of it is scored against the truth.

Only what the spacecraft would know places and fuses the maps (poses, intrinsics, its
own ranges); ground truth is resampled onto the fused grid for scoring only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from landsight.core.rng import derived_seed, rng_stream
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Pose
from landsight.scenes.terrain import Terrain
from landsight.studies.config.study import StudyConfig
from landsight.studies.experiment.world import World
from landsight.studies.sensors import SensorProducts, build_sensors, write_products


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


def spacecraft_pose(config: StudyConfig, terrain: Terrain, seed: int) -> Pose:
    """Spacecraft above the terrain's median elevation (the whole DEM's for a window of a
    large DEM, :func:`landsight.scenes.dem_window.terrain_site`), with optional attitude
    jitter."""
    from landsight.scenes.dem_window import terrain_site

    sc = config.spacecraft
    ground_z = terrain_site(terrain).reference_elevation_m
    jitter = np.zeros(3)
    if sc.attitude_jitter_deg > 0:
        jitter = rng_stream(seed, "spacecraft.attitude_jitter").normal(
            0.0, sc.attitude_jitter_deg, 3)
    att = Attitude(sc.roll_deg + jitter[0], sc.pitch_deg + jitter[1], sc.yaw_deg + jitter[2])
    return Pose(sc.x_m, sc.y_m, ground_z + sc.altitude_m, att)


def sense_suite(config: StudyConfig, world: World, seed: int,
                out: Path | None) -> list[SensorProducts]:
    """Every sensor of the suite images ``world`` from the spacecraft's pose of sample
    ``seed``, and its declared products are written into ``out`` (created when the first
    sensor has sensed; None: nothing written). What a study's step and the commands that
    sense (``render``, ``scan``) run, so that both write the same files.

    Returns
    -------
    list of SensorProducts
        One per sensor, in the suite's order.
    """
    pose = spacecraft_pose(config, world.terrain, seed)
    crs = world.terrain.metadata.get("crs_wkt") or None  # None: a procedural (local) frame
    sensed = []
    for sensor in build_sensors(config):
        # by the sensor's name, not its place in the suite: the same sensor frame in
        # every suite that contains it (common random numbers)
        products = sensor.sense(world, pose, derived_seed(seed, "sensor", sensor.name))
        if out is not None:
            Path(out).mkdir(parents=True, exist_ok=True)  # a failed sense creates nothing
            write_products(products, sensor.file_names(), Path(out),
                           config.output.exr_compression, crs)
        sensed.append(products)
    return sensed


def run_step(config: StudyConfig, world: World, seed: int, out: Path) -> dict:
    """One imaging step: every sensor of the suite images the terrain, maps are fused, a
    site is chosen and everything is scored against the truth. Products go into ``out``.

    Returns
    -------
    dict
        The step's metrics (per sensor, fused, shadow, site; see the record schema).
    """
    from landsight.core.exr import write_exr
    from landsight.fusion.multisensor import fuse_sensors
    from landsight.fusion.resample import resample_map
    from landsight.hazard.maps import HazardMap
    from landsight.hazard.truth import TRUTH_LAYERS
    from landsight.studies.experiment.metrics import (
        call_counts,
        cell_metrics,
        decision_metrics,
        shadow_misclassification,
    )
    from landsight.studies.experiment.targets import draw_targets, summarise
    from landsight.studies.products.mapfiles import (
        write_fused_geotiff,
        write_fused_map,
        write_fused_png,
        write_landable_geotiff,
        write_truth_geotiff,
    )

    terrain, lander, truth = world.terrain, world.lander, world.truth
    crs = terrain.metadata.get("crs_wkt") or None  # None: a procedural (local) frame
    compression = config.output.exr_compression
    sensed = sense_suite(config, world, seed, out)
    inputs = [products.fusion for products in sensed]
    # an image sensor's frame: its shadow errors too
    shadow_maps = [p.sensor for p in sensed if p.shadow_frame is not None]
    frame = next((p.shadow_frame for p in sensed if p.shadow_frame is not None), None)
    fc = config.fusion
    fused = fuse_sensors(inputs, form=config.rules.fusion_form, placement=fc.placement,
                         methods=fc.resample, cell_size_m=fc.cell_size_m,
                         footprint_m=lander.footprint_m)
    write_fused_map(out / "fused.exr", fused, compression=compression)
    write_fused_png(out / "fused.png", fused)
    write_fused_geotiff(out / "fused.tif", fused, crs=crs)
    fused_landable = fused.landable()
    write_landable_geotiff(out / "landable.tif", fused_landable, fused.unknown, fused.grid,
                           crs=crs)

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
    write_truth_geotiff(out / "truth.tif", true_safe, ~truth_known, g, crs=crs)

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
        landable = fused_landable if name == "fused" else m.landable()
        entry.update(decision_metrics(landable, m.unknown, true_safe, truth_known))
        entry["calls"] = call_counts(m.value, m.unknown, true_safe, truth_known)
        metrics[name] = entry
    if shadow is not None:
        in_shadow = np.nan_to_num(shadow, nan=0.0) >= 0.5
        metrics["shadow"] = {
            name: shadow_misclassification(maps[name].value, maps[name].unknown
                                           | np.isnan(shadow), true_safe, in_shadow)
            for name in (*shadow_maps, "fused")}
    sc = config.site
    outcomes = [site_outcome(config, fused, fused_landable, truth, lander, tx, ty)
                for tx, ty in draw_targets(sc, truth, seed)]
    if len(outcomes) > 1:
        metrics["sites"] = outcomes
    # the first target's site, and the sample's endpoints over every target
    site = {**outcomes[0], **summarise(outcomes)}
    metrics["site"] = site
    return metrics


def site_outcome(config: StudyConfig, fused, landable: np.ndarray, truth, lander,
                 target_x_m: float, target_y_m: float) -> dict:
    """The site chosen for one target on the step's fused map, scored against the truth:
    ``found``, ``meets_threshold``, ``hazard_class``, ``landable``, ``x_m``, ``y_m``,
    ``hazard``, ``certainty``, ``divert_m`` (from this target), ``truly_safe``,
    ``reason``, and the target itself (``target_x_m``, ``target_y_m``,
    ``target_truly_safe``: where a lander without sensors would stand)."""
    from landsight.fusion.site import NoSiteError, select_site, select_site_paper
    from landsight.studies.experiment.metrics import site_truly_safe

    sc = config.site
    site = {"found": False, "meets_threshold": False, "hazard_class": None, "landable": False,
            "x_m": None, "y_m": None, "hazard": None, "certainty": None, "divert_m": None,
            "truly_safe": False, "reason": None, "target_x_m": target_x_m,
            "target_y_m": target_y_m,
            "target_truly_safe": site_truly_safe(truth, target_x_m, target_y_m)}
    try:
        if sc.rule == "paper":
            sel = select_site_paper(fused.hazard, fused.certainty, target_x_m, target_y_m)
        else:
            sel = select_site(fused.hazard, fused.certainty, target_x_m, target_y_m,
                              landable=landable, footprint_m=lander.footprint_m,
                              min_certainty=sc.min_certainty, max_divert_m=sc.max_divert_m,
                              strict=sc.strict)
        site.update(found=True, meets_threshold=sel.meets_threshold,
                    hazard_class=sel.hazard_class, landable=sel.landable, x_m=sel.x_m,
                    y_m=sel.y_m, hazard=sel.hazard, certainty=sel.certainty,
                    divert_m=sel.divert_m, truly_safe=site_truly_safe(truth, sel.x_m, sel.y_m),
                    reason=sel.shortfall)
    except NoSiteError as exc:
        site["reason"] = f"{exc.reason}: {exc.message}"
    return site
